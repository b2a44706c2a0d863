"""`sp-drake` command line: parse, call the library, print. Bad input -> one line, exit 2."""

import argparse
import logging
import sys
from pathlib import Path

from sp_drake.errors import ConfigError, SPError

logger = logging.getLogger("sp_drake")


def _scene_sample(args) -> int:
    from sp_drake.sim.sampler import sample_scene
    from sp_drake.sim.scene_spec import save_scene

    scene = sample_scene(args.seed, args.room)
    path = save_scene(scene, args.out)
    counts = {}
    for o in scene.objects:
        counts[o.category] = counts.get(o.category, 0) + 1
    print(f"wrote {path}: {scene.room_type} {scene.room.width:.2f} x {scene.room.depth:.2f} m, "
          f"{len(scene.furniture)} furniture, {len(scene.objects)} objects "
          f"({', '.join(f'{n} {c}' for c, n in sorted(counts.items()))})")
    return 0


def _render(scene, out: Path, camera_arg: str | None, width: int, height: int) -> None:
    from sp_drake.sim.cameras import CameraSpec, parse_camera_arg
    from sp_drake.sim.render_files import category_dir_name, write_view
    from sp_drake.sim.renderer import SceneRenderer
    from sp_drake.sim.view_ground_truth import default_camera_pose, render_with_ground_truth

    X_WC = parse_camera_arg(camera_arg) if camera_arg else default_camera_pose(scene)
    renderer = SceneRenderer(scene, camera=CameraSpec(width=width, height=height))
    view = render_with_ground_truth(renderer, X_WC)
    names_by_label = {label: name for name, label in renderer.station.scene.labels.items()}
    write_view(out, view, names_by_label)
    print(f"rendered {width}x{height} into {out}/ (rgb.png, depth.npy, labels.png, camera.json)")
    for category, cv in view.categories.items():
        t = cv.truth
        print(f"  {category:13s} target {int((t.target > 0).sum()):6d} px   "
              f"receptacles {int((t.receptacles > 0).sum()):6d} px   "
              f"surfaces {int((t.surfaces > 0).sum()):6d} px   "
              f"-> {out / category_dir_name(category) / 'overlay.png'}")


def _scene_render(args) -> int:
    from sp_drake.sim.scene_spec import load_scene

    _render(load_scene(args.scene), Path(args.out), args.camera, args.width, args.height)
    return 0


def _demo(args) -> int:
    from sp_drake.sim.sampler import sample_scene
    from sp_drake.sim.scene_spec import save_scene

    out = Path(args.out)
    scene = sample_scene(args.seed, "living_room")
    save_scene(scene, out / "scene.yaml")
    print(f"sampled a living room (seed {args.seed}) -> {out / 'scene.yaml'}")
    _render(scene, out, None, args.width, args.height)
    return 0


def _data_generate(args) -> int:
    from sp_drake.data.config import DatasetConfig
    from sp_drake.data.generate import count_table, generate_dataset
    from sp_drake.sim.cameras import CameraSpec

    splits = dict(zip(("train", "val", "test"), args.splits))
    config = DatasetConfig(seed=args.seed, scenes=args.scenes, splits=splits,
                           camera=CameraSpec(width=args.width, height=args.height))
    records = generate_dataset(args.out, config, workers=args.workers,
                               progress=not args.quiet and sys.stderr.isatty())
    print(count_table(records))
    print(f"{len(records)} samples in {args.out}")
    return 0


def _data_validate(args) -> int:
    from sp_drake.data.validate import validate_dataset

    problems = validate_dataset(args.root)
    for p in problems:
        print(f"{p.sample_id}: {p.message}")
    print(f"{len(problems)} problem(s) in {args.root}")
    return 1 if problems else 0


def _data_export_coco(args) -> int:
    from sp_drake.data.coco import export_coco

    counts = export_coco(args.root, args.out)
    print(f"wrote COCO RLE records to {args.out}: " +
          ", ".join(f"{n} {split}" for split, n in counts.items()))
    return 0


def _data_import_coco(args) -> int:
    from sp_drake.data.coco import import_coco

    n = import_coco(args.records, args.out)
    print(f"imported {n} samples into {args.out}")
    return 0


