"""The tables of an eSP run: success and SPL per method, per category and per number of
rooms, the failure-mode breakdown (as the paper reports it: a share of the failed
episodes), path length, steps, time to first sight of a valid receptacle, coverage, and time
per episode. Read from the per-episode JSON files, so a partial or resumed run summarises
what it has (records written before a figure existed lack it and are left out of it). A
summary can be limited to the episodes of one episode file (the first 100 of a larger
batch, say): its tables are then written beside the full ones, named after that file.
"""

import json
import statistics
from collections import Counter, defaultdict
from pathlib import Path

from sp_drake.esp.judge import FAILURE_MODES
from sp_drake.files import atomic_write_text

SUMMARY_JSON = "summary.json"
SUMMARY_MD = "summary.md"


def load_records(out, episode_ids=None) -> list[dict]:
    """The records under `out`; with `episode_ids`, only those episodes'."""
    records = []
    for path in sorted(Path(out).glob("episodes/*/*.json")):
        if episode_ids is not None and path.stem not in episode_ids:
            continue
        try:
            records.append(json.loads(path.read_text()))
        except (OSError, ValueError):
            continue  # a file being written by a running batch
    return records


def _median(values) -> float | None:
    values = [v for v in values if v is not None]
    return round(statistics.median(values), 3) if values else None


def _mean(values) -> float | None:
    values = [v for v in values if v is not None]
    return round(statistics.fmean(values), 4) if values else None


def _per_rooms(rs: list[dict]) -> dict:
    groups = defaultdict(list)
    for r in rs:
        groups[r.get("house_rooms", 0) or 1].append(r)
    return {str(n): {"episodes": len(g), "success_rate": sum(r["success"] for r in g) / len(g),
                     "spl": _mean(r.get("spl") for r in g),
                     "median_wall_s": _median(r["wall_time"] for r in g)}
            for n, g in sorted(groups.items())}


def summarize(records: list[dict]) -> dict:
    by_method = defaultdict(list)
    for r in records:
        by_method[r["method"]].append(r)
    methods = {}
    for method, rs in sorted(by_method.items()):
        failures = Counter(r["failure"] for r in rs if not r["success"])
        categories = defaultdict(list)
        for r in rs:
            categories[r["category"]].append(r["success"])
        modes = list(FAILURE_MODES) + sorted(set(failures) - set(FAILURE_MODES))
        n_failed = sum(failures.values())
        methods[method] = {
            "episodes": len(rs),
            "scenes": len({r["scene_id"] for r in rs}),
            "success_rate": sum(r["success"] for r in rs) / len(rs),
            "per_category": {c: {"episodes": len(v), "success_rate": sum(v) / len(v)}
                             for c, v in sorted(categories.items())},
            "failures": {m: {"episodes": failures.get(m, 0),
                             "share_of_failures": failures.get(m, 0) / n_failed if n_failed else 0.0}
                         for m in modes},
            "median_wall_s": _median(r["wall_time"] for r in rs),
            "median_sim_s": _median(r["sim_time"] for r in rs),
            "median_steps": _median(r["steps"] for r in rs),
            "median_path_m": _median(r["path_length"] for r in rs),
            "median_coverage": _median(r["coverage_m2"] / r["room_area_m2"] for r in rs
                                       if r.get("room_area_m2")),
            "spl": _mean(r.get("spl") for r in rs),
            "median_shortest_path_m": _median(r.get("shortest_path") for r in rs),
            "far_start_share": _mean(float(r["far_start"]) for r in rs if "far_start" in r),
            "seen_share": _mean(float(r["first_sight_step"] >= 0) for r in rs
                                if "first_sight_step" in r),
            "median_first_sight_step": _median(r.get("first_sight_step") for r in rs
                                               if r.get("first_sight_step", -1) >= 0),
            "per_rooms": _per_rooms(rs),
            "wall_s_per_component": {k: _median(r["timings"].get(k) for r in rs)
                                     for k in ("render", "sp", "mapping", "planning",
                                               "control", "total")},
        }
    return {"methods": methods}


def markdown(summary: dict) -> str:
    methods = summary["methods"]
    lines = ["| method | episodes | scenes | success | SPL | median path m (shortest) | "
             "median steps | first sight step | median coverage | median wall s / episode | "
             "median sim s |", "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]

    def figure(value, fmt="{}"):
        return "-" if value is None else fmt.format(value)

    for name, m in methods.items():
        coverage = f"{100 * m['median_coverage']:.0f}%" if m["median_coverage"] else "-"
        lines.append(f"| {name} | {m['episodes']} | {m['scenes']} | {100 * m['success_rate']:.1f}% "
                     f"| {figure(m.get('spl'), '{:.3f}')} | {m['median_path_m']} "
                     f"({figure(m.get('median_shortest_path_m'))}) | {m['median_steps']} "
                     f"| {figure(m.get('median_first_sight_step'))} | {coverage} "
                     f"| {m['median_wall_s']} | {m['median_sim_s']} |")
    rooms = sorted({n for m in methods.values() for n in m.get("per_rooms", {})}, key=int)
    if len(rooms) > 1:
        lines += ["", "Success (SPL) per number of rooms:", "",
                  "| method | " + " | ".join(f"{n} room{'s' * (n != '1')}" for n in rooms) + " |",
                  "|---|" + "---:|" * len(rooms)]
        for name, m in methods.items():
            cells = []
            for n in rooms:
                g = m.get("per_rooms", {}).get(n)
                cells.append("-" if g is None else
                             f"{100 * g['success_rate']:.0f}% ({figure(g['spl'], '{:.2f}')}; "
                             f"{g['episodes']})")
            lines.append(f"| {name} | " + " | ".join(cells) + " |")
    modes = sorted({mode for m in methods.values() for mode in m["failures"]},
                   key=lambda x: (x not in FAILURE_MODES, FAILURE_MODES.index(x)
                                  if x in FAILURE_MODES else 0, x))
    lines += ["", "Failure modes (episodes; share of the failed episodes):", "",
              "| method | " + " | ".join(modes) + " |", "|---|" + "---:|" * len(modes)]
    for name, m in methods.items():
        cells = [f"{m['failures'].get(k, {}).get('episodes', 0)} "
                 f"({100 * m['failures'].get(k, {}).get('share_of_failures', 0):.0f}%)"
                 for k in modes]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    categories = sorted({c for m in methods.values() for c in m["per_category"]})
    lines += ["", "Success per category:", "", "| method | " + " | ".join(categories) + " |",
              "|---|" + "---:|" * len(categories)]
    for name, m in methods.items():
        cells = [(f"{100 * m['per_category'][c]['success_rate']:.0f}% "
                  f"({m['per_category'][c]['episodes']})") if c in m["per_category"] else "-"
                 for c in categories]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def write_summary(out, episodes_file=None) -> tuple[dict, str]:
    """Summarise the run under `out` into summary.json and summary.md; with `episodes_file`
    (an episode YAML), only its episodes, into summary.<file stem>.json and .md."""
    json_name, md_name = SUMMARY_JSON, SUMMARY_MD
    episode_ids = None
    if episodes_file is not None:
        from sp_drake.esp.episodes import load_episodes

        episode_ids = {e.episode_id for e in load_episodes(episodes_file).episodes}
        stem = Path(episodes_file).stem
        json_name, md_name = f"summary.{stem}.json", f"summary.{stem}.md"
    summary = summarize(load_records(out, episode_ids))
    text = markdown(summary)
    atomic_write_text(Path(out) / json_name, json.dumps(summary, indent=1))
    atomic_write_text(Path(out) / md_name, text)
    return summary, text
