"""CLIP-UNet speed on this CPU, fp32 against bf16 autocast + channels_last measured in the
same run (medians over timed calls after warm-up):
- inference ms per image at 224x224 and 480x640, batch 1 and 8, for the clip-rn50 encoder
  (random weights: speed does not depend on them) and the resnet18 encoder (the shipped
  model's before the EfficientNet-Lite one);
- training images/s of that resnet18 model at 128x160 (its input) and at 240x320;
- the shipped recipe's training step (batch dice + positive-weighted BCE) at 192x256, batch
  16: images/s and median step time for resnet18 (trained end to end) and efficientnet-lite2
  (frozen: no autograd through it, BatchNorm in eval; the shipped decoder width), fp32 in
  the default layout and channels_last with the encoder in torch, fp32 channels_last with
  the frozen encoder in ONNX Runtime (the loop's fp32 now), and bf16, timed alternately;
  skipped with a note where that encoder is not there. Model steps only: the data path is
  timed apart (augmentation ms per image at 192x256), since the loop runs it in the same
  process (num_workers 0); and the head alone, forward + backward, with its last x2
  upsampling before the 1x1 output conv (the official code's order) and after (as the
  model runs it);
- the placer: `SemanticPlacer.predict` on a 240x320 RGB frame (resize in, probabilities
  out at the frame's size) with the shipped architecture (efficientnet-lite2, 192x256
  input, the decoder width of models/sp_default) as the placer runs it (BatchNorm folded,
  in fp32 the network run by ONNX Runtime) against the same folded network as a frozen
  TorchScript graph (the placer's runtime under bf16), run eagerly, and the unfolded one;
  and the folded fp32 network alone, channels_last, as a frozen graph against the default
  layout; and the decoding of the map alone: the placer's discs and the margin of before
  (cushion's).
Writes benchmarks/results/model.json.

    .venv/bin/python benchmarks/model.py [--steps 4] [--frames 4] [--recipe-steps 4]
        [--parts inference training recipe_training placer]
"""

import argparse
import copy
import json
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import machine_info  # noqa: E402

from sp_drake.data.augment import augment  # noqa: E402
from sp_drake.perception.clip_unet import (CLIPUNet, ModelConfig,  # noqa: E402
                                           _head_before_upsampling,
                                           cpu_has_bf16, read_model_config)
from sp_drake.perception.encoders import ENCODER_CHANNELS  # noqa: E402
from sp_drake.perception.peak_regions import peak_discs, peak_regions  # noqa: E402
from sp_drake.perception.placer import (DEFAULT_MODEL, PEAK_AREAS, PEAK_COUNT,  # noqa: E402
                                        PEAK_DROP, PEAK_FRACTION, PEAK_MARGINS,
                                        SemanticPlacer)
from sp_drake.training import dice_loss, onnx_frozen_encoder  # noqa: E402
from sp_drake.training_losses import placement_loss  # noqa: E402

INFER_SIZES = ((224, 224), (480, 640))
TRAIN_SIZES = ((128, 160), (240, 320))
ENCODERS = ("clip-rn50", "resnet18")
RECIPE_SIZE, RECIPE_BATCH = (192, 256), 16
RECIPE_ENCODERS = ("resnet18", "efficientnet-lite2")
PLACER_FRAME, PLACER_ENCODER, PLACER_INPUT = (240, 320), "efficientnet-lite2", (192, 256)
WARMUP = 1


def _model(size, bf16: bool, encoder: str = "resnet18", decoder_scale: float = 0.0,
           channels_last: bool = False) -> CLIPUNet:
    """Random weights throughout (speed does not depend on them; no weights file read);
    channels_last under bf16 always, in fp32 when asked."""
    torch.manual_seed(0)
    model = CLIPUNet(ModelConfig(encoder=encoder, text_encoder="learned", input_size=size,
                                 clip_random_init=encoder == "clip-rn50",
                                 decoder_scale=decoder_scale), pretrained=False)
    return model.to(memory_format=torch.channels_last) if channels_last or bf16 else model


