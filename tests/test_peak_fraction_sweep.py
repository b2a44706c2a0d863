"""scripts/peak_fraction_sweep.py's rule: per category, the tightest cut whose regions are
still as large as the objects, and those picks' figures combined."""

import importlib.util
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "peak_fraction_sweep.py"
spec = importlib.util.spec_from_file_location("peak_fraction_sweep", SCRIPT)
sweep = importlib.util.module_from_spec(spec)
spec.loader.exec_module(sweep)


def _row(area, regions, recalls):
    """A disc row: median region (px) and target recall (mean, images) per category."""
    return {"peak_fraction": 0.0, "peak_margin": 0.0, "peak_area": area,
            "median_region_px_per_category": regions,
            "per_category": {c: {"images": n, "target recall": {"mean": m, "n": n}}
                             for c, (m, n) in recalls.items()}}


def test_the_rule_picks_the_smallest_disc_as_large_as_the_objects_and_combines():
    result = {"median_object_px": 900.0,
              "median_object_px_per_category": {"book": 500.0, "cushion": 1000.0},
              "rows": [
                  _row(0.02, {"book": 1200.0, "cushion": 950.0},
                       {"book": (0.2, 10), "cushion": (0.6, 30)}),
                  _row(0.01, {"book": 520.0, "cushion": 700.0},
                       {"book": (0.3, 10), "cushion": (0.9, 30)}),
                  _row(0.03, {"book": 1500.0, "cushion": 1300.0},
                       {"book": (0.1, 10), "cushion": (0.5, 30)}),
                  {**_row(0.0, {}, {}), "peak_margin": 2.0}]}
    chosen = sweep.by_rule(result, "peak_area")
    # books: 0.01 reaches their own 500 px; cushions: the floor is the overall 900 px
    assert chosen["picks"] == {"book": 0.01, "cushion": 0.02}
    assert chosen["figures"]["target recall"] == pytest.approx(100 * (0.3 * 10 + 0.6 * 30) / 40,
                                                               abs=0.05)


def test_with_no_cut_large_enough_the_rule_takes_the_loosest():
    result = {"median_object_px": 900.0, "median_object_px_per_category": {"vase": 1000.0},
              "rows": [_row(0.01, {"vase": 300.0}, {"vase": (0.5, 4)}),
                       _row(0.02, {"vase": 600.0}, {"vase": (0.4, 4)})]}
    assert sweep.by_rule(result, "peak_area")["picks"] == {"vase": 0.02}
