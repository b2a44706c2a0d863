"""CLIP-UNet speed on this CPU: training images/s and inference ms/frame of the resnet18
encoder model at 240x320 and 128x160, fp32 against bf16 autocast + channels_last, measured
in the same run (medians over timed steps after warm-up). Writes
benchmarks/results/model_speed.json.

    .venv/bin/python benchmarks/model_speed.py [--steps 6] [--frames 10] [--batch 8]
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

SIZES = ((240, 320), (128, 160))
WARMUP = 2


def _model(size, bf16: bool) -> CLIPUNet:
    torch.manual_seed(0)
    model = CLIPUNet(ModelConfig(encoder="resnet18", text_encoder="learned", input_size=size))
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


def inference_seconds(size, bf16: bool, frames: int) -> list[float]:
    model = _model(size, bf16).eval()
    x, ids = _input(1, size, bf16), torch.tensor([0])
    times = []
    with torch.no_grad(), torch.autocast("cpu", dtype=torch.bfloat16, enabled=bf16):
        for _ in range(WARMUP + frames):
            t0 = time.perf_counter()
            torch.sigmoid(model(x, ids).float())
            times.append(time.perf_counter() - t0)
    return times[WARMUP:]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=6)
    parser.add_argument("--frames", type=int, default=10)
    parser.add_argument("--batch", type=int, default=8)
    parser.add_argument("--out", default=str(Path(__file__).parent / "results" /
                                             "model_speed.json"))
    args = parser.parse_args()

    modes = ("fp32", "bf16") if cpu_has_bf16() else ("fp32",)
    results = {}
    for size in SIZES:
        for mode in modes:
            bf16 = mode == "bf16"
            step = statistics.median(train_step_seconds(size, bf16, args.batch, args.steps))
            frame = statistics.median(inference_seconds(size, bf16, args.frames))
            key = f"resnet18_{size[0]}x{size[1]}_{mode}"
            results[key] = {"train_images_per_s": round(args.batch / step, 2),
                            "train_step_ms": round(1e3 * step, 1),
                            "inference_ms_per_frame": round(1e3 * frame, 2)}
            print(f"{key:24s} train {args.batch / step:6.1f} img/s (batch {args.batch})  "
                  f"inference {1e3 * frame:7.1f} ms/frame (batch 1)", flush=True)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"benchmark": "model_speed", "machine": machine_info(),
                               "torch_threads": torch.get_num_threads(),
                               "batch": args.batch, "train_steps": args.steps,
                               "inference_frames": args.frames, "results": results},
                              indent=2) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
