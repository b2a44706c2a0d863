"""`sp-drake` command line: parse, call the library, print. Bad input -> one line, exit 2."""

import argparse
import logging
import sys
from pathlib import Path

from sp_drake.errors import ConfigError, SPError

logger = logging.getLogger("sp_drake")


def _at_least(args, minimum: int, *names: str) -> None:
    """Counts given as flags (not config fields: nothing else checks them), e.g. `eval
    --limit -3`, which would otherwise score a silently empty or shortened list."""
    for name in names:
        value = getattr(args, name)
        if value is not None and value < minimum:
            flag = "--" + name.replace("_", "-")
            raise ConfigError(f"{flag} {value}: expected an integer >= {minimum}")


def _add_executor_flags(parser, *, workers: int = 1) -> None:
    """Where the batch's tasks run: local processes (default) or Ray."""
    parser.add_argument("--workers", type=int, default=workers,
                        help="local worker processes, or the CPUs of a Ray started here")
    parser.add_argument("--executor", default="local", choices=["local", "ray"],
                        help="local process pool, or one Ray task per unit of work")
    parser.add_argument("--ray-address", dest="ray_address",
                        help="--executor ray: join this cluster (default: RAY_ADDRESS, "
                             "else start Ray on this machine)")


def _executor(args):
    from sp_drake.executor import Executor

    _at_least(args, 1, "workers")
    return Executor(kind=args.executor, workers=args.workers,
                    address=args.ray_address).check()


def _scene_sample(args) -> int:
    from sp_drake.sim.scene.house_sampler import sample_house
    from sp_drake.sim.scene.plan_figure import write_plan_figure
    from sp_drake.sim.scene.sampler import sample_scene
    from sp_drake.sim.scene.scene_spec import save_scene

    _at_least(args, 0, "seed")
    if args.house is not None and args.room is not None:
        raise ConfigError("--room and --house exclude each other (a house draws its rooms)")
    if args.house is not None:
        scene = sample_house(args.seed, args.house)
    else:
        scene = sample_scene(args.seed, args.room)
    path = save_scene(scene, args.out)
    plan = write_plan_figure(scene, Path(args.plan) if args.plan
                             else Path(args.out).with_suffix(".png"))
    counts = {}
    for o in scene.objects:
        counts[o.category] = counts.get(o.category, 0) + 1
    rooms = (f" ({', '.join(r.name for r in scene.rooms)}, "
             f"{sum(len(w.doors) for w in scene.walls)} doors)" if scene.is_house else "")
    print(f"wrote {path}: {scene.room_type}{rooms} {scene.room.width:.2f} x "
          f"{scene.room.depth:.2f} m, {len(scene.furniture)} furniture, {len(scene.objects)} "
          f"objects ({', '.join(f'{n} {c}' for c, n in sorted(counts.items()))}); plan {plan}")
    return 0


def _render(scene, out: Path, camera_arg: str | None, width: int, height: int):
    from sp_drake.sim.render.cameras import CameraSpec, parse_camera_arg
    from sp_drake.sim.render.render_files import category_dir_name, write_view
    from sp_drake.sim.render.renderer import SceneRenderer
    from sp_drake.sim.scene.scene_spec import check_inside_room
    from sp_drake.sim.truth.view_ground_truth import default_camera_pose, render_with_ground_truth

    if camera_arg:
        X_WC = parse_camera_arg(camera_arg)
        check_inside_room(scene, X_WC.translation(), "--camera")
    else:
        X_WC = default_camera_pose(scene)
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
    return view


def _scene_render(args) -> int:
    from sp_drake.sim.scene.scene_spec import load_scene

    _render(load_scene(args.scene), Path(args.out), args.camera, args.width, args.height)
    return 0


