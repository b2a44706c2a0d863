"""Where the units of work of a batch job run: in this process, in a pool of local
processes, or as Ray tasks (on this machine, or on a cluster with `address`).

Every batch job (dataset generation, inpainting, evaluation shards, eSP episodes) hands
its units here as `task(state, job)` calls, where `state = setup(*setup_args)` is built
once per worker process (a model, an SP method) and kept while the worker lives. A unit
is a pure function of its job and writes its own output atomically, so a unit that runs
twice (a retry) writes the same files, and a rerun of the whole command finishes the job.

A worker lost mid-task (killed, out of memory) is retried up to `max_retries` times; a task
that still does not finish, or that raises, is handed to the job's `on_failure(job,
reason)`, which records it as failed in the job's own output; the batch goes on. A batch
process killed outright (kill -9) takes its local workers with it, so a rerun of the
command does not share the cores with orphans still finishing the last tasks.
"""

import ctypes
import logging
import multiprocessing
import os
import pickle
import signal
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass

from sp_drake.errors import ConfigError, SPError

logger = logging.getLogger(__name__)

EXECUTORS = ("local", "ray")


@dataclass(frozen=True)
class Executor:
    """`kind` "local": `workers` processes (1: in this process). "ray": Ray tasks; with no
    `address` (and no RAY_ADDRESS) Ray starts on this machine with `workers` CPUs, else
    it joins the cluster at `address` and its CPUs decide the parallelism."""

    kind: str = "local"
    workers: int = 1
    address: str | None = None
    max_retries: int = 3

    def check(self) -> "Executor":
        if self.kind not in EXECUTORS:
            raise ConfigError(f"executor {self.kind!r}: expected one of {', '.join(EXECUTORS)}")
        if isinstance(self.workers, bool) or not isinstance(self.workers, int) \
                or self.workers < 1:
            raise ConfigError(f"executor workers {self.workers!r}: expected an integer >= 1")
        if not isinstance(self.max_retries, int) or self.max_retries < 0:
            raise ConfigError(f"executor max_retries {self.max_retries!r}: expected an "
                              "integer >= 0")
        if self.address is not None and self.kind != "ray":
            raise ConfigError("a cluster address is for the ray executor (--executor ray)")
        return self

    def threads_per_task(self, cost: "TaskCost") -> int:
        """Torch threads for a task: the cores a local worker shares with the others, or
        the CPUs a Ray task holds."""
        if self.kind == "local":
            return max(1, usable_cores() // self.workers)
        return max(1, int(cost.cpus))


def usable_cores() -> int:
    """The cores this process may run on (its affinity, e.g. under `taskset`), else all."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1


@dataclass(frozen=True)
class TaskCost:
    """What one unit needs, so Ray packs renders sensibly: CPUs and peak memory (MB)."""

    cpus: float = 1.0
    memory_mb: int = 0  # 0: not declared
    # Tasks one worker process runs before a fresh one takes over (0: no limit), for tasks
    # whose memory is not all given back (an eSP episode's diagram keeps ~0.3 GB in a
    # house); with a limit, even one local worker runs apart from this process.
    max_per_worker: int = 0


def _no_setup():
    return None


PR_SET_PDEATHSIG = 1  # prctl option (Linux): the signal a process gets when its parent dies


def _die_with_parent(parent: int) -> None:
    """Pool worker initializer: the kernel kills the worker when the batch process dies
    (Linux; elsewhere a worker ends after the task it holds)."""
    try:
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
    except (OSError, AttributeError):
        return
    if os.getppid() != parent:  # the parent died before the call above
        os._exit(1)


# The per-process state of a worker: (key of the setup that built it, the state).
_STATE: dict = {}


def _state(setup, setup_args):
    key = (getattr(setup, "__module__", ""), getattr(setup, "__qualname__", repr(setup)),
           pickle.dumps(setup_args))
    if _STATE.get("key") != key:
        _STATE.clear()
        _STATE.update(key=key, state=setup(*setup_args))
    return _STATE["state"]


def _call(task, setup, setup_args, job):
    return task(_state(setup, setup_args), job)


def run_tasks(task: Callable, jobs: Iterable, *, executor: Executor = Executor(),
              setup: Callable = _no_setup, setup_args: tuple = (),
              on_failure: Callable | None = None, cost: TaskCost = TaskCost()) -> Iterator:
    """Run `task(state, job)` for every job; yields (job, result) as each finishes, in
    the order they finish. Failures go to `on_failure(job, reason)` (not yielded); with
    no `on_failure` a failure raises SPError once the other tasks are done."""
    executor.check()
    jobs = list(jobs)
    failures: list[tuple[object, str]] = []

    def failed(job, reason: str) -> None:
        logger.warning("a task failed for good: %s", reason)
        failures.append((job, reason))
        if on_failure is not None:
            on_failure(job, reason)

    if executor.kind == "ray":
        yield from _run_ray(task, jobs, executor, setup, setup_args, failed, cost)
    elif executor.workers <= 1 and not cost.max_per_worker:
        for job in jobs:
            try:
                result = _call(task, setup, setup_args, job)
            except Exception as e:  # noqa: BLE001 - recorded, the batch goes on
                failed(job, f"{type(e).__name__}: {e}")
                continue
            yield job, result
    else:
        yield from _run_pool(task, jobs, executor, setup, setup_args, failed,
                             cost.max_per_worker)
    if failures and on_failure is None:
        raise SPError(f"{len(failures)} of {len(jobs)} tasks failed; the first: "
                      f"{failures[0][1]}")


def _run_pool(task, jobs, executor: Executor, setup, setup_args, failed,
              max_per_worker: int = 0) -> Iterator:
    """A spawn pool (VTK and Drake are not fork-safe). With `max_per_worker`, the jobs go
    in rounds of that many per worker, each round to fresh workers. A lost worker breaks
    the whole pool: the unfinished jobs go to a new one, each at most `max_retries` more
    times."""
    context = multiprocessing.get_context("spawn")
    attempts = [0] * len(jobs)
    size = executor.workers * max_per_worker if max_per_worker else max(1, len(jobs))
    rounds = [list(range(len(jobs)))[k:k + size] for k in range(0, len(jobs), size)]
    for todo in rounds:
        while todo:
            with ProcessPoolExecutor(max_workers=executor.workers, mp_context=context,
                                     initializer=_die_with_parent,
                                     initargs=(os.getpid(),)) as pool:
                futures = {pool.submit(_call, task, setup, setup_args, jobs[i]): i
                           for i in todo}
                todo = []
                pending = set(futures)
                while pending:
                    done, pending = wait(pending, return_when=FIRST_COMPLETED)
                    for future in done:
                        i = futures[future]
                        try:
                            result = future.result()
                        except BrokenProcessPool:
                            attempts[i] += 1
                            if attempts[i] > executor.max_retries:
                                failed(jobs[i], f"worker lost {attempts[i]} times")
                            else:
                                todo.append(i)
                            continue
                        except Exception as e:  # noqa: BLE001 - recorded, the batch goes on
                            failed(jobs[i], f"{type(e).__name__}: {e}")
                            continue
                        yield jobs[i], result
            if todo:
                logger.warning("a worker process was lost; %d unfinished tasks go to a new "
                               "pool", len(todo))


def ray_module():
    try:
        import ray
    except ImportError:
        raise ConfigError("the ray executor needs Ray: pip install 'sp-drake[ray]' "
                          "(or pip install ray)") from None
    return ray


def _run_ray(task, jobs, executor: Executor, setup, setup_args, failed,
             cost: TaskCost) -> Iterator:
    ray = ray_module()
    address = executor.address or os.environ.get("RAY_ADDRESS") or None
    started_here = not ray.is_initialized()
    if started_here:
        options = {"address": address} if address else {"num_cpus": executor.workers}
        ray.init(**options, include_dashboard=False, logging_level=logging.WARNING,
                 log_to_driver=False)
    try:
        # max_calls is a property of the remote function, not one of its options.
        function = (ray.remote(max_calls=cost.max_per_worker)(_call) if cost.max_per_worker
                    else ray.remote(_call))
        remote = function.options(
            num_cpus=cost.cpus, max_retries=executor.max_retries, retry_exceptions=False,
            **({"memory": cost.memory_mb * 2**20} if cost.memory_mb else {}))
        refs = {remote.remote(task, setup, setup_args, job): i for i, job in enumerate(jobs)}
        pending = list(refs)
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            i = refs[done[0]]
            try:
                result = ray.get(done[0])
            except ray.exceptions.RayTaskError as e:
                failed(jobs[i], str(e.cause) if e.cause is not None else str(e))
                continue
            except ray.exceptions.RayError as e:  # worker or node lost beyond the retries
                failed(jobs[i], f"{type(e).__name__}: {str(e).splitlines()[0]}")
                continue
            yield jobs[i], result
    finally:
        if started_here:
            ray.shutdown()