def _input(batch: int, size, channels_last: bool) -> torch.Tensor:
    x = torch.rand(batch, 3, *size)
    return x.contiguous(memory_format=torch.channels_last) if channels_last else x


def train_stepper(size, bf16: bool, batch: int, encoder: str = "resnet18",
                  recipe: bool = False, decoder_scale: float = 0.0,
                  channels_last: bool = False, onnx_encoder: bool = False):
    """A function that runs one optimiser step and returns its seconds; `recipe`: the
    batch dice + pos-weighted BCE loss; channels_last as `_model`; `onnx_encoder`: the
    frozen encoder in ONNX Runtime, as the fp32 training loop runs it."""
    layout = channels_last or bf16
    model = _model(size, bf16, encoder, decoder_scale, layout).train()
    frozen = (onnx_frozen_encoder(model, bf16=bf16, world=1, batch=batch, size=size)
              if onnx_encoder else None)
    opt = torch.optim.AdamW([p for p in model.parameters() if p.requires_grad], lr=1e-4,
                            foreach=True)
    x, ids = _input(batch, size, layout), torch.arange(batch) % 9
    target = (torch.rand(batch, 1, *size) > 0.7).float()

    def step() -> float:
        t0 = time.perf_counter()
        if frozen is not None:
            logits = model.decode(frozen(x), ids, size)
        else:
            with torch.autocast("cpu", dtype=torch.bfloat16, enabled=bf16):
                logits = model(x, ids)
        loss = (placement_loss(logits, target, dice="batch", bce_weight=1.0, bce_pos_weight=5.0)
                if recipe else dice_loss(logits, target))
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        return time.perf_counter() - t0
    return step


def train_step_seconds(size, bf16: bool, batch: int, steps: int) -> list[float]:
    """Seconds per optimiser step of the resnet18 model (dice loss)."""
    step = train_stepper(size, bf16, batch)
    return [step() for _ in range(WARMUP + steps)][WARMUP:]


def augment_seconds(size, images: int) -> list[float]:
    """Seconds to augment one training image and its target (the loop's data path)."""
    g = torch.Generator().manual_seed(0)
    image, maps = torch.rand(3, *size), {"target": torch.zeros(*size, dtype=torch.uint8)}
    times = []
    for _ in range(WARMUP + images):
        t0 = time.perf_counter()
        augment(image, maps, g)
        times.append(time.perf_counter() - t0)
    return times[WARMUP:]


def inference_seconds(size, bf16: bool, frames: int, encoder: str, batch: int) -> list[float]:
    """Seconds per image (a batch's time divided by its size)."""
    model = _model(size, bf16, encoder).eval()
    x, ids = _input(batch, size, bf16), torch.arange(batch) % 9
    times = []
    with torch.no_grad(), torch.autocast("cpu", dtype=torch.bfloat16, enabled=bf16):
        for _ in range(WARMUP + frames):
            t0 = time.perf_counter()
            torch.sigmoid(model(x, ids).float())
            times.append((time.perf_counter() - t0) / batch)
    return times[WARMUP:]


