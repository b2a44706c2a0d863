"""Training: losses, config checks, epoch sampling, schedule, the loop on a tiny dataset,
checkpoints and exact resume, the frozen encoder."""

import csv
import json
import math
import shutil
from collections import Counter
from dataclasses import replace

import numpy as np
import pytest
import torch
from safetensors.torch import load_file

from sp_drake.cli import main as cli_main
from sp_drake.errors import CheckpointError, ConfigError
from sp_drake.perception.clip_unet import CLIPUNet, ModelConfig
from sp_drake.perception.placer import SemanticPlacer
from sp_drake.data.augment import AugmentConfig
from sp_drake.data.dataset import SPDataset
from sp_drake.errors import DatasetError
from sp_drake.training import (InMemorySplit, TrainConfig, dice_loss, epoch_batches,
                               latest_checkpoint, learning_rate, onnx_frozen_encoder, train)
from sp_drake.training_losses import (bce_loss, instance_peak_loss, instance_peak_terms,
                                      location_loss, location_terms, placement_loss)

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


def test_batch_dice_does_not_reward_predicting_nothing_beside_an_empty_target():
    big = 30.0
    t = torch.zeros(2, 4, 4)
    t[0, :2, :2] = 1  # sample 1 has no visible target
    nothing = -big * torch.ones(2, 4, 4)
    # per sample, the empty one scores perfectly: predicting nothing costs only half
    assert float(dice_loss(nothing, t)) == pytest.approx(0.5 * (1 - 1 / 5), abs=1e-5)
    # over the batch, predicting nothing is as bad as it gets on the visible target
    assert float(dice_loss(nothing, t, mode="batch")) == pytest.approx(1 - 1 / 5, abs=1e-5)
    found = (t * 2 - 1) * big
    assert float(dice_loss(found, t, mode="batch")) == pytest.approx(0.0, abs=1e-6)
    # a batch dice is one dice over all pixels, not the mean of per-sample dice
    t[1, 0, 0] = 1
    half = torch.zeros(2, 4, 4)
    assert float(dice_loss(half, t, mode="batch")) == pytest.approx(1 - 6 / 22)
    assert float(dice_loss(half, t)) != pytest.approx(float(dice_loss(half, t, mode="batch")))
    with pytest.raises(ValueError, match="dice mode"):
        dice_loss(half, t, mode="pixel")


def test_pos_weighted_bce_weights_positives_and_focal_discounts_easy_pixels():
    logits = torch.tensor([[0.3, -1.2, 2.0, 0.0]])
    ones, zeros = torch.ones_like(logits), torch.zeros_like(logits)
    plain = torch.nn.functional.binary_cross_entropy_with_logits
    assert float(bce_loss(logits, ones)) == pytest.approx(float(plain(logits, ones)))
    assert float(bce_loss(logits, ones, pos_weight=3.0)) == \
        pytest.approx(3 * float(plain(logits, ones)))
    assert float(bce_loss(logits, zeros, pos_weight=3.0)) == \
        pytest.approx(float(plain(logits, zeros)))
    easy, hard = torch.tensor([[4.0]]), torch.tensor([[-4.0]])
    one = torch.ones(1, 1)
    ratio = lambda x: float(bce_loss(x, one, focal_gamma=2.0) / bce_loss(x, one))  # noqa: E731
    assert ratio(easy) == pytest.approx((1 - torch.sigmoid(easy).item()) ** 2)
    assert ratio(easy) < 1e-3 < 0.9 < ratio(hard)
    # the defaults are today's loss: per-sample dice (+ plain BCE when weighted)
    target = (torch.rand(2, 1, 6, 6) > 0.5).float()
    x = torch.randn(2, 1, 6, 6)
    assert float(placement_loss(x, target, bce_weight=0.5)) == \
        pytest.approx(float(dice_loss(x, target) + 0.5 * plain(x, target)))


