"""CLIP-UNet speed on this CPU, fp32 against bf16 autocast + channels_last measured in the
same run (medians over timed calls after warm-up):
- inference ms per image at 224x224 and 480x640, batch 1 and 8, for the clip-rn50 encoder
  (random weights: speed does not depend on them) and the shipped resnet18 encoder;
- training images/s of the shipped architecture at its 128x160 input and at 240x320.
Writes benchmarks/results/model.json.

    .venv/bin/python benchmarks/model.py [--steps 4] [--frames 4]
"""

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import machine_info  # noqa: E402

from sp_drake.perception.clip_unet import CLIPUNet, ModelConfig, cpu_has_bf16  # noqa: E402
from sp_drake.training import dice_loss  # noqa: E402

INFER_SIZES = ((224, 224), (480, 640))
TRAIN_SIZES = ((128, 160), (240, 320))
ENCODERS = ("clip-rn50", "resnet18")
WARMUP = 1


def _model(size, bf16: bool, encoder: str = "resnet18") -> CLIPUNet:
    torch.manual_seed(0)
    model = CLIPUNet(ModelConfig(encoder=encoder, text_encoder="learned", input_size=size,
                                 clip_random_init=encoder == "clip-rn50"))
    return model.to(memory_format=torch.channels_last) if bf16 else model


def _input(batch: int, size, bf16: bool) -> torch.Tensor:
    x = torch.rand(batch, 3, *size)
    return x.contiguous(memory_format=torch.channels_last) if bf16 else x


def train_step_seconds(size, bf16: bool, batch: int, steps: int) -> list[float]:
    model = _model(size, bf16).train()
    opt = torch.optim.AdamW(model.parameters(), lr=1e-4, foreach=True)
    x, ids = _input(batch, size, bf16), torch.arange(batch) % 9
    target = (torch.rand(batch, 1, *size) > 0.7).float()
    times = []
    for _ in range(WARMUP + steps):
        t0 = time.perf_counter()
        with torch.autocast("cpu", dtype=torch.bfloat16, enabled=bf16):
            logits = model(x, ids)
        loss = dice_loss(logits, target)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=4)
    parser.add_argument("--frames", type=int, default=4)
    parser.add_argument("--batch", type=int, default=8, help="training batch size")
    parser.add_argument("--out", default=str(Path(__file__).parent / "results" / "model.json"))
    args = parser.parse_args()

    modes = ("fp32", "bf16") if cpu_has_bf16() else ("fp32",)
    inference, training = [], []
    for encoder in ENCODERS:
        for size in INFER_SIZES:
            for batch in (1, 8):
                for mode in modes:
                    t = inference_seconds(size, mode == "bf16", args.frames, encoder, batch)
                    row = {"encoder": encoder, "size": list(size), "batch": batch,
                           "precision": mode, "ms_per_image": round(1e3 * statistics.median(t), 1)}
                    inference.append(row)
                    print(f"infer {encoder:9s} {size[0]}x{size[1]} batch {batch} {mode}: "
                          f"{row['ms_per_image']:7.1f} ms/image")
    for size in TRAIN_SIZES:
        for mode in modes:
            t = train_step_seconds(size, mode == "bf16", args.batch, args.steps)
            row = {"encoder": "resnet18", "size": list(size), "batch": args.batch,
                   "precision": mode, "images_per_s": round(args.batch / statistics.median(t), 1)}
            training.append(row)
            print(f"train resnet18 {size[0]}x{size[1]} batch {args.batch} {mode}: "
                  f"{row['images_per_s']:6.1f} images/s")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"benchmark": "model", "machine": machine_info(),
                               "bf16_available": cpu_has_bf16(), "inference": inference,
                               "training": training}, indent=2) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
