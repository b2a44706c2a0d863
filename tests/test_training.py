"""Training: dice loss, schedule, the loop on a tiny dataset, checkpoints and exact resume."""

import csv
import json
import math
import shutil
from dataclasses import replace

import pytest
import torch
from safetensors.torch import load_file

from sp_drake.perception.clip_unet import CLIPUNet, ModelConfig
from sp_drake.errors import CheckpointError
from sp_drake.perception.placer import SemanticPlacer
from sp_drake.training import (TrainConfig, dice_loss, latest_checkpoint, learning_rate,
                               train)
from tests.conftest import tiny_config

MODEL = ModelConfig(encoder="resnet18", text_encoder="learned", input_size=(48, 64))


@pytest.fixture(scope="module")
def tiny_data(tiny_dataset):
    return tiny_dataset[0]


def _config(data, out, **kw) -> TrainConfig:
    base = dict(data=str(data), out=str(out), model=replace(MODEL), batch_size=2, epochs=2,
                lr=1e-3, warmup_steps=2, precision="fp32", seed=3, val_limit=4)
    return TrainConfig(**{**base, **kw})


def test_dice_loss_hand_cases():
    t = torch.zeros(1, 4, 4)
    t[0, :2, :2] = 1  # 4 of 16 pixels
    big = 30.0
    assert float(dice_loss((t * 2 - 1) * big, t)) == pytest.approx(0.0, abs=1e-6)
    # all wrong: dice = eps / (12 + 4 + eps)
    assert float(dice_loss((1 - 2 * t) * big, t)) == pytest.approx(1 - 1 / 17, abs=1e-5)
    # p = 0.5 everywhere: (2 * 2 + 1) / (8 + 4 + 1)
    assert float(dice_loss(torch.zeros(1, 4, 4), t)) == pytest.approx(1 - 5 / 13)
    # empty target, empty prediction: nothing to penalise
    assert float(dice_loss(-big * torch.ones(1, 4, 4), torch.zeros(1, 4, 4))) == \
        pytest.approx(0.0, abs=1e-6)
    # per sample, then the batch mean
    both = dice_loss(torch.stack([(t[0] * 2 - 1) * big, (1 - 2 * t[0]) * big]),
                     torch.cat([t, t]))
    assert float(both) == pytest.approx(8 / 17, abs=1e-5)


def test_learning_rate_warms_up_then_follows_the_schedule():
    c = TrainConfig(lr=1.0, warmup_steps=10, schedule="cosine")
    assert learning_rate(0, c, 110) == pytest.approx(0.1)
    assert learning_rate(10, c, 110) == pytest.approx(1.0)
    assert learning_rate(60, c, 110) == pytest.approx(0.5)
    assert learning_rate(110, c, 110) == pytest.approx(0.0, abs=1e-12)
    s = replace(c, schedule="step", step_every=20, gamma=0.5)
    assert learning_rate(45, s, 110) == pytest.approx(0.25)


def test_a_few_steps_lower_the_loss_on_a_fixed_batch():
    torch.manual_seed(0)
    model = CLIPUNet(MODEL).train()
    opt = torch.optim.AdamW(model.parameters(), lr=1e-3)
    image, ids = torch.rand(2, 3, 48, 64), torch.tensor([0, 4])
    target = torch.zeros(2, 1, 48, 64)
    target[:, :, 20:40, 10:30] = 1
    losses = []
    for _ in range(3):
        loss = dice_loss(model(image, ids), target)
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(loss.item())
    assert losses[-1] < losses[0]


def _history(out):
    with open(out / "log.csv") as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def run(tiny_data, tmp_path_factory):
    """A finished two-epoch run: the reference for the resume test."""
    return train(_config(tiny_data, tmp_path_factory.mktemp("run") / "run"), progress=False)


def test_training_writes_log_plot_checkpoints_and_a_loadable_best(run, tiny_data, tmp_path):
    out = run
    rows = _history(out)
    assert [int(r["epoch"]) for r in rows] == [1, 2]
    assert all(math.isfinite(float(r["train_loss"])) for r in rows)
    assert {"val_trp", "val_rsp", "val_rsr"} <= set(rows[0])
    assert (out / "log.png").stat().st_size > 1000
    ckpt = latest_checkpoint(out)
    meta = json.loads((ckpt / "config.json").read_text())
    assert meta["step"] == int(rows[-1]["step"]) and meta["train"]["seed"] == 3
    assert {"model.safetensors", "optimizer.safetensors", "optimizer.json"} <= \
        {p.name for p in ckpt.iterdir()}
    if (out / "best").exists():  # only once a val TrP was defined
        SemanticPlacer.load(out / "best", precision="fp32")
    # fine-tuning from a saved model (the paper's second stage) takes its model config
    tuned = train(_config(tiny_data, tmp_path / "tune", epochs=1, init=str(ckpt),
                          model=ModelConfig()), progress=False)
    assert json.loads((latest_checkpoint(tuned) / "config.json").read_text())["model"][
        "input_size"] == [48, 64]


def test_resume_continues_exactly(run, tiny_data, tmp_path):
    full = run
    steps_per_epoch = int(_history(full)[0]["step"])
    part = tmp_path / "part"
    train(_config(tiny_data, part, max_steps=steps_per_epoch), progress=False)
    assert len(_history(part)) == 1
    train(_config(tiny_data, part, max_steps=steps_per_epoch + 1), resume=True,
          progress=False)  # stops mid-epoch
    train(_config(tiny_data, part), resume=True, progress=False)
    a, b = load_file(latest_checkpoint(full) / "model.safetensors"), \
        load_file(latest_checkpoint(part) / "model.safetensors")
    assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)
    full_rows = _history(full)
    part_rows = [r for r in _history(part) if int(r["step"]) % steps_per_epoch == 0]
    assert [r["train_loss"] for r in part_rows] == [r["train_loss"] for r in full_rows]
    assert [r["val_loss"] for r in part_rows] == [r["val_loss"] for r in full_rows]


def test_resume_from_a_corrupt_checkpoint_is_a_clear_error(run, tiny_data, tmp_path):
    out = shutil.copytree(run, tmp_path / "run")
    opt = latest_checkpoint(out) / "optimizer.safetensors"
    opt.write_bytes(opt.read_bytes()[:100])
    with pytest.raises(CheckpointError, match="optimiser state"):
        train(_config(tiny_data, out, epochs=3), resume=True, progress=False)
