"""DDP training: two gloo ranks train as one process on the global batch, resume exactly,
and bad process counts are refused. The runs are tiny (resnet18 at 48 x 64, batch 4,
3 steps over an epoch boundary) and share one forkserver, so the ranks import once."""

import csv
from dataclasses import replace

import pytest
import torch
from safetensors.torch import load_file

from sp_drake.cli import main as cli_main
from sp_drake.errors import ConfigError, DatasetError
from sp_drake.perception.clip_unet import ModelConfig, read_model
from sp_drake.training import TrainConfig, latest_checkpoint, train
from sp_drake.training_ddp import rank_slices
from sp_drake.training_losses import DICE_MODES, placement_loss

MODEL = ModelConfig(encoder="resnet18", text_encoder="learned", input_size=(48, 64))
STEPS = 3  # 2 per epoch (8 train samples, batch 4): the runs cross an epoch boundary
# 1e-5 in fp32 over STEPS steps (measured: ~1e-8 on the weights, ~1e-6 on BN running
# statistics). SGD, not AdamW: AdamW's first steps move each weight by about lr * sign of
# its gradient, so a weight whose gradient is at rounding level (|g| ~ its eps, 1e-8) moves
# by up to +-lr depending on the summation order; one process and two ranks sum in different
# orders (gradients agree to ~1e-7), and AdamW weights then differ by up to ~lr per step.
TOLERANCE = 1e-5


def _config(data, out, **kw) -> TrainConfig:
    # the shipped recipe's loss (one dice over the batch + positive-weighted focal BCE) and
    # category-balanced epochs; resnet18 trains its BatchNorm, the decoder has its own
    base = dict(data=str(data), out=str(out), model=replace(MODEL), batch_size=4, epochs=2,
                max_steps=STEPS, lr=1e-3, warmup_steps=1, optimizer="sgd", precision="fp32",
                seed=3, val_limit=2, dice="batch", bce_weight=0.5, bce_pos_weight=4.0,
                focal_gamma=1.0, balance="category")
    return TrainConfig(**{**base, **kw})


def _weights(run) -> dict:
    return load_file(latest_checkpoint(run) / "model.safetensors")


def _max_difference(a: dict, b: dict, keys=None) -> float:
    assert a.keys() == b.keys()
    return max((a[k].double() - b[k].double()).abs().max().item() for k in keys or a)


def _train_losses(run) -> list[float]:
    with open(run / "log.csv") as f:
        return [float(r["train_loss"]) for r in csv.DictReader(f)]


@pytest.fixture(scope="module")
def tiny_data(tiny_dataset):
    return tiny_dataset[0]


@pytest.fixture(scope="module")
def one_process(tiny_data, tmp_path_factory):
    return train(_config(tiny_data, tmp_path_factory.mktemp("one") / "run"), progress=False)


@pytest.fixture(scope="module")
def two_ranks(tiny_data, tmp_path_factory):
    return train(_config(tiny_data, tmp_path_factory.mktemp("two") / "run"), progress=False,
                 nproc=2)


def test_two_ranks_train_as_one_process_on_the_global_batch(one_process, two_ranks):
    a, b = _weights(one_process), _weights(two_ranks)
    diff = _max_difference(a, b)
    weights = _max_difference(a, b, [k for k in a if "running_" not in k])
    print(f"DDP 2 ranks vs 1 process, batch 4, {STEPS} steps: max |difference| {diff:.3g} "
          f"(parameters alone {weights:.3g}; the rest: BatchNorm running statistics)")
    assert diff < TOLERANCE
    # rank 0 logs the loss of the global batch
    assert _train_losses(two_ranks) == pytest.approx(_train_losses(one_process), abs=1e-6)
    model, meta = read_model(latest_checkpoint(two_ranks))  # the unwrapped model
    assert meta["step"] == STEPS and type(model.ups[0].conv[1]) is torch.nn.BatchNorm2d


def test_a_stopped_ddp_run_resumes_exactly(two_ranks, tiny_data, tmp_path):
    part = tmp_path / "part"
    train(_config(tiny_data, part, max_steps=1), progress=False, nproc=2)  # mid-epoch
    assert latest_checkpoint(part).name == "step-0000001"
    train(_config(tiny_data, part), resume=True, progress=False, nproc=2)
    a, b = _weights(two_ranks), _weights(part)
    assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)


def test_a_project_error_in_a_rank_is_raised_as_itself(tiny_data, tmp_path):
    with pytest.raises(DatasetError):
        train(_config(tmp_path / "no_data", tmp_path / "run"), progress=False, nproc=2)


def test_bad_process_counts_are_refused(tiny_data, tmp_path, monkeypatch, capsys):
    config = _config(tiny_data, tmp_path / "run")
    with pytest.raises(ConfigError, match=r"^nproc 0: expected an integer >= 1"):
        train(config, nproc=0)
    with pytest.raises(ConfigError, match=r"^train config: batch_size 3: expected a multiple "
                                          r"of the 2 DDP processes"):
        train(replace(config, batch_size=3), nproc=2)
    assert cli_main(["train", "--data", str(tiny_data), "--nproc", "0"]) == 2
    assert capsys.readouterr().err.strip() == \
        "sp-drake: error: --nproc 0: expected an integer >= 1"
    assert cli_main(["train", "--data", str(tiny_data), "--batch-size", "5",
                     "--nproc", "2"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "batch_size 5: expected a multiple of the 2" in err[0]
    monkeypatch.setenv("WORLD_SIZE", "2")  # a torchrun rank: torchrun starts the processes
    with pytest.raises(ConfigError, match=r"^nproc 2: expected 1 in a process that is "):
        train(config, nproc=2)
    with pytest.raises(ConfigError, match=r"batch_size 3: expected a multiple of the 2"):
        train(replace(config, batch_size=3))
    assert not (tmp_path / "run").exists()


def test_each_rank_takes_its_slice_of_every_global_batch():
    batches = [[5, 1, 7, 2], [0, 3, 6, 4]]
    slices = [rank_slices(batches, r, 2) for r in range(2)]
    assert slices == [[[5, 1], [0, 3]], [[7, 2], [6, 4]]]
    assert [a + b for a, b in zip(*slices)] == batches


@pytest.mark.parametrize("dice", DICE_MODES)
@pytest.mark.parametrize("bce_weight", [0.0, 0.5])
@pytest.mark.parametrize("peak_weight", [0.0, 2.0])
@pytest.mark.parametrize("location_weight", [0.0, 0.5])
def test_the_split_batch_loss_of_one_rank_is_the_loss(dice, bce_weight, peak_weight,
                                                      location_weight):
    torch.manual_seed(0)
    logits = torch.randn(3, 1, 6, 8)
    instances = (torch.rand(3, 1, 6, 8) > 0.7).long() * torch.randint(1, 4, (3, 1, 6, 8))
    target = (instances > 0).float()
    kw = dict(dice=dice, bce_weight=bce_weight, bce_pos_weight=3.0 if bce_weight else 1.0,
              focal_gamma=1.0 if bce_weight else 0.0, peak_weight=peak_weight,
              location_weight=location_weight, instances=instances)
    assert float(placement_loss(logits, target, reduce=lambda s: s, **kw)) == \
        pytest.approx(float(placement_loss(logits, target, **kw)), rel=1e-6)
    with pytest.raises(ValueError, match="dice mode"):
        placement_loss(logits, target, dice="pixel", reduce=lambda s: s)
