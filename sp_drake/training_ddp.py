"""Training on several processes with torch DistributedDataParallel: launching local
ranks (or joining torchrun's), the gloo process group, the wrapped model with BatchNorm
statistics of the global batch, the loss's cross-rank sums, and each rank's slice of a
batch. `sp_drake.training.train` is the entry point; this is its DDP part."""

import logging
import os
import socket
from contextlib import contextmanager
from datetime import timedelta
from functools import partial
from pathlib import Path

import torch
import torch.distributed as dist

from sp_drake.errors import ConfigError, SPError
from sp_drake.executor import usable_cores
from sp_drake.training_config import TrainConfig

# How long the other ranks wait for rank 0's validation and checkpoint (and any collective)
DDP_TIMEOUT = timedelta(hours=2)


def distributed() -> bool:
    return dist.is_available() and dist.is_initialized()


def world_size(nproc: int) -> int:
    """How many ranks the run has: `nproc` local processes, an initialised process group's,
    or torchrun's WORLD_SIZE."""
    if isinstance(nproc, bool) or not isinstance(nproc, int) or nproc < 1:
        raise ConfigError(f"nproc {nproc!r}: expected an integer >= 1 (processes)")
    launched = (dist.get_world_size() if distributed()
                else int(os.environ.get("WORLD_SIZE", "1")))
    if nproc > 1 and launched > 1:
        raise ConfigError(f"nproc {nproc}: expected 1 in a process that is already one of "
                          f"{launched} DDP ranks (torchrun starts the processes)")
    return max(nproc, launched)


@contextmanager
def process_group():
    """The default process group from the environment (RANK, WORLD_SIZE, MASTER_ADDR,
    MASTER_PORT; torchrun's or `_worker`'s), gloo: the loop trains on the CPU (a CUDA
    device path would take nccl and torch's SyncBatchNorm). Each process uses
    cores / (its node's processes) threads."""
    torch.set_num_threads(max(1, usable_cores() // int(os.environ.get(
        "LOCAL_WORLD_SIZE", os.environ["WORLD_SIZE"]))))
    dist.init_process_group("gloo", init_method="env://", timeout=DDP_TIMEOUT)
    try:
        yield
    finally:
        dist.destroy_process_group()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def launch(config: TrainConfig, *, resume: bool, progress: bool, nproc: int) -> Path:
    """Run `nproc` local ranks. They start from a forkserver that has imported
    `sp_drake.training` (spawn-safe, and the imports are paid once per launch, not once per
    rank).
    A project error in a rank is raised here as itself."""
    ctx = torch.multiprocessing.get_context("forkserver")
    ctx.set_forkserver_preload(["sp_drake.training"])
    errors = ctx.SimpleQueue()
    level = logging.getLogger("sp_drake").getEffectiveLevel()
    try:
        torch.multiprocessing.start_processes(
            _worker, args=(nproc, _free_port(), config, resume, progress, level, errors),
            nprocs=nproc, start_method="forkserver")
    except (torch.multiprocessing.ProcessRaisedException,
            torch.multiprocessing.ProcessExitedException):
        if not errors.empty():
            raise errors.get() from None
        raise
    return Path(config.out)


def _worker(rank: int, nproc: int, port: int, config: TrainConfig, resume: bool,
            progress: bool, level: int, errors) -> None:
    """One local rank of `launch`: the environment torchrun would give it, then `train`
    (the path of a rank that torchrun started)."""
    from sp_drake.training import train

    logging.basicConfig(level=level if rank == 0 else max(level, logging.ERROR),
                        format="%(levelname)s %(name)s: %(message)s")
    os.environ.update(RANK=str(rank), LOCAL_RANK=str(rank), WORLD_SIZE=str(nproc),
                      LOCAL_WORLD_SIZE=str(nproc), MASTER_ADDR="127.0.0.1",
                      MASTER_PORT=str(port))
    try:
        train(config, resume=resume, progress=progress)
    except SPError as e:
        errors.put(e)
        raise


def wrap_ddp(model: torch.nn.Module):
    """(DDP-wrapped model, the loss's `reduce`). BatchNorm layers become `_SyncedBatchNorm`
    (torch's SyncBatchNorm refuses CPU tensors), so training statistics are the global
    batch's and the running statistics stay equal on every rank: buffers are synced once,
    not at every forward. The loss and the BatchNorm sums use a group of their own, apart
    from DDP's gradient all-reduces."""
    group = dist.new_group()
    for m in model.modules():
        if type(m) is torch.nn.BatchNorm2d:
            m.__class__, m.group = _SyncedBatchNorm, group
    net = torch.nn.parallel.DistributedDataParallel(model, forward_sync_buffers=False)
    return net, partial(_all_reduce_sum, group=group)


class _AllReduceSum(torch.autograd.Function):
    """Sum over the ranks; the gradient is the sum of the ranks' gradients."""

    @staticmethod
    def forward(ctx, x, group):
        ctx.group = group
        x = x.clone()
        dist.all_reduce(x, group=group)
        return x

    @staticmethod
    def backward(ctx, grad):
        grad = grad.contiguous().clone()
        dist.all_reduce(grad, group=ctx.group)
        return grad, None


def _all_reduce_sum(x: torch.Tensor, group) -> torch.Tensor:
    return _AllReduceSum.apply(x, group)


class _SyncedBatchNorm(torch.nn.BatchNorm2d):
    """BatchNorm2d that, training, normalises with the mean and variance of the global
    batch: per-channel sums all-reduced over `group` (two passes: the mean, then the
    squared deviations from it) with their gradients. Its state is a BatchNorm2d's; in
    eval mode it is one. Every rank must hold the same number of samples."""

    group = None

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if not self.training or self.group is None:
            return super().forward(x)
        xf, dims = x.float(), (0, 2, 3)
        n = x.numel() // x.shape[1] * dist.get_world_size(self.group)
        mean = _all_reduce_sum(xf.sum(dims), group=self.group) / n
        centred = xf - mean[:, None, None]
        var = _all_reduce_sum((centred * centred).sum(dims), group=self.group) / n
        y = centred * torch.rsqrt(var + self.eps)[:, None, None]
        if self.affine:
            y = y * self.weight[:, None, None] + self.bias[:, None, None]
        if self.track_running_stats:
            with torch.no_grad():
                self.num_batches_tracked.add_(1)
                m = (self.momentum if self.momentum is not None
                     else 1.0 / float(self.num_batches_tracked))
                self.running_mean.mul_(1 - m).add_(mean, alpha=m)
                self.running_var.mul_(1 - m).add_(var * (n / max(1, n - 1)), alpha=m)
        return y.to(x.dtype)


def rank_slices(batches: list[list[int]], rank: int, world: int) -> list[list[int]]:
    """This rank's part of every global batch: the rank-th of `world` equal slices.
    Not DistributedSampler: it splits an epoch's sample order of its own (seeded by
    epoch), padding it, into one strided share per rank; here `epoch_batches` already
    fixes the order and the global batches (and `resume` counts them), so slicing each
    batch keeps one process's batches exactly, for any number of ranks."""
    per = len(batches[0]) // world if batches else 0
    return [b[rank * per:(rank + 1) * per] for b in batches]
