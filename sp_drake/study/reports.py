"""Study images from evaluation reports: the masks are predicted again.

A report keeps scores, not masks, but its metrics.json records the dataset, split, method
and options it ran with. So the study rebuilds each method from that record and predicts
the chosen samples again, scoring every new mask as the evaluation did: where a score
differs from the report's (the method changed since, e.g. a retrained model), the
mismatch is counted in the study's key and logged, never hidden.
"""

import json
import logging
from pathlib import Path

import numpy as np
from tqdm import tqdm

from sp_drake.errors import ConfigError, ImageError
from sp_drake.evaluation import score_sample
from sp_drake.report import METRICS_FILE
from sp_drake.study.make import StudyImage, check_available

log = logging.getLogger(__name__)

SCORED = ("target", "surfaces", "receptacles")


def _option(value):
    """Report options are stored as text; turn them back into what the method takes."""
    if value == "None":
        return None
    try:
        return int(value)
    except (TypeError, ValueError):
        return value


def read_report(folder) -> dict:
    """A report's metrics.json, checked for what re-prediction needs."""
    path = Path(folder) / METRICS_FILE
    try:
        data = json.loads(path.read_text())
        config = data["config"]
        _ = (config["data"], config["split"], config["method"], data["per_image"])
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise ConfigError(f"{folder}: not an evaluation report with its configuration "
                          f"(cannot read {path}: {e!r})") from None
    return data


def _score_triplets(result) -> dict:
    return {name: None if getattr(result, name) is None else
            [getattr(result, name).tp, getattr(result, name).fp, getattr(result, name).fn]
            for name in SCORED}


def _report_triplets(record: dict) -> dict:
    return {name: None if record.get(name) is None else
            [record[name]["tp"], record[name]["fp"], record[name]["fn"]] for name in SCORED}


def images_from_reports(report_dirs, *, images: int, seed: int, data=None,
                        progress: bool = False) -> tuple[list[StudyImage], list[str], dict]:
    """Pick `images` samples shared by every report (seeded) and predict them with every
    report's method. Returns the images, the method labels (report folder names) and the
    sources record for the key. `data` replaces the reports' dataset root (moved data)."""
    from sp_drake.data.dataset import SPDataset
    from sp_drake.perception.methods import make_method

    reports = {Path(d).name: read_report(d) for d in report_dirs}
    if len(reports) != len(report_dirs):
        raise ConfigError("report folders must have distinct names (they label the methods "
                          f"in the results): {[str(d) for d in report_dirs]}")
    configs = {label: r["config"] for label, r in reports.items()}
    splits = {c["split"] for c in configs.values()}
    roots = {c["data"] for c in configs.values()}
    if len(splits) != 1 or (data is None and len(roots) != 1):
        raise ConfigError("the reports were made on different data: " + "; ".join(
            f"{label}: {c['data']} ({c['split']})" for label, c in configs.items()))
    root = Path(data) if data is not None else Path(roots.pop())
    split = splits.pop()
    per_image = {label: {rec["sample_id"]: rec for rec in r["per_image"]}
                 for label, r in reports.items()}
    first = next(iter(reports.values()))
    shared = [rec["sample_id"] for rec in first["per_image"]
              if all(rec["sample_id"] in ids for ids in per_image.values())]
    check_available(len(shared), images)
    chosen = sorted(np.random.default_rng(seed).choice(len(shared), images, replace=False))
    dataset = SPDataset(root, split)
    index = {r["id"]: i for i, r in enumerate(dataset.records)}
    methods = {label: make_method(c["method"], **{k: _option(v) for k, v in
                                                  c.get("options", {}).items()})
               for label, c in configs.items()}
    mismatches = {label: 0 for label in reports}
    out = []
    for i in tqdm(chosen, desc="study: predict", disable=not progress, unit="img"):
        sample_id = shared[i]
        if sample_id not in index:
            raise ConfigError(f"sample {sample_id} of the reports is not in {root} ({split})")
        s = dataset.raw(index[sample_id])
        masks = {}
        for label, method in methods.items():
            prob = np.asarray(method.predict(s.rgb, s.category, target=s.target,
                                             labels=s.labels, depth=s.depth,
                                             intrinsics=s.intrinsics))
            if prob.shape != s.rgb.shape[:2]:
                raise ImageError(f"{label}: predicted a {prob.shape} map for sample "
                                 f"{sample_id} of size {s.rgb.shape[:2]}")
            result = score_sample(prob, s, mode=reports[label]["mode"],
                                  threshold=reports[label]["threshold"])
            if _score_triplets(result) != _report_triplets(per_image[label][sample_id]):
                mismatches[label] += 1
            masks[label] = prob > 0.5
        out.append(StudyImage(sample_id, s.category, s.rgb, masks))
    for label, n in mismatches.items():
        if n:
            log.warning("%s: %d of %d re-predicted masks score differently from the report "
                        "(the method changed since it was made)", label, n, len(out))
    sources = {"from": "reports", "data": str(root), "split": split,
               "methods": {label: {"report": str(Path(d)), "method": configs[label]["method"],
                                   "options": configs[label].get("options", {}),
                                   "score_mismatches": mismatches[label]}
                           for label, d in zip(reports, report_dirs)}}
    return out, list(reports), sources