def _eval(args) -> int:
    from sp_drake.report import compare

    if args.compare:
        print(compare(args.compare), end="")
        return 0
    if not (args.data and args.method and args.out):
        raise ConfigError("eval needs --data, --method and --out (or --compare DIRS)")
    from sp_drake.data.dataset import SPDataset
    from sp_drake.evaluation import evaluate
    from sp_drake.perception.methods import make_method
    from sp_drake.report import write_report

    options = {}
    if args.method == "prior-detector":
        options = {"detector": args.detector, "keep": args.keep, "seed": args.seed}
    elif args.method == "random":
        options = {"seed": args.seed}
    elif args.method == "clip-unet":
        options = {"checkpoint": args.checkpoint}
    method = make_method(args.method, **options)
    dataset = SPDataset(args.data, args.split)
    n = len(dataset) if args.limit is None else min(args.limit, len(dataset))
    samples = (dataset.raw(i) for i in range(n))
    evaluation = evaluate(method, samples, mode=args.mode,
                          progress=not args.quiet and sys.stderr.isatty())
    config = {"data": str(args.data), "split": args.split, "method": args.method,
              "options": {k: str(v) for k, v in options.items()}, "mode": args.mode,
              "images": n}
    paths = write_report(evaluation, args.out, config=config)
    print((Path(args.out) / "report.md").read_text(), end="")
    print("wrote " + ", ".join(str(p) for p in paths.values()))
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="sp-drake", description=__doc__)
    parser.add_argument("-v", "--verbose", action="store_true", help="log debug messages")
    sub = parser.add_subparsers(dest="command", required=True)

    demo = sub.add_parser("demo", help="sample a living room, render it with its masks")
    demo.add_argument("--seed", type=int, default=7)
    demo.add_argument("--out", default="out/demo")
    demo.add_argument("--width", type=int, default=640)
    demo.add_argument("--height", type=int, default=480)
    demo.set_defaults(func=_demo)

    scene = sub.add_parser("scene", help="sample and render scenes").add_subparsers(
        dest="scene_command", required=True)
    sample = scene.add_parser("sample", help="write a procedurally sampled scene as YAML")
    sample.add_argument("--seed", type=int, default=0)
    sample.add_argument("--room", choices=["living_room", "bedroom", "kitchen", "office"],
                        default=None, help="room type (default: drawn from the seed)")
    sample.add_argument("--out", required=True)
    sample.set_defaults(func=_scene_sample)
    render = scene.add_parser("render", help="render a scene YAML with ground-truth masks")
    render.add_argument("scene")
    render.add_argument("--out", required=True)
    render.add_argument("--camera", default=None,
                        help="x,y,z,yaw,pitch in metres/degrees (pitch<0 looks down); "
                             "default: a head-height view of the largest receptacle")
    render.add_argument("--width", type=int, default=640)
    render.add_argument("--height", type=int, default=480)
    render.set_defaults(func=_scene_render)

    data = sub.add_parser("data", help="generate and check SP datasets").add_subparsers(
        dest="data_command", required=True)
    gen = data.add_parser("generate", help="render a dataset (resumes an interrupted run)")
    gen.add_argument("--out", required=True)
    gen.add_argument("--scenes", type=int, default=200)
    gen.add_argument("--seed", type=int, default=0)
    gen.add_argument("--workers", type=int, default=1)
    gen.add_argument("--splits", type=float, nargs=3, default=[0.8, 0.1, 0.1],
                     metavar=("TRAIN", "VAL", "TEST"), help="scene fractions per split")
    gen.add_argument("--width", type=int, default=320)
    gen.add_argument("--height", type=int, default=240)
    gen.add_argument("--quiet", action="store_true", help="no progress bar")
    gen.set_defaults(func=_data_generate)
    val = data.add_parser("validate", help="check every sample; exit 1 on any problem")
    val.add_argument("root")
    val.set_defaults(func=_data_validate)
    exp = data.add_parser("export-coco", help="write <split>/<split>_records.json (RLE)")
    exp.add_argument("root")
    exp.add_argument("--out", required=True)
    exp.set_defaults(func=_data_export_coco)
    imp = data.add_parser("import-coco", help="COCO RLE records -> a dataset in this format")
    imp.add_argument("records", help="folder holding <split>/<split>_records.json")
    imp.add_argument("--out", required=True)
    imp.set_defaults(func=_data_import_coco)

    ev = sub.add_parser("eval", help="score an SP method on a dataset split (paper metrics)")
    ev.add_argument("--data")
    ev.add_argument("--split", default="val", choices=["train", "val", "test"])
    ev.add_argument("--method", help="oracle, random, center, prior-detector, vlm, clip-unet")
    ev.add_argument("--out")
    ev.add_argument("--detector", default="realistic", choices=["perfect", "realistic"],
                    help="prior-detector: the simulated detector's realism")
    ev.add_argument("--keep", default="all", choices=["all", "largest"],
                    help="prior-detector: all masks (paper) or the largest (official code)")
    ev.add_argument("--checkpoint", help="clip-unet: a checkpoint folder")
    ev.add_argument("--mode", default="paper", choices=["paper", "official"])
    ev.add_argument("--seed", type=int, default=0)
    ev.add_argument("--limit", type=int, default=None, help="score the first N samples")
    ev.add_argument("--quiet", action="store_true")
    ev.add_argument("--compare", nargs="+", metavar="REPORT_DIR",
                    help="print one table across report folders instead")
    ev.set_defaults(func=_eval)
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.WARNING,
                        format="%(levelname)s %(name)s: %(message)s")
    try:
        return args.func(args)
    except SPError as e:
        print(f"sp-drake: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