def test_instance_peak_asks_each_target_instance_for_one_confident_pixel():
    logits = torch.full((2, 1, 4, 5), -3.0)
    logits[0, 0, 0, 1] = 5.0  # instance 7 has one confident pixel
    instances = torch.zeros(2, 4, 5, dtype=torch.long)
    instances[0, 0, :2] = 7
    instances[0, 3, 3:] = 9001  # ids need not be consecutive
    instances[1, 1, 1] = 3
    soft = torch.nn.functional.softplus
    terms = instance_peak_terms(logits, instances)
    assert sorted(terms.tolist()) == pytest.approx(
        sorted([float(soft(torch.tensor(-5.0))), float(soft(torch.tensor(3.0)))] +
               [float(soft(torch.tensor(3.0)))]))
    x = logits.clone().requires_grad_()
    instance_peak_loss(x, instances).backward()
    # only each instance's highest pixel is pushed, up (ties share the push)
    assert x.grad[0, 0, 0, 1] < 0 and x.grad[0, 0, 0, 0] == 0 and x.grad[1, 0, 1, 1] < 0
    assert (x.grad[instances[:, None] == 0] == 0).all()
    # a confident pixel per instance makes the term vanish; the background costs nothing
    sure = torch.where(instances[:, None] > 0, 8.0, -8.0)
    assert float(instance_peak_loss(sure, instances)) < 1e-3
    none = torch.zeros_like(instances)
    y = logits.clone().requires_grad_()
    empty = instance_peak_loss(y, none)
    empty.backward()
    assert float(empty.detach()) == 0.0 and (y.grad == 0).all()
    target = (instances > 0).float()[:, None]
    assert float(placement_loss(logits, target, peak_weight=2.0, instances=instances)) == \
        pytest.approx(float(dice_loss(logits, target) +
                            2.0 * instance_peak_loss(logits, instances)))
    with pytest.raises(ValueError, match="instance map"):
        instance_peak_terms(logits, instances[:, :3])
    with pytest.raises(ValueError, match="peak_weight needs"):
        placement_loss(logits, target, peak_weight=1.0)


def test_location_term_ranks_the_target_above_the_rest_of_the_map():
    target = torch.zeros(3, 1, 4, 5)
    target[0, 0, 1, 1:3] = 1  # two target pixels
    target[2, 0, 3, 4] = 1  # one; sample 1 has no target, so no term
    logits = torch.zeros(3, 1, 4, 5)
    terms = location_terms(logits, target)
    # a flat map puts 2 / 20 and 1 / 20 of its mass on the targets
    assert terms.tolist() == pytest.approx([math.log(10), math.log(20)])
    # a constant added to a map changes nothing: only the ranking counts
    assert location_terms(logits + 7.0, target).tolist() == pytest.approx(terms.tolist())
    x = logits.clone().requires_grad_()
    location_loss(x, target).backward()
    assert (x.grad[target > 0] < 0).all() and (x.grad[0][target[0] == 0] > 0).all()
    assert (x.grad[1] == 0).all()
    sure = torch.where(target > 0, 10.0, -10.0)
    assert float(location_loss(sure, target)) < 1e-6
    assert float(placement_loss(logits, target, location_weight=0.5)) == pytest.approx(
        float(dice_loss(logits, target) + 0.5 * location_loss(logits, target)))
    y = logits.clone().requires_grad_()
    empty = location_loss(y, torch.zeros_like(target))
    empty.backward()
    assert float(empty.detach()) == 0.0 and (y.grad == 0).all()
    with pytest.raises(ValueError, match="does not match"):
        location_terms(logits, target[:, :, :3])


@pytest.mark.parametrize("field, value", [("lr", -1), ("batch_size", 0), ("epochs", 0),
                                          ("dice", "pixel"), ("balance", "class"),
                                          ("bce_weight", -0.5), ("lr", float("nan")),
                                          ("peak_weight", -1.0), ("location_weight", -0.1),
                                          ("max_rotation_deg", -5.0),
                                          ("max_rotation_deg", 200.0),
                                          ("init_input_size", [30, 64]),
                                          ("init_input_size", [224]),
                                          ("init_input_size", "224x288"),
                                          ("batch_size", True), ("lr", "fast"),
                                          ("precision", "fp16"),
                                          ("more_train_data", "data/more"),
                                          ("more_train_data", [""])])
def test_bad_config_values_name_their_field(field, value):
    with pytest.raises(ConfigError, match=rf"^train config: {field} "):
        TrainConfig.from_dict({field: value})


def test_config_reads_yaml_numbers_and_rejects_knobs_without_their_term():
    c = TrainConfig.from_dict({"lr": "1e-3", "bce_weight": 1, "bce_pos_weight": 5,
                               "focal_gamma": 2})
    assert c.lr == 1e-3 and isinstance(c.bce_weight, float)
    assert (c.dice, c.balance, c.bce_pos_weight, c.focal_gamma) == ("sample", "none", 5.0, 2.0)
    with pytest.raises(ConfigError, match="bce_pos_weight .* bce_weight 0"):
        TrainConfig(bce_pos_weight=10.0)