def _demo(args) -> int:
    from sp_drake.sim.scene.sampler import sample_scene
    from sp_drake.sim.scene.scene_spec import save_scene

    _at_least(args, 0, "seed")
    out = Path(args.out)
    scene = sample_scene(args.seed, "living_room")
    save_scene(scene, out / "scene.yaml")
    print(f"sampled a living room (seed {args.seed}) -> {out / 'scene.yaml'}")
    view = _render(scene, out, None, args.width, args.height)
    from sp_drake.demo import demo_categories, write_predictions
    from sp_drake.perception.placer import SemanticPlacer

    if args.checkpoint is None and not SemanticPlacer.has_default():
        print("no shipped model in models/sp_default: skipping the predictions "
              "(train one with `sp-drake train --config models/sp_default/train.yaml`)")
        return 0
    placer = SemanticPlacer.load(args.checkpoint)
    for category, path in write_predictions(out, view, placer, demo_categories(view)).items():
        print(f"  {category:13s} shipped model -> {path} (ground truth | prediction)")
    return 0


def _data_generate(args) -> int:
    from sp_drake.data.config import DatasetConfig, load_dataset_config
    from sp_drake.data.generate import count_table, generate_dataset

    executor = _executor(args)
    config = load_dataset_config(args.config) if args.config else DatasetConfig()
    for name in ("seed", "scenes"):
        if getattr(args, name) is not None:
            setattr(config, name, getattr(args, name))
    if args.splits is not None:
        config.splits = dict(zip(("train", "val", "test"), args.splits))
    if args.width is not None:
        config.camera.width = args.width
    if args.height is not None:
        config.camera.height = args.height
    if args.no_camera_effects:
        config.camera_effects.enabled = False
    records = generate_dataset(args.out, config, executor=executor,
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
    _at_least(args, 1, "limit")
    _at_least(args, 0, "seed")
    executor = _executor(args)
    from sp_drake.data.dataset import SPDataset
    from sp_drake.evaluation_shards import evaluate_split
    from sp_drake.perception.methods import make_method
    from sp_drake.report import write_report

    options = {}
    if args.method == "prior-detector":
        options = {"detector": args.detector, "keep": args.keep, "seed": args.seed}
    elif args.method == "random":
        options = {"seed": args.seed}
    elif args.method == "clip-unet":
        options = {"checkpoint": args.checkpoint, **_peak_option(args)}
    make_method(args.method, **options)  # a bad option fails here, before any task
    dataset = SPDataset(args.data, args.split)
    n = len(dataset) if args.limit is None else min(args.limit, len(dataset))
    evaluation = evaluate_split(args.method, options, args.data, args.split, n=n,
                                mode=args.mode, executor=executor,
                                progress=not args.quiet and sys.stderr.isatty())
    config = {"data": str(args.data), "split": args.split, "method": args.method,
              "options": {k: str(v) for k, v in options.items()}, "mode": args.mode,
              "images": n}
    paths = write_report(evaluation, args.out, config=config)
    print((Path(args.out) / "report.md").read_text(), end="")
    print("wrote " + ", ".join(str(p) for p in paths.values()))
    return 0


def _train(args) -> int:
    import os
    from dataclasses import replace

    from sp_drake.training import TrainConfig, train
    from sp_drake.training_config import load_train_config

    _at_least(args, 1, "nproc")
    config = load_train_config(args.config) if args.config else TrainConfig()
    model = {key: getattr(args, key) for key in ("encoder", "text_encoder", "clip_weights")
             if getattr(args, key) is not None}
    if args.size is not None:
        model["input_size"] = tuple(args.size)
    flags = {key: getattr(args, key) for key in ("data", "out", "init", "epochs",
                                                 "batch_size", "lr", "max_steps", "seed")
             if getattr(args, key) is not None}
    config = replace(config, model=replace(config.model, **model), **flags)
    level = logger.level
    if not args.quiet and logger.getEffectiveLevel() > logging.INFO:
        logger.setLevel(logging.INFO)  # the epochs' figures (and, off a terminal, progress)
    try:
        run = train(config, resume=args.resume, progress=not args.quiet, nproc=args.nproc)
    finally:
        logger.setLevel(level)
    if os.environ.get("RANK", "0") == "0":  # under torchrun, rank 0 reports
        print(f"trained: {run} (best model in {run / 'best'}, log in {run / 'log.csv'})")
    return 0


def _nearest_note(name: str) -> str | None:
    """For an object name outside the trained categories and aliases: which trained
    category it is nearest to by meaning, or that it is far from all of them."""
    from sp_drake.errors import CategoryError
    from sp_drake.perception.text_encoders import FAR_SIMILARITY, nearest_category
    from sp_drake.vocabulary import check_object_category

    try:
        check_object_category(name)
    except CategoryError:
        nearest, similarity = nearest_category(name)
        if similarity < FAR_SIMILARITY:
            return (f"{name!r} is far from every trained object (nearest: {nearest}, cosine "
                    f"similarity {similarity:.2f} < {FAR_SIMILARITY:.2f}); predicting anyway")
        return (f"{name!r} is not a trained object; nearest trained category: {nearest} "
                f"(cosine similarity {similarity:.2f})")
    return None


def _predict(args) -> int:
    import numpy as np

    from sp_drake.files import write_npy, write_png
    from sp_drake.image_io import read_rgb
    from sp_drake.overlay import overlay
    from sp_drake.perception.placer import SemanticPlacer
    from sp_drake.perception.text_encoders import object_name
    from sp_drake.vocabulary import check_object_category

    name = object_name(args.object)
    placer = SemanticPlacer.load(args.checkpoint, **_peak_option(args))
    label = name if placer.open_vocabulary else check_object_category(name)
    image = read_rgb(args.image)
    if placer.open_vocabulary:
        note = _nearest_note(name)
        if note:
            print(note, file=sys.stderr)
    prob = placer.predict(image, name)
    out = Path(args.out)
    stem = out.with_suffix("")
    mask = prob > 0.5
    write_npy(Path(f"{stem}_prob.npy"), prob.astype(np.float32))
    write_png(Path(f"{stem}_prob.png"), (np.clip(prob, 0, 1) * 255).round().astype(np.uint8))
    write_png(Path(f"{stem}_mask.png"), mask)
    write_png(out.with_suffix(".png"), overlay(image, mask, color=(40, 220, 40)))
    print(f"{label}: {100 * mask.mean():.1f}% of the image is a likely placement; wrote "
          f"{out.with_suffix('.png')} (overlay), {stem}_prob.png/.npy, {stem}_mask.png")
    return 0


def _portable_source(source) -> str:
    """Where a model was exported from, as the model may record it for anyone: relative to
    the working folder when under it, else its last three parts (run, folder, checkpoint),
    never a machine's absolute path."""
    path = Path(source).absolute()
    try:
        return path.relative_to(Path.cwd()).as_posix()
    except ValueError:
        return Path(*path.parts[-3:]).as_posix()


def _model_export(args) -> int:
    import torch

    from sp_drake.perception.clip_unet import read_model, write_model

    model, meta = read_model(args.source)
    extra = {k: v for k, v in meta.items() if k not in ("format", "version", "model")}
    extra["exported_from"] = _portable_source(args.source)
    dtype = {"float16": torch.float16, "bfloat16": torch.bfloat16,
             "float32": torch.float32}[args.dtype]
    path = write_model(args.out, model, extra=extra, dtype=dtype)
    size = (path / "model.safetensors").stat().st_size / 1e6
    print(f"exported {args.source} -> {path} ({args.dtype}, {size:.1f} MB)")
    return 0


def _inpaint_build(args) -> int:
    from sp_drake.data.inpaint.build import build_dataset
    from sp_drake.data.inpaint.config import InpaintConfig
    from sp_drake.data.validate import validate_dataset

    executor = _executor(args)
    config = InpaintConfig(seed=args.seed, inpainter=args.inpainter,
                           inpaint_weights=args.inpaint_weights or "", enhance=args.enhance,
                           enhance_weights=args.enhance_weights or "", dilate=args.dilate,
                           max_mask_fraction=args.max_mask_fraction,
                           distractors=list(args.distractors),
                           targets_per_image=args.targets_per_image,
                           val_fraction=args.val_fraction, splits=args.splits,
                           redetector=args.redetector,
                           **({} if args.feature_similarity is None
                              else {"feature_similarity": args.feature_similarity}))
    s = build_dataset(args.out, config, images=args.images, annotations=args.annotations,
                      from_sim=args.from_sim, executor=executor,
                      progress=not args.quiet and sys.stderr.isatty())
    print(f"{s['sources']} source images: {s['ok']} used, {s['skipped']} without objects to "
          f"remove, {s['failed']} failed; {s['samples']} samples in {args.out}")
    print(f"filter: {s['discarded']} of {s['inpainted']} inpaintings discarded")
    if "truly_failed" in s:
        print(f"filter vs simulator truth: caught {s['caught']} of {s['truly_failed']} "
              f"failed removals, {s['false_alarms']} good ones discarded")
    problems = validate_dataset(args.out)
    for p in problems:
        print(f"{p.sample_id}: {p.message}")
    print(f"validate: {len(problems)} problem(s)")
    return 1 if problems else 0


def _esp_episodes(args) -> int:
    from sp_drake.esp.episodes import make_episodes, make_house_episodes, save_episodes

    if args.houses is not None:
        _at_least(args, 1, "houses")
        episodes = make_house_episodes(houses=args.houses, per_house=args.per_house,
                                       split=args.split, seed=args.seed, rooms=args.rooms,
                                       categories=args.categories)
    else:
        episodes = make_episodes(scenes=args.scenes, per_scene=args.per_scene,
                                 split=args.split, seed=args.seed, categories=args.categories)
    save_episodes(episodes, args.out)
    scenes = len({e.scene_id for e in episodes.episodes})
    where = "houses" if args.houses is not None else "scenes"
    far = sum(e.far_start for e in episodes.episodes)
    note = (f"; {far} start in a room without a valid receptacle"
            if args.houses is not None else "")
    print(f"wrote {len(episodes.episodes)} episodes in {scenes} {args.split} {where} to "
          f"{args.out}{note}")
    return 0


PER_CATEGORY = "per-category"


def _margin_arg(text: str) -> float | str:
    """--peak-margin's value: a number where it reads as one, else the text (PER_CATEGORY,
    or a mistake that `check_peak_margin` then names in one line)."""
    try:
        return float(text)
    except ValueError:
        return text


def _peak_option(args) -> dict:
    """clip-unet's `peak_fraction`, `peak_margin`, `peak_count` and `peak_area` where the
    command line sets them (else the placer's own)."""
    from sp_drake.perception.peak_regions import (check_peak_area, check_peak_count,
                                                   check_peak_fraction, check_peak_margin)

    options = {}
    if args.peak_fraction is not None:
        options["peak_fraction"] = check_peak_fraction(args.peak_fraction)
    if args.peak_margin == PER_CATEGORY:
        from sp_drake.perception.placer import PEAK_MARGINS

        options["peak_margin"] = PEAK_MARGINS
    elif args.peak_margin is not None:
        options["peak_margin"] = check_peak_margin(args.peak_margin)
    if args.peak_count is not None:
        options["peak_count"] = check_peak_count(args.peak_count)
    if args.peak_area is not None:
        options["peak_area"] = check_peak_area(args.peak_area)
    return options


def _add_peak_flag(parser) -> None:
    parser.add_argument("--peak-fraction", type=float, default=None,
                        help="clip-unet: keep, in each region over 0.5, the pixels within "
                             "this fraction of its peak probability (default 0: off)")
    parser.add_argument("--peak-margin", type=_margin_arg, default=None,
                        help="clip-unet: keep, in each region over 0.5, the pixels whose "
                             "logit is within this margin of its peak's, for every object "
                             "(default 0: off; with --peak-count 0 and both 0: every pixel; "
                             f"{PER_CATEGORY}: the margins per category of before, 1.25 to "
                             "2.5)")
    parser.add_argument("--peak-count", type=int, default=None,
                        help="clip-unet: then cut each region into up to this many "
                             "object-sized discs at its peaks (default 3; 0: off)")
    parser.add_argument("--peak-area", type=float, default=None,
                        help="clip-unet: the discs' area as a share of the image, for every "
                             "object (default: one per category, 0.009 to 0.016)")


def _esp_options(args) -> dict:
    if args.sp_method == "prior-detector":
        return {"detector": args.detector, "seed": args.seed}
    if args.sp_method == "clip-unet":
        return {"checkpoint": args.checkpoint, **_peak_option(args)}
    if args.sp_method == "random":
        return {"seed": args.seed}
    return {}


def _esp_run(args) -> int:
    from sp_drake.esp.batch import make_esp_method, run_and_write, run_batch
    from sp_drake.esp.config import EspConfig, load_esp_config
    from sp_drake.esp.episodes import load_episodes
    from sp_drake.esp.summary import write_summary

    _at_least(args, 1, "limit")
    _at_least(args, 0, "seed")
    executor = _executor(args)
    options = _esp_options(args)  # a bad flag fails before any file is read
    episodes = load_episodes(args.episodes)
    if args.limit is not None:
        episodes.episodes = episodes.episodes[:args.limit]
    config = load_esp_config(args.config) if args.config else EspConfig()
    run_batch(episodes, method_name=args.sp_method, out=args.out, method_options=options,
              executor=executor, config=config,
              progress=not args.quiet and sys.stderr.isatty())
    if args.meshcat_episode:
        from pydrake.geometry import StartMeshcat

        chosen = [e for e in episodes.episodes if e.episode_id == args.meshcat_episode]
        if not chosen:
            raise ConfigError(f"no episode {args.meshcat_episode!r} in {args.episodes}")
        run_and_write(chosen[0], make_esp_method(args.sp_method, **options),
                      method_name=args.sp_method, out=args.out, config=config,
                      meshcat=StartMeshcat())
    _, table = write_summary(args.out)
    print(table, end="")
    return 0


def _esp_summary(args) -> int:
    from sp_drake.esp.summary import write_summary

    if not Path(args.out).is_dir():
        raise ConfigError(f"no run folder {args.out}")
    _, table = write_summary(args.out, episodes_file=args.episodes)
    print(table, end="")
    return 0


def _study_make(args) -> int:
    from sp_drake.study.make import check_out_folder, check_sizes, write_study

    check_out_folder(args.out)  # before the predictions, which take a while
    check_sizes(args.images, args.per_participant)
    progress = not args.quiet and sys.stderr.isatty()
    if args.reports:
        from sp_drake.study.reports import images_from_reports

        images, methods, sources = images_from_reports(args.reports, images=args.images,
                                                       seed=args.seed, data=args.data,
                                                       progress=progress)
    else:
        from sp_drake.study.photos import images_from_photos

        if not args.methods:
            raise ConfigError("study make --images-dir needs --methods (e.g. clip-unet,center)")
        images, methods, sources = images_from_photos(
            args.images_dir, methods=[m.strip() for m in args.methods.split(",")],
            images=args.images, seed=args.seed, objects=args.objects,
            checkpoint=args.checkpoint, progress=progress)
    study = write_study(images, args.out, methods=methods, sources=sources,
                        per_participant=args.per_participant, seed=args.seed)
    print(f"wrote a study of {len(study.items)} images x {len(methods)} methods "
          f"({', '.join(methods)}) to {args.out}; {study.per_participant} per participant")
    for label, source in sources["methods"].items():
        if source.get("score_mismatches"):
            print(f"  warning: {label}: {source['score_mismatches']} re-predicted masks score "
                  "differently from its report (the method changed since)")
    return 0


def _study_serve(args) -> int:
    from sp_drake.study.server import StudyServer

    server = StudyServer(args.study, host=args.host, port=args.port)
    print(f"study {args.study}: participants open {server.url}/", flush=True)
    print(f"admin view (keep private): {server.url}/admin?token={server.token}", flush=True)
    print("Ctrl-C stops the server; every acknowledged answer is already on disk.", flush=True)
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        pass
    finally:
        server.server.server_close()
    return 0


def _study_results(args) -> int:
    from sp_drake.study.results import write_results

    written = write_results(args.study, args.out, seed=args.seed,
                            n_resamples=args.resamples)
    print(written["paths"]["markdown"].read_text(), end="")
    print("wrote " + ", ".join(str(p) for p in written["paths"].values()))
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
    demo.add_argument("--checkpoint", help="a saved model (default: the shipped model)")
    demo.set_defaults(func=_demo)

    scene = sub.add_parser("scene", help="sample and render scenes").add_subparsers(
        dest="scene_command", required=True)
    sample = scene.add_parser("sample", help="write a procedurally sampled scene as YAML")
    sample.add_argument("--seed", type=int, default=0)
    sample.add_argument("--room", choices=["living_room", "bedroom", "kitchen", "office"],
                        default=None, help="room type (default: drawn from the seed)")
    sample.add_argument("--house", type=int, default=None, metavar="ROOMS",
                        help="a house of this many rooms (1-6: living room, kitchen, "
                             "bedroom(s), office, a hall) instead of one room")
    sample.add_argument("--out", required=True)
    sample.add_argument("--plan", help="top-down plan PNG (default: next to --out, .png)")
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
    gen.add_argument("--config", help="YAML of DatasetConfig fields; the flags below override it")
    gen.add_argument("--scenes", type=int, help="default 200")
    gen.add_argument("--seed", type=int, help="default 0")
    _add_executor_flags(gen)
    gen.add_argument("--splits", type=float, nargs=3, metavar=("TRAIN", "VAL", "TEST"),
                     help="scene fractions per split (default 0.8 0.1 0.1)")
    gen.add_argument("--width", type=int, help="default 320")
    gen.add_argument("--height", type=int, help="default 240")
    gen.add_argument("--no-camera-effects", action="store_true",
                     help="clean renders in every split (default: exposure, noise and "
                          "blur on train images)")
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
    _add_peak_flag(ev)
    ev.add_argument("--mode", default="paper", choices=["paper", "official"])
    ev.add_argument("--seed", type=int, default=0)
    ev.add_argument("--limit", type=int, default=None, help="score the first N samples")
    _add_executor_flags(ev)
    ev.add_argument("--quiet", action="store_true")
    ev.add_argument("--compare", nargs="+", metavar="REPORT_DIR",
                    help="print one table across report folders instead")
    ev.set_defaults(func=_eval)

    tr = sub.add_parser("train", help="train CLIP-UNet on a dataset (checkpoints every epoch)")
    tr.add_argument("--config", help="YAML of TrainConfig fields (flags override it)")
    tr.add_argument("--data")
    tr.add_argument("--out")
    tr.add_argument("--resume", action="store_true", help="continue the run in --out exactly")
    tr.add_argument("--init", help="fine-tune from a saved model (e.g. runs/pretrain/best)")
    tr.add_argument("--epochs", type=int)
    tr.add_argument("--max-steps", dest="max_steps", type=int)
    tr.add_argument("--batch-size", dest="batch_size", type=int)
    tr.add_argument("--lr", type=float)
    tr.add_argument("--seed", type=int)
    tr.add_argument("--size", type=int, nargs=2, metavar=("H", "W"), help="model input size")
    tr.add_argument("--encoder", choices=["resnet18", "resnet34", "clip-rn50",
                                          "efficientnet-lite2", "efficientnet-lite0"])
    tr.add_argument("--text-encoder", dest="text_encoder",
                    choices=["learned", "clip", "sentence"])
    tr.add_argument("--clip-weights", dest="clip_weights",
                    help="local open_clip/OpenAI RN50 weights file (clip encoders)")
    tr.add_argument("--nproc", type=int, default=1,
                    help="train with DDP on N local processes (batch size stays the global "
                         "batch; under torchrun leave it out)")
    tr.add_argument("--quiet", action="store_true")
    tr.set_defaults(func=_train)

    pr = sub.add_parser("predict", help="where could OBJECT go in IMAGE? (probabilities, mask, "
                                        "overlay)")
    pr.add_argument("--image", required=True, help="any RGB image file (PNG, JPEG, ...)")
    pr.add_argument("--object", required=True,
                    help='an object, e.g. "table lamp" (any name for a sentence-text model)')
    pr.add_argument("--out", required=True, help="overlay PNG; _prob.png/.npy, _mask.png "
                                                 "beside it")
    pr.add_argument("--checkpoint", help="a saved model folder (default: the shipped model)")
    _add_peak_flag(pr)
    pr.set_defaults(func=_predict)

    model = sub.add_parser("model", help="saved models").add_subparsers(
        dest="model_command", required=True)
    ex = model.add_parser("export", help="re-save a model (e.g. in float16 for shipping)")
    ex.add_argument("source", help="a saved model folder, e.g. runs/sp_default/best")
    ex.add_argument("--out", required=True)
    ex.add_argument("--dtype", default="float16", choices=["float16", "bfloat16", "float32"])
    ex.set_defaults(func=_model_export)
    inpaint = sub.add_parser("inpaint", help="web-image pipeline: inpainted SP samples from "
                                             "photos or renders").add_subparsers(
        dest="inpaint_command", required=True)
    ib = inpaint.add_parser("build", help="detect, remove (inpaint), filter, enhance, write "
                                          "a dataset (resumes an interrupted run)")
    src = ib.add_mutually_exclusive_group(required=True)
    src.add_argument("--images", help="a folder of photos (objects from --annotations)")
    src.add_argument("--from-sim", dest="from_sim", metavar="ROOT",
                     help="a generated dataset: re-render its views, labels as detections")
    ib.add_argument("--annotations", help="COCO instances JSON for the photos (file_name = "
                                          "path under --images, or the bare name)")
    ib.add_argument("--out", required=True)
    ib.add_argument("--inpainter", default="telea", choices=["telea", "ns", "lama", "sd"])
    ib.add_argument("--inpaint-weights", dest="inpaint_weights",
                    help="lama: TorchScript file; sd: local diffusers inpainting folder")
    ib.add_argument("--enhance", nargs="+", default=["noise-denoise", "img2img"],
                    choices=["noise-denoise", "img2img", "none"],
                    help="one sample per enhancer per inpainting (default: the paper's two)")
    ib.add_argument("--enhance-weights", dest="enhance_weights",
                    help="local diffusers img2img folder: SDEdit / SD img2img enhancers")
    ib.add_argument("--dilate", type=float, default=0.02,
                    help="grow masks by this fraction of the shorter image side")
    ib.add_argument("--max-mask-fraction", dest="max_mask_fraction", type=float, default=0.10,
                    help="never inpaint an instance covering more of the image")
    ib.add_argument("--distractors", type=int, nargs=2, default=[1, 4], metavar=("MIN", "MAX"))
    ib.add_argument("--targets-per-image", dest="targets_per_image", type=int, default=1,
                    help="target categories per image (0: every eligible one)")
    ib.add_argument("--val-fraction", dest="val_fraction", type=float, default=0.0,
                    help="photos: share of images put in the val split")
    ib.add_argument("--splits", nargs="+", default=["train", "val", "test"],
                    choices=["train", "val", "test"], help="--from-sim: source splits used")
    ib.add_argument("--redetector", default="features", choices=["features", "appearance"],
                    help="the filter's re-detection of the removed instances: frozen "
                         "ImageNet features or pixels still alike")
    ib.add_argument("--feature-similarity", dest="feature_similarity", type=float,
                    help="features: the mean cosine over a mask above which the object "
                         "is still there (default: the calibrated value)")
    _add_executor_flags(ib, workers=2)
    ib.add_argument("--seed", type=int, default=0)
    ib.add_argument("--quiet", action="store_true", help="no progress bar")
    ib.set_defaults(func=_inpaint_build)
    _add_esp(sub)
    _add_study(sub)
    return parser


def _add_esp(sub) -> None:
    from sp_drake.esp.batch import ESP_METHODS
    from sp_drake.esp.episodes import ESP_CATEGORIES

    esp = sub.add_parser("esp", help="embodied semantic placement: the Stretch explores, "
                         "maps, drives and places").add_subparsers(dest="esp_command",
                                                                   required=True)
    ep = esp.add_parser("episodes", help="write eSP episodes on held-out dataset scenes")
    ep.add_argument("--scenes", type=int, default=10)
    ep.add_argument("--per-scene", type=int, default=10)
    ep.add_argument("--houses", type=int, default=None,
                    help="episodes in this many houses of several rooms instead of rooms")
    ep.add_argument("--per-house", type=int, default=10)
    ep.add_argument("--rooms", type=int, nargs="+", default=[3, 4, 5, 6],
                    help="house sizes, cycled through (default 3 4 5 6)")
    ep.add_argument("--split", default="test", choices=("train", "val", "test"))
    ep.add_argument("--seed", type=int, default=0)
    ep.add_argument("--categories", nargs="+", default=list(ESP_CATEGORIES),
                    help="object categories (default: the paper's eight)")
    ep.add_argument("--out", type=Path, required=True)
    ep.set_defaults(func=_esp_episodes)
    run = esp.add_parser("run", help="run episodes with an SP method (skips finished ones)")
    run.add_argument("--episodes", type=Path, required=True)
    run.add_argument("--sp-method", default="oracle", choices=ESP_METHODS)
    run.add_argument("--checkpoint", type=Path, default=None,
                     help="clip-unet model folder (default: the shipped model)")
    _add_peak_flag(run)
    run.add_argument("--detector", default="realistic", choices=("perfect", "realistic"),
                     help="prior-detector's simulated detector")
    run.add_argument("--seed", type=int, default=0)
    _add_executor_flags(run)
    run.add_argument("--limit", type=int, default=None, help="only the first N episodes")
    run.add_argument("--meshcat-episode", default=None,
                     help="also record this episode in Meshcat (HTML under meshcat/)")
    run.add_argument("--config", type=Path, default=None,
                     help="YAML of EspConfig fields (camera, periods, budgets, policy constants)")
    run.add_argument("--out", type=Path, required=True)
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    run.set_defaults(func=_esp_run)
    summary = esp.add_parser("summary", help="the tables of a (partial) run folder")
    summary.add_argument("--out", type=Path, required=True)
    summary.add_argument("--episodes", type=Path, default=None,
                         help="only the episodes of this episode file (tables named after it)")
    summary.set_defaults(func=_esp_summary)


def _add_study(sub) -> None:
    from sp_drake.study import DEFAULT_HOST, DEFAULT_PORT

    study = sub.add_parser("study", help="human-preference study: people rank the SP masks "
                           "of several methods").add_subparsers(dest="study_command",
                                                                required=True)
    mk = study.add_parser("make", help="build a study folder from reports or plain photos")
    src = mk.add_mutually_exclusive_group(required=True)
    src.add_argument("--reports", nargs="+", metavar="REPORT_DIR",
                     help="eval reports over the same split (masks are predicted again)")
    src.add_argument("--images-dir", dest="images_dir",
                     help="a folder of photos without ground truth (needs --methods)")
    mk.add_argument("--methods", help="--images-dir: comma-separated methods, e.g. "
                                      "clip-unet,center,random")
    mk.add_argument("--objects", nargs="+", default=None,
                    help="--images-dir: object names paired with every photo (default: "
                         "the nine categories)")
    mk.add_argument("--checkpoint", help="--images-dir: clip-unet model folder")
    mk.add_argument("--data", help="--reports: the dataset root, if it moved since eval")
    mk.add_argument("--images", type=int, default=400)
    mk.add_argument("--per-participant", dest="per_participant", type=int, default=20)
    mk.add_argument("--seed", type=int, default=0)
    mk.add_argument("--out", required=True, help="a new (or empty) folder")
    mk.add_argument("--quiet", action="store_true", help="no progress bar")
    mk.set_defaults(func=_study_make)
    sv = study.add_parser("serve", help="serve a study to participants (prints the admin "
                                        "token)")
    sv.add_argument("study")
    sv.add_argument("--host", default=DEFAULT_HOST,
                    help="address to bind (default loopback; 0.0.0.0 for a lab network)")
    sv.add_argument("--port", type=int, default=DEFAULT_PORT)
    sv.set_defaults(func=_study_serve)
    rs = study.add_parser("results", help="the HP figures, chart, table and CSV of a study")
    rs.add_argument("study")
    rs.add_argument("--out", help="folder for the results (default: STUDY/results)")
    rs.add_argument("--seed", type=int, default=0)
    rs.add_argument("--resamples", type=int, default=1000)
    rs.set_defaults(func=_study_results)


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
