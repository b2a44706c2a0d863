"""Which ranking of the SP regions (`MapConfig.goal_order`) would have sent the robot to a
valid receptacle: from an eSP run's episode records (`goal_candidates`: the regions on the
map when the goal was chosen, with the receptacle kinds under them by the simulator), the
share of episodes whose first region under each order lies on a valid receptacle, next to
the share with any valid region at all (what a perfect ranking reaches). Exploration does
not depend on the order, so one run measures every order; what happens after the choice
(reaching, placing) does, so this bounds the choice only.

    .venv/bin/python scripts/goal_order_study.py --run runs/esp_val --method clip-unet \
        [--out reports/goal_order_val.json]
"""

import argparse
import json
from collections import defaultdict
from pathlib import Path

from sp_drake.files import atomic_write_text
from sp_drake.perception.semantic_map import GOAL_ORDERS


def first_valid(candidates: list[dict], order: str) -> bool:
    key = GOAL_ORDERS[order]
    return bool(max(candidates, key=key)["valid"])


def study(records: list[dict]) -> dict:
    """Counts per order (and "any"), overall and per category, over the episodes whose map
    had a region to choose from; `episodes` counts them all."""
    rows = defaultdict(lambda: defaultdict(int))
    for r in records:
        for group in ("all", r["category"]):
            rows[group]["episodes"] += 1
            rows[group]["success"] += int(r["success"])
            candidates = r.get("goal_candidates") or []
            if not candidates:
                continue
            rows[group]["with_regions"] += 1
            rows[group]["any"] += int(any(c["valid"] for c in candidates))
            for order in GOAL_ORDERS:
                rows[group][order] += int(first_valid(candidates, order))
    return {group: dict(counts) for group, counts in rows.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", required=True, help="an `esp run --out` folder")
    parser.add_argument("--method", default="clip-unet")
    parser.add_argument("--out", default=None)
    args = parser.parse_args()
    paths = sorted((Path(args.run) / "episodes" / args.method).glob("*.json"))
    if not paths:
        raise SystemExit(f"no episode records under {args.run}/episodes/{args.method}")
    rows = study([json.loads(p.read_text()) for p in paths])
    orders = list(GOAL_ORDERS)
    print("| episodes | n | success | with regions | "
          + " | ".join(f"first by {o} valid" for o in orders) + " | any valid |")
    print("|---|---:|---:|---:|" + "---:|" * (len(orders) + 1))
    for group in ["all"] + sorted(g for g in rows if g != "all"):
        c = rows[group]
        print(f"| {group} | {c['episodes']} | {c['success']} | {c.get('with_regions', 0)} | "
              + " | ".join(str(c.get(o, 0)) for o in orders) + f" | {c.get('any', 0)} |")
    if args.out:
        atomic_write_text(Path(args.out), json.dumps(rows, indent=1) + "\n")


if __name__ == "__main__":
    main()