def test_cli_train_with_a_bad_config_exits_2_with_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("lr: -1\nbatch_size: 16\n")
    assert cli_main(["train", "--config", str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "lr -1" in err[0] and "expected > 0" in err[0]


def test_category_balanced_epochs_are_near_equal_and_repeat_per_seed():
    categories = ["book"] * 40 + ["toaster"] * 5 + ["cushion"] * 2 + ["vase"] * 17
    n = len(categories)
    batches = epoch_batches(categories, 8, seed=1, epoch=3, balance="category")
    draws = [i for b in batches for i in b]
    assert len(batches) == n // 8 and len(draws) == n
    counts = Counter(categories[i % n] for i in draws)
    assert set(counts) == set(categories) and max(counts.values()) - min(counts.values()) <= 1
    assert len(set(draws)) == n  # a repeated sample is a distinct draw (its own augmentation)
    toasters = Counter(i % n for i in draws if categories[i % n] == "toaster")
    assert sorted(toasters) == list(range(40, 45)) and set(toasters.values()) <= {3, 4}
    assert batches == epoch_batches(categories, 8, seed=1, epoch=3, balance="category")
    assert batches != epoch_batches(categories, 8, seed=1, epoch=4, balance="category")
    # no balancing: every sample once, in the same order as before balancing existed
    g = torch.Generator().manual_seed(
        int(np.random.SeedSequence([1, 3, 7]).generate_state(1)[0]))
    order = torch.randperm(n, generator=g).tolist()
    assert epoch_batches(categories, 8, 1, 3) == [order[i:i + 8] for i in range(0, n, 8)]


def test_learning_rate_warms_up_then_follows_the_schedule():
    c = TrainConfig(lr=1.0, warmup_steps=10, schedule="cosine")
    assert learning_rate(0, c, 110) == pytest.approx(0.1)
    assert learning_rate(10, c, 110) == pytest.approx(1.0)
    assert learning_rate(60, c, 110) == pytest.approx(0.5)
    assert learning_rate(110, c, 110) == pytest.approx(0.0, abs=1e-12)
    s = replace(c, schedule="step", step_every=20, gamma=0.5)
    assert learning_rate(45, s, 110) == pytest.approx(0.25)


def test_a_preloaded_train_split_keeps_its_target_instances_in_a_byte(tiny_data):
    source = SPDataset(tiny_data, "train", size=(48, 64), targets_only=True)
    plain = InMemorySplit(source, range(len(source)), augment=False, seed=0)
    for i in range(len(source)):
        item, raw = plain[i], source[i]["target_instances"]
        assert item["target_instances"].dtype == torch.uint8
        assert torch.equal(item["target"], (raw > 0).float())
        pairs = set(zip(raw.flatten().tolist(), item["target_instances"].flatten().tolist()))
        assert len(pairs) == len(raw.unique())  # renumbered one to one, 0 kept as 0
        assert {new for old, new in pairs} == set(range(len(pairs)))
    moved = InMemorySplit(source, range(len(source)), augment=True, seed=0)
    for i in range(2 * len(source)):
        item = moved[i]
        assert torch.equal(item["target"], (item["target_instances"] > 0).float())
    many = source[0]
    many["target_instances"] = torch.arange(48 * 64).reshape(48, 64)

    class Many:
        split = "train"

        def __getitem__(self, i):
            return many

    with pytest.raises(DatasetError, match="target instances in one sample"):
        InMemorySplit(Many(), [0], augment=False, seed=0)


def test_a_preloaded_split_augments_with_the_config_it_is_given(tiny_data):
    source = SPDataset(tiny_data, "train", size=(48, 64), targets_only=True)
    plain = InMemorySplit(source, range(len(source)), augment=False, seed=0)
    level = AugmentConfig(flip_p=0.0, affine_p=1.0, max_rotation_deg=0.0, max_translate=0.0,
                          scale=(1.0, 1.0), blur_p=0.0, noise_p=0.0, jitter_p=0.0)
    still = InMemorySplit(source, range(len(source)), augment=True, seed=0,
                          augment_config=level)
    turned = InMemorySplit(source, range(len(source)), augment=True, seed=0,
                           augment_config=replace(level, max_rotation_deg=30.0))
    for i in range(len(source)):
        assert torch.allclose(still[i]["image"], plain[i]["image"], atol=1e-6)
        assert torch.equal(still[i]["target_instances"], plain[i]["target_instances"])
    assert any(not torch.allclose(turned[i]["image"], plain[i]["image"], atol=1e-3)
               for i in range(len(source)))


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


# The new recipe: frozen pretrained encoder, category-balanced epochs, batch dice, a
# positive-weighted focal BCE and the instance-peak term.
RECIPE = dict(model=replace(MODEL, encoder="efficientnet-lite0"), balance="category",
              dice="batch", bce_weight=0.5, bce_pos_weight=4.0, focal_gamma=1.0,
              peak_weight=0.5)


@pytest.fixture(scope="module")
def recipe_run(tiny_data, tmp_path_factory):
    return train(_config(tiny_data, tmp_path_factory.mktemp("recipe") / "run", **RECIPE),
                 progress=False)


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
    # ... but for the input size, where the run asks for another
    scaled = train(_config(tiny_data, tmp_path / "scaled", epochs=1, init=str(ckpt),
                           init_input_size=[32, 48]), progress=False)
    assert json.loads((latest_checkpoint(scaled) / "config.json").read_text())["model"][
        "input_size"] == [32, 48]
    assert SemanticPlacer.load(latest_checkpoint(scaled), precision="fp32").predict(
        np.zeros((24, 40, 3), np.uint8), "cushion").shape == (24, 40)


@pytest.mark.parametrize("reference, recipe", [("run", {}), ("recipe_run", RECIPE)])
def test_resume_continues_exactly(reference, recipe, request, tiny_data, tmp_path):
    full = request.getfixturevalue(reference)
    steps_per_epoch = int(_history(full)[0]["step"])
    part = tmp_path / "part"
    train(_config(tiny_data, part, max_steps=steps_per_epoch, **recipe), progress=False)
    assert len(_history(part)) == 1
    train(_config(tiny_data, part, max_steps=steps_per_epoch + 1, **recipe), resume=True,
          progress=False)  # stops mid-epoch
    train(_config(tiny_data, part, **recipe), resume=True, progress=False)
    a, b = load_file(latest_checkpoint(full) / "model.safetensors"), \
        load_file(latest_checkpoint(part) / "model.safetensors")
    assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)
    full_rows = _history(full)
    part_rows = [r for r in _history(part) if int(r["step"]) % steps_per_epoch == 0]
    assert [r["train_loss"] for r in part_rows] == [r["train_loss"] for r in full_rows]
    assert [r["val_loss"] for r in part_rows] == [r["val_loss"] for r in full_rows]


def test_a_mid_epoch_checkpoint_resumes_exactly(run, tiny_data, tmp_path, caplog,
                                                monkeypatch):
    """checkpoint_every writes checkpoints within epochs, and a run stopped after one (its
    epoch-end checkpoint gone) finishes as the uninterrupted run does. Without a bar, the
    log gets progress lines."""
    monkeypatch.setattr("sp_drake.training.PROGRESS_EVERY", 1)
    steps_per_epoch = int(_history(run)[0]["step"])
    assert steps_per_epoch >= 2  # so the epochs have a step that is not their last
    part = tmp_path / "part"
    with caplog.at_level("INFO", logger="sp_drake"):
        train(_config(tiny_data, part, checkpoint_every=1), progress=False)
    steps = sorted(int(p.name[5:]) for p in (part / "checkpoints").glob("step-*"))
    assert steps == [2 * steps_per_epoch - 1, 2 * steps_per_epoch]
    assert f"step 1 of {2 * steps_per_epoch}: loss" in caplog.text
    shutil.rmtree(latest_checkpoint(part))
    mid = json.loads((latest_checkpoint(part) / "config.json").read_text())
    assert mid["batch"] == steps_per_epoch - 1 and len(mid["history"]) == 1
    train(_config(tiny_data, part, checkpoint_every=1), resume=True, progress=False)
    a, b = load_file(latest_checkpoint(run) / "model.safetensors"), \
        load_file(latest_checkpoint(part) / "model.safetensors")
    assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)
    assert [r["train_loss"] for r in _history(part)] == \
        [r["train_loss"] for r in _history(run)]
    with pytest.raises(ConfigError, match="checkpoint_every"):
        _config(tiny_data, part, checkpoint_every=-1)