def head_seconds(steps: int) -> dict[str, list[float]]:
    """Forward + backward seconds of the shipped architecture's head alone (its last
    three stages and 1x1 output conv, on a training batch), in the order the official code
    runs it (the last x2 upsampling before the conv) and as the model runs it (after:
    `_head_before_upsampling`, then the upsampling), timed alternately."""
    model = _model(RECIPE_SIZE, False, PLACER_ENCODER, shipped_decoder_scale(), True).train()
    width = model.head[0][0].body[0].in_channels
    x = torch.rand(RECIPE_BATCH, width, RECIPE_SIZE[0] // 4, RECIPE_SIZE[1] // 4)
    x = x.contiguous(memory_format=torch.channels_last).requires_grad_()
    upsample = model.head[-2][-1]
    orders = {"upsample_then_conv": model.head,
              "conv_then_upsample": lambda x: upsample(_head_before_upsampling(model.head, x))}
    times = {k: [] for k in orders}
    for i in range(WARMUP + steps):
        for k, head in orders.items():
            t0 = time.perf_counter()
            F.interpolate(head(x), size=RECIPE_SIZE, mode="bilinear",
                          align_corners=False).sum().backward()
            if i >= WARMUP:
                times[k].append(time.perf_counter() - t0)
    return times


def measure_inference(args, modes) -> list[dict]:
    rows = []
    for encoder in ENCODERS:
        for size in INFER_SIZES:
            for batch in (1, 8):
                for mode in modes:
                    t = inference_seconds(size, mode == "bf16", args.frames, encoder, batch)
                    row = {"encoder": encoder, "size": list(size), "batch": batch,
                           "precision": mode, "ms_per_image": round(1e3 * statistics.median(t), 1)}
                    rows.append(row)
                    print(f"infer {encoder:9s} {size[0]}x{size[1]} batch {batch} {mode}: "
                          f"{row['ms_per_image']:7.1f} ms/image")
    return rows


def measure_training(args, modes) -> list[dict]:
    rows = []
    for size in TRAIN_SIZES:
        for mode in modes:
            t = train_step_seconds(size, mode == "bf16", args.batch, args.steps)
            row = {"encoder": "resnet18", "size": list(size), "batch": args.batch,
                   "precision": mode, "images_per_s": round(args.batch / statistics.median(t), 1)}
            rows.append(row)
            print(f"train resnet18 {size[0]}x{size[1]} batch {args.batch} {mode}: "
                  f"{row['images_per_s']:6.1f} images/s")
    return rows


def measure_recipe(args, modes) -> dict:
    """Per encoder, the recipe's step in fp32 in the default layout and channels_last with
    the encoder in torch (the training loop before), fp32 channels_last with a frozen
    encoder in ONNX Runtime (the loop's fp32 now), and bf16 channels_last where the CPU has
    it, timed alternately (the same load for all)."""
    rows, notes = [], []
    for encoder in RECIPE_ENCODERS:
        if encoder not in ENCODER_CHANNELS:
            notes.append(f"encoder {encoder} not available: its rows are skipped")
            print(notes[-1])
            continue
        scale = shipped_decoder_scale() if encoder == PLACER_ENCODER else 0.0
        frozen = encoder != "resnet18"
        variants = ([("fp32", False, "torch"), ("fp32", True, "torch")]
                    + [("fp32", True, "onnxruntime")] * frozen
                    + [("bf16", True, "torch")] * ("bf16" in modes))
        steppers = {v: train_stepper(RECIPE_SIZE, v[0] == "bf16", RECIPE_BATCH, encoder,
                                     recipe=True, decoder_scale=scale, channels_last=v[1],
                                     onnx_encoder=v[2] == "onnxruntime")
                    for v in variants}
        times = {v: [] for v in variants}
        for i in range(WARMUP + args.recipe_steps):
            for v, step in steppers.items():
                t = step()
                if i >= WARMUP:
                    times[v].append(t)
        for (mode, layout, runtime), t in times.items():
            step = statistics.median(t)
            row = {"encoder": encoder, "encoder_frozen": frozen,
                   "decoder_scale": scale, "size": list(RECIPE_SIZE), "batch": RECIPE_BATCH,
                   "precision": mode, "channels_last": layout, "encoder_runtime": runtime,
                   "median_step_s": round(step, 3),
                   "images_per_s": round(RECIPE_BATCH / step, 1)}
            rows.append(row)
            print(f"recipe {encoder:18s} {RECIPE_SIZE[0]}x{RECIPE_SIZE[1]} batch {RECIPE_BATCH} "
                  f"{mode} {'channels_last' if layout else 'contiguous':13s} encoder in "
                  f"{runtime:11s}: "
                  f"{row['images_per_s']:6.1f} images/s ({step:.2f} s/step)")
    aug = round(1e3 * statistics.median(augment_seconds(RECIPE_SIZE, 2 * args.recipe_steps)), 1)
    print(f"augment {RECIPE_SIZE[0]}x{RECIPE_SIZE[1]}: {aug} ms/image")
    head = {}
    if PLACER_ENCODER in ENCODER_CHANNELS:
        for order, t in head_seconds(4 * args.recipe_steps).items():
            head[order] = round(1e3 * statistics.median(t), 1)
            print(f"head alone, forward + backward, batch {RECIPE_BATCH}, {order}: "
                  f"{head[order]} ms")
    return {"rows": rows, "augment_ms_per_image": aug, "head_ms_forward_backward": head,
            "notes": notes}


def placer_seconds(placer: SemanticPlacer, frames: int) -> list[float]:
    image = torch.randint(0, 256, (*PLACER_FRAME, 3), dtype=torch.uint8).numpy()
    times = []
    for _ in range(WARMUP + frames):
        t0 = time.perf_counter()
        placer.predict(image, "cushion")
        times.append(time.perf_counter() - t0)
    return times[WARMUP:]


def decoding_seconds(decode, frames: int) -> list[float]:
    """A decoding of the map alone, on a map of object-sized bumps over a broad region."""
    y, x = np.mgrid[:PLACER_FRAME[0], :PLACER_FRAME[1]]
    prob = np.full(PLACER_FRAME, 0.55, np.float32)
    for cy, cx in [(60, 80), (120, 220), (200, 150)]:
        prob += 0.4 * np.exp(-((y - cy) ** 2 + (x - cx) ** 2) / 200.0).astype(np.float32)
    times = []
    for _ in range(WARMUP + frames):
        t0 = time.perf_counter()
        decode(prob)
        times.append(time.perf_counter() - t0)
    return times[WARMUP:]


def layout_rows(frames: int, scale: float) -> list[dict]:
    """The placer's folded fp32 network alone, channels_last (as the placer runs it)
    against the default layout, timed alternately on one input."""
    placer = SemanticPlacer(_model(PLACER_INPUT, False, PLACER_ENCODER, scale), precision="fp32",
                            runtime="torch")
    nets = {"channels_last": placer.model,
            "contiguous": copy.deepcopy(placer.model).to(memory_format=torch.contiguous_format)}
    x = torch.rand(1, 3, *PLACER_INPUT)
    inputs = {"channels_last": x.contiguous(memory_format=torch.channels_last),
              "contiguous": x}
    condition = placer.model.text.encode(["cushion"])
    times = {k: [] for k in nets}
    with torch.inference_mode():
        for i in range(WARMUP + max(4, frames)):
            for k, net in nets.items():
                t0 = time.perf_counter()
                net(inputs[k], condition)
                if i >= WARMUP:
                    times[k].append(time.perf_counter() - t0)
    rows = []
    for k, t in times.items():
        rows.append({"part": "network_layout", "input": list(PLACER_INPUT), "precision": "fp32",
                     "layout": k, "ms_per_frame": round(1e3 * statistics.median(t), 1)})
        print(f"network alone fp32 {k}: {rows[-1]['ms_per_frame']:6.1f} ms/frame")
    return rows


def shipped_decoder_scale() -> float:
    """The shipped model's decoder width: the placer rows time its architecture."""
    return read_model_config(DEFAULT_MODEL)["model"]["decoder_scale"]


def measure_placer(args, modes) -> list[dict]:
    """The placer as it runs (BatchNorm folded; in fp32 ONNX Runtime, under bf16 the frozen
    graph) against the same folded network as a frozen graph, run eagerly, and the unfolded
    one, timed alternately per precision (the same load for all); the frames include the
    decoding into discs, which is also timed alone."""
    if PLACER_ENCODER not in ENCODER_CHANNELS:
        print(f"encoder {PLACER_ENCODER} not available: placer rows skipped")
        return []
    rows = []
    scale = shipped_decoder_scale()
    for mode in modes:
        variants = {("folded", "graph"): SemanticPlacer(
            _model(PLACER_INPUT, False, PLACER_ENCODER, scale), precision=mode, runtime="torch")}
        if mode == "fp32":
            variants[("folded", "onnxruntime")] = SemanticPlacer(
                _model(PLACER_INPUT, False, PLACER_ENCODER, scale), precision=mode,
                runtime="onnxruntime")
        eager = SemanticPlacer(_model(PLACER_INPUT, False, PLACER_ENCODER, scale),
                               precision=mode, runtime="torch")
        eager.network = eager.model.coarse_logits
        unfolded = SemanticPlacer(_model(PLACER_INPUT, False, PLACER_ENCODER, scale),
                                  precision=mode, runtime="torch")
        unfolded.network = _model(PLACER_INPUT, mode == "bf16", PLACER_ENCODER, scale).eval().to(
            unfolded.dtype).coarse_logits
        variants |= {("folded", "eager"): eager, ("unfolded", "eager"): unfolded}
        times = {k: [] for k in variants}
        for _ in range(max(1, args.frames // 4)):
            for k, placer in variants.items():
                times[k] += placer_seconds(placer, 4)
        for (kind, run), t in times.items():
            row = {"encoder": PLACER_ENCODER, "decoder_scale": scale,
                   "frame": list(PLACER_FRAME),
                   "input": list(PLACER_INPUT), "precision": mode, "batchnorm": kind,
                   "run": run, "ms_per_frame": round(1e3 * statistics.median(t), 1)}
            rows.append(row)
            print(f"placer {PLACER_ENCODER} {PLACER_FRAME[0]}x{PLACER_FRAME[1]} frame "
                  f"({PLACER_INPUT[0]}x{PLACER_INPUT[1]} input) {mode} {kind} {run}: "
                  f"{row['ms_per_frame']:6.1f} ms/frame")
    rows += layout_rows(args.frames, scale)
    decodings = {
        "peak_discs": (lambda p: peak_discs(p, PEAK_AREAS["cushion"], PEAK_COUNT, PEAK_DROP),
                       {"peak_count": PEAK_COUNT, "peak_area": PEAK_AREAS["cushion"],
                        "peak_drop": PEAK_DROP}),
        "peak_regions": (lambda p: peak_regions(p, PEAK_FRACTION, PEAK_MARGINS["cushion"]),
                         {"peak_fraction": PEAK_FRACTION,
                          "peak_margin": PEAK_MARGINS["cushion"]})}
    for part, (decode, settings) in decodings.items():
        ms = round(1e3 * statistics.median(decoding_seconds(decode, 10 * args.frames)), 2)
        rows.append({"part": part, "frame": list(PLACER_FRAME), **settings, "ms_per_frame": ms})
        print(f"{part} alone (cushion), {PLACER_FRAME[0]}x{PLACER_FRAME[1]}: {ms} ms/frame")
    return rows


PARTS = {"inference": measure_inference, "training": measure_training,
         "recipe_training": measure_recipe, "placer": measure_placer}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=4)
    parser.add_argument("--frames", type=int, default=4)
    parser.add_argument("--batch", type=int, default=8, help="training batch size")
    parser.add_argument("--recipe-steps", type=int, default=4,
                        help="timed steps of the 192x256 batch-16 recipe rows")
    parser.add_argument("--parts", nargs="+", choices=list(PARTS), default=list(PARTS),
                        help="measure only these; the others are kept from --out as they were")
    parser.add_argument("--out", default=str(Path(__file__).parent / "results" / "model.json"))
    args = parser.parse_args()

    modes = ("fp32", "bf16") if cpu_has_bf16() else ("fp32",)
    out = Path(args.out)
    result = json.loads(out.read_text()) if out.exists() and set(args.parts) != set(PARTS) \
        else {}
    machines = result.setdefault("machine_by_part", {})
    for part in PARTS:  # parts kept from an older run keep the machine they ran on
        if part in result and part not in machines and "machine" in result:
            machines[part] = result["machine"]
    result.update({"benchmark": "model", "machine": machine_info(),
                   "bf16_available": cpu_has_bf16()})
    load = result.setdefault("load_average", {})
    for part in args.parts:
        result[part] = PARTS[part](args, modes)
        machines[part] = result["machine"]
        load[part] = [round(v, 2) for v in os.getloadavg()]  # others share these cores
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=2) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
