"""An evaluation written for people: metrics.json, Markdown tables, a bar chart, a grid of
qualitative overlays; and `compare`, one table across methods like the paper's Table 1.

Every file is written atomically. Figures are stored as fractions in JSON and shown as
percentages in tables and charts.
"""

import io
import json
import math
import statistics
from pathlib import Path

import cv2
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from sp_drake.errors import ConfigError
from sp_drake.evaluation import FIGURES, Evaluation
from sp_drake.files import atomic_write_bytes, atomic_write_text, write_png
from sp_drake.overlay import overlay, side_by_side

METRICS_FILE = "metrics.json"
TILE_WIDTH = 320


def _finite(x):
    return None if x is None or (isinstance(x, float) and math.isnan(x)) else x


def _score_dict(score) -> dict | None:
    if score is None:
        return None
    return {"tp": score.tp, "fp": score.fp, "fn": score.fn,
            "precision": _finite(score.precision), "recall": _finite(score.recall)}


def summary(evaluation: Evaluation, *, config: dict | None = None, seed: int = 0,
            n_resamples: int = 1000) -> dict:
    """Everything metrics.json holds."""
    seconds = [r.seconds for r in evaluation.results]
    return {
        "method": evaluation.method,
        "config": config or {},
        "mode": evaluation.mode,
        "threshold": evaluation.threshold,
        "images": len(evaluation.results),
        "bootstrap": {"resamples": n_resamples, "seed": seed},
        "median_predict_ms": round(1e3 * statistics.median(seconds), 3) if seconds else None,
        "figures": evaluation.figures(seed=seed, n_resamples=n_resamples),
        "per_category": evaluation.per_category(seed=seed, n_resamples=n_resamples),
        "per_image": [{"sample_id": r.sample_id, "category": r.category,
                       "target": _score_dict(r.target), "surfaces": _score_dict(r.surfaces),
                       "receptacles": _score_dict(r.receptacles)}
                      for r in evaluation.results],
    }


def _pct(figure: dict) -> str:
    return "—" if figure["mean"] is None else f"{100 * figure['mean']:.1f}"


def _ci(figure: dict) -> str:
    return "—" if figure["ci95"] is None else "{:.1f}–{:.1f}".format(*(100 * v for v in
                                                                      figure["ci95"]))


def markdown(data: dict) -> str:
    """The report's Markdown: overall figures with counts and intervals, then per category."""
    lines = [f"# SP evaluation: {data['method']}", "",
             f"{data['images']} images, `{data['mode']}` metrics, IoP threshold "
             f"{data['threshold']}; means over the images where each figure is defined, "
             f"95% bootstrap intervals ({data['bootstrap']['resamples']} resamples).", "",
             "| figure | mean (%) | 95% CI (%) | images |", "|---|---:|---:|---:|"]
    for name in FIGURES:
        f = data["figures"][name]
        lines.append(f"| {name} | {_pct(f)} | {_ci(f)} | {f['n']} |")
    lines += ["", "## Per category (mean %, images in parentheses)", "",
              "| category | images | " + " | ".join(FIGURES) + " |",
              "|---|---:|" + "---:|" * len(FIGURES)]
    for category, figures in data["per_category"].items():
        cells = [f"{_pct(figures[n])} ({figures[n]['n']})" for n in FIGURES]
        lines.append(f"| {category} | {figures['images']} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def bar_chart(data: dict) -> bytes:
    """PNG bytes: one bar per figure (percent) with its 95% interval and image count."""
    fig = Figure(figsize=(8, 3.6), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    names = list(FIGURES)
    means = [100 * (data["figures"][n]["mean"] or 0.0) for n in names]
    err = np.zeros((2, len(names)))
    for i, n in enumerate(names):
        ci = data["figures"][n]["ci95"]
        if ci is not None:
            err[:, i] = [max(0.0, means[i] - 100 * ci[0]), max(0.0, 100 * ci[1] - means[i])]
    ax.bar(range(len(names)), means, yerr=err, capsize=4, color="#4c72b0")
    ax.set_xticks(range(len(names)),
                  [f"{n}\nn={data['figures'][n]['n']}" for n in names])
    ax.set_ylim(0, 105)
    ax.set_ylabel("%")
    ax.set_title(f"{data['method']} ({data['images']} images, {data['mode']} metrics)")
    ax.tick_params(axis="x", labelsize=8)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    return buf.getvalue()


def _tile(image: np.ndarray, caption: str, size: tuple[int, int]) -> np.ndarray:
    tile = cv2.resize(image, size, interpolation=cv2.INTER_AREA)
    cv2.putText(tile, caption, (5, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 0, 0), 3,
                cv2.LINE_AA)
    cv2.putText(tile, caption, (5, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (255, 255, 255), 1,
                cv2.LINE_AA)
    return tile


def example_grid(evaluation: Evaluation) -> np.ndarray | None:
    """Rows of image | target GT | surface GT | prediction for the kept examples."""
    if not evaluation.examples:
        return None
    h, w = evaluation.examples[0].rgb.shape[:2]
    size = (TILE_WIDTH, max(1, round(h * TILE_WIDTH / w)))
    rows = []
    for ex in evaluation.examples:
        rows.append(side_by_side([
            _tile(ex.rgb, f"{ex.category} ({ex.sample_id})", size),
            _tile(overlay(ex.rgb, ex.target), "target", size),
            _tile(overlay(ex.rgb, ex.surfaces), "surfaces", size),
            _tile(overlay(ex.rgb, ex.prediction, color=(255, 60, 60)), evaluation.method, size),
        ]))
    gap = np.full((4, rows[0].shape[1], 3), 255, np.uint8)
    return np.concatenate([x for row in rows for x in (row, gap)][:-1], axis=0)


def write_report(evaluation: Evaluation, out_dir, *, config: dict | None = None,
                 seed: int = 0, n_resamples: int = 1000) -> dict[str, Path]:
    """Write metrics.json, report.md, figures.png and examples.png into `out_dir`."""
    out = Path(out_dir)
    data = summary(evaluation, config=config, seed=seed, n_resamples=n_resamples)
    paths = {
        "metrics": atomic_write_text(out / METRICS_FILE, json.dumps(data, indent=2) + "\n"),
        "markdown": atomic_write_text(out / "report.md", markdown(data)),
        "chart": atomic_write_bytes(out / "figures.png", bar_chart(data)),
    }
    grid = example_grid(evaluation)
    if grid is not None:
        paths["examples"] = write_png(out / "examples.png", grid)
    return paths


def compare(report_dirs) -> str:
    """One Markdown table across report folders (percent, with 95% intervals)."""
    rows = ["| report | method | mode | images | " + " | ".join(FIGURES) + " |",
            "|---|---|---|---:|" + "---:|" * len(FIGURES)]
    for folder in report_dirs:
        path = Path(folder) / METRICS_FILE
        try:
            data = json.loads(path.read_text())
            figures = data["figures"]
            cells = [f"{_pct(figures[n])} [{_ci(figures[n])}]" for n in FIGURES]
        except (OSError, ValueError, KeyError, TypeError) as e:
            raise ConfigError(f"{folder}: not a report folder (cannot read {path}: {e})") from None
        rows.append(f"| {Path(folder).name} | {data['method']} | {data['mode']} | "
                    f"{data['images']} | " + " | ".join(cells) + " |")
    return "\n".join(rows) + "\n"