def test_more_train_data_joins_the_train_split_and_not_val(run, tiny_data, tmp_path):
    out = train(_config(tiny_data, tmp_path / "more", epochs=1,
                        more_train_data=[str(tiny_data)]), progress=False)
    once, twice = _history(run)[0], _history(out)[0]
    assert int(twice["step"]) == 2 * int(once["step"])
    assert twice["val_samples"] == once["val_samples"]


def test_resume_from_a_corrupt_checkpoint_is_a_clear_error(run, tiny_data, tmp_path):
    out = shutil.copytree(run, tmp_path / "run")
    opt = latest_checkpoint(out) / "optimizer.safetensors"
    opt.write_bytes(opt.read_bytes()[:100])
    with pytest.raises(CheckpointError, match="optimiser state"):
        train(_config(tiny_data, out, epochs=3), resume=True, progress=False)


def test_a_frozen_encoder_gets_no_gradient_and_keeps_bn_in_eval():
    torch.manual_seed(0)
    model = CLIPUNet(replace(MODEL, encoder="efficientnet-lite0"), pretrained=False).train()
    bns = [m for m in model.encoder.modules() if isinstance(m, torch.nn.BatchNorm2d)]
    assert bns and not any(m.training for m in bns)
    assert not any(p.requires_grad for p in model.encoder.parameters())
    before = {k: v.clone() for k, v in model.encoder.state_dict().items()}
    feats = model.encoder(torch.rand(2, 3, 48, 64))
    assert not any(f.requires_grad for f in feats)  # no autograd graph through the encoder
    dice_loss(model(torch.rand(2, 3, 48, 64), torch.tensor([0, 4])),
              torch.ones(2, 1, 48, 64)).backward()
    assert all(p.grad is None for p in model.encoder.parameters())
    assert all(p.grad is not None for p in model.ups.parameters())
    after = model.encoder.state_dict()
    assert all(torch.equal(before[k], after[k]) for k in before)  # BN statistics too


