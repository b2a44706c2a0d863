"""A study's answers unblinded with its key and turned into the HP figures: results.json,
results.md (a table shaped like the paper's HP column), hp.png and answers.csv."""

import csv
import io
import json
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from sp_drake.errors import ConfigError
from sp_drake.files import atomic_write_bytes, atomic_write_text
from sp_drake.study import stats
from sp_drake.study.layout import RESULTS_DIR, load_key, load_study
from sp_drake.study.store import Store


def unblinded_answers(root) -> tuple[list[str], list[tuple[str, str, tuple[str, ...]]], list,
                                     dict]:
    """The method labels, every answer as (participant, item, methods best first), the
    stored answers, and the key."""
    study = load_study(root)
    key = load_key(root)
    stored = Store(study).answers()
    answers = []
    for a in stored:
        letters = key["items"].get(a.item, {}).get("candidates")
        if letters is None:
            raise ConfigError(f"{root}: answer for item {a.item!r} that the key does not know")
        answers.append((a.participant, a.item, tuple(letters[c] for c in a.ranking)))
    return list(key["methods"]), answers, stored, key


def compute(root, *, seed: int = 0, n_resamples: int = 1000) -> dict:
    methods, answers, _, _ = unblinded_answers(root)
    return {
        "methods": methods,
        "answers": len(answers),
        "participants": len({p for p, _, _ in answers}),
        "images": len({i for _, i, _ in answers}),
        "bootstrap": {"resamples": n_resamples, "seed": seed, "over": "participants"},
        "ranked_best": stats.ranked_best(answers, methods, seed=seed, n_resamples=n_resamples),
        "mean_rank": stats.mean_ranks(answers, methods),
        "wins": stats.win_matrix(answers, methods),
        "plackett_luce": stats.plackett_luce(answers, methods),
        "kendalls_w": stats.kendalls_w(answers, methods),
    }


def _pct(x) -> str:
    return "—" if x is None else f"{100 * x:.1f}"


def markdown(data: dict) -> str:
    """The HP table (paper: % of answers ranking the method first), then the pairwise
    wins and the agreement."""
    methods = data["methods"]
    w = data["kendalls_w"]
    lines = [f"# Human preference: {data['answers']} rankings by {data['participants']} "
             f"participants of {data['images']} images", "",
             "HP = % of rankings that put the method first; 95% bootstrap intervals over "
             f"participants ({data['bootstrap']['resamples']} resamples).", "",
             "| method | HP (%) | 95% CI (%) | mean rank | Plackett–Luce worth (%) |",
             "|---|---:|---:|---:|---:|"]
    for m in methods:
        best = data["ranked_best"][m]
        ci = "—" if best["ci95"] is None else "{}–{}".format(*map(_pct, best["ci95"]))
        rank = data["mean_rank"][m]
        lines.append(f"| {m} | {_pct(best['share'])} | {ci} | "
                     f"{'—' if rank is None else f'{rank:.2f}'} | "
                     f"{_pct(data['plackett_luce'][m])} |")
    lines += ["", "## Pairwise: % of rankings with the row above the column", "",
              "| | " + " | ".join(methods) + " |", "|---|" + "---:|" * len(methods)]
    for m, row in zip(methods, data["wins"]):
        lines.append(f"| {m} | " + " | ".join(_pct(x) for x in row) + " |")
    per_image = "—" if w["per_image"] is None else f"{w['per_image']:.3f}"
    overall = "—" if w["overall"] is None else f"{w['overall']:.3f}"
    lines += ["", f"Agreement (Kendall's W): {per_image} per image (mean over the "
                  f"{w['images']} images ranked by two or more people), {overall} over all "
                  "rankings.", ""]
    return "\n".join(lines)


def chart(data: dict) -> bytes:
    """PNG bytes: % ranked best per method with its 95% interval."""
    fig = Figure(figsize=(max(4.0, 1.3 * len(data["methods"])), 3.6), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    methods = data["methods"]
    shares = [100 * (data["ranked_best"][m]["share"] or 0.0) for m in methods]
    err = np.zeros((2, len(methods)))
    for j, m in enumerate(methods):
        ci = data["ranked_best"][m]["ci95"]
        if ci is not None:
            err[:, j] = [max(0.0, shares[j] - 100 * ci[0]), max(0.0, 100 * ci[1] - shares[j])]
    ax.bar(range(len(methods)), shares, yerr=err, capsize=4, color="#4c72b0")
    ax.set_xticks(range(len(methods)), methods)
    ax.set_ylim(0, 105)
    ax.set_ylabel("ranked best (%)")
    ax.set_title(f"Human preference ({data['answers']} rankings, "
                 f"{data['participants']} participants)")
    ax.tick_params(axis="x", labelsize=8)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    return buf.getvalue()


def answers_csv(root) -> str:
    """Every answer, one row: who, which image, when, and the methods best first."""
    methods, answers, stored, key = unblinded_answers(root)
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(["participant", "item", "source", "object", "answered_unix",
                     "ranking_letters"] + [f"rank_{i + 1}" for i in range(len(methods))])
    for a, (_, _, ranked) in zip(stored, answers):
        entry = key["items"][a.item]
        writer.writerow([a.participant, a.item, entry["source"], entry["object"],
                         f"{a.answered:.3f}", "".join(a.ranking), *ranked])
    return buf.getvalue()


def write_results(root, out=None, *, seed: int = 0, n_resamples: int = 1000) -> dict:
    """Write results.json, results.md, hp.png and answers.csv into `out` (default:
    the study's results/ folder); returns the figures and the paths."""
    out = Path(out) if out is not None else Path(root) / RESULTS_DIR
    data = compute(root, seed=seed, n_resamples=n_resamples)
    paths = {
        "json": atomic_write_text(out / "results.json", json.dumps(data, indent=2) + "\n"),
        "markdown": atomic_write_text(out / "results.md", markdown(data)),
        "chart": atomic_write_bytes(out / "hp.png", chart(data)),
        "csv": atomic_write_text(out / "answers.csv", answers_csv(root)),
    }
    return {"data": data, "paths": paths}