def test_a_frozen_encoder_in_onnx_runtime_trains_the_decoder_as_torch_does():
    torch.manual_seed(0)
    model = CLIPUNet(replace(MODEL, encoder="efficientnet-lite0"), pretrained=False).train()
    encoder = onnx_frozen_encoder(model, bf16=False, world=1, batch=2, size=MODEL.input_size)
    x, ids = torch.rand(4, 3, 48, 64), torch.tensor([0, 3, 5, 8])
    target = (torch.rand(4, 1, 48, 64) > 0.6).float()
    grads = []
    for logits in (model(x, ids), model.decode(encoder(x), ids, x.shape[-2:])):
        model.zero_grad()
        placement_loss(logits, target, dice="batch", bce_weight=1.0).backward()
        grads.append(torch.cat([p.grad.flatten() for p in model.parameters() if p.requires_grad]))
    assert grads[0].abs().max() > 0
    assert (grads[0] - grads[1]).norm() < 1e-4 * grads[0].norm()
    with pytest.raises(ValueError, match="multiples of 2"):
        encoder(x[:3])


def test_the_encoder_stays_in_torch_where_it_trains_or_the_loop_is_not_plain_fp32():
    lite = CLIPUNet(replace(MODEL, encoder="efficientnet-lite0"), pretrained=False)
    plain = dict(bf16=False, world=1, batch=2, size=MODEL.input_size)
    assert onnx_frozen_encoder(lite, **plain) is not None
    assert onnx_frozen_encoder(lite, **(plain | {"bf16": True})) is None
    assert onnx_frozen_encoder(lite, **(plain | {"world": 2})) is None
    assert onnx_frozen_encoder(CLIPUNet(MODEL, pretrained=False), **plain) is None  # resnet18
    lite.set_encoder_trainable_stages(1)
    assert onnx_frozen_encoder(lite, **plain) is None


def test_training_leaves_a_frozen_encoder_as_loaded(recipe_run):
    trained = load_file(latest_checkpoint(recipe_run) / "model.safetensors")
    fresh = CLIPUNet(RECIPE["model"]).encoder.state_dict()
    assert fresh and all(torch.equal(trained[f"encoder.{k}"], v) for k, v in fresh.items())

