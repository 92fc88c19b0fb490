"""`embodied render`, `state`, `dataset` and `virtualhome import`: houses, their symbolic state, the task data."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from embodied.cli.common import DATA_HELP, DEFAULT_SEED, VIRTUALHOME_SUITE, subcommand, use_virtualhome_data
from embodied.errors import UsageError
from embodied.paths import virtualhome_dir
from embodied.tasks.suites import SUITES, Suite


def _scene_spec(suite: Suite, seed: int, scene: int | None):
    if suite == Suite.VIRTUALHOME:
        from embodied.virtualhome.importer import cached_apartment

        if scene is None:
            raise UsageError("--suite virtualhome needs --scene N (1 to 7)")
        return cached_apartment(str(virtualhome_dir()), scene).scene
    from embodied.scene.generator import generate_house

    return generate_house(seed)


def _settled_world(seed: int, preset_seconds: float = 2.0, suite: Suite = Suite.PROCEDURAL, scene: int | None = None):
    from embodied.physics.world import World

    world = World.from_spec(_scene_spec(suite, seed, scene))
    report = world.settle(preset_seconds)
    return world, report


def cmd_render(args: argparse.Namespace) -> int:
    import imageio.v3 as iio

    from embodied.render.floorplan import render_floor_plan
    from embodied.render.renderer import RenderConfig, SceneRenderer

    if args.suite == Suite.VIRTUALHOME:
        use_virtualhome_data(args.data)
    world, _ = _settled_world(args.seed, suite=args.suite, scene=args.scene)
    out = Path(args.out)
    if args.camera == "floorplan":
        render_floor_plan(world.scene, world.data, out, preset=args.preset)
    else:
        with SceneRenderer(world.model, RenderConfig(args.width, args.height, args.preset)) as r:
            out.parent.mkdir(parents=True, exist_ok=True)
            iio.imwrite(out, r.render(world.data, args.camera))
    print(f"wrote {out}")
    return 0


def cmd_state(args: argparse.Namespace) -> int:
    world, report = _settled_world(args.seed)
    state = world.state()
    print(state.describe())
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(state.to_graph(), indent=1) + "\n")
        print(f"wrote {args.json}")
    return 0


def cmd_dataset(args: argparse.Namespace) -> int:
    from embodied.tasks.dataset import DatasetConfig, build_dataset

    cfg = DatasetConfig.small() if args.small else DatasetConfig()
    card = build_dataset(Path(args.out), cfg)
    for split, s in card["splits"].items():
        print(f"{split:12s} {s['tasks']:4d} tasks, {len(s['scenes'])} scenes, {len(s['templates'])} templates")
    print(f"wrote {args.out}/: {', '.join(f'{s}.jsonl' for s in card['splits'])}, data_card.json, README.md")
    return 0


def cmd_virtualhome(args: argparse.Namespace) -> int:
    from embodied.bench.virtualhome_report import import_report, print_report, write_report

    root = use_virtualhome_data(args.data)
    report = import_report(str(root), Path(args.out))
    print_report(report)
    if args.json:
        write_report(report, Path(args.json))
        print(f"wrote {args.json}; the task suite is in {args.out}")
    return 0


def add_dataset(sub: argparse._SubParsersAction) -> None:
    p = subcommand(sub, "dataset", "build the task dataset", "embodied dataset build --out runs/dataset")
    p.add_argument("action", choices=("build",), help="what to do")
    p.add_argument("--out", required=True, help="folder for the splits ({split}.jsonl) and the data card")
    p.add_argument("--small", action="store_true", help="three scenes only (tests, quick looks)")
    p.set_defaults(func=cmd_dataset)


def add_render(sub: argparse._SubParsersAction) -> None:
    p = subcommand(sub, "render", "render a labelled floor plan or a camera view of a house",
                   "embodied render --seed 0 --out house.png", "embodied render --seed 0 --camera follow --preset quality --out robot.png",
                   "embodied render --suite virtualhome --scene 1 --out apartment1.png")  # fmt: skip
    p.add_argument("--seed", type=int, default=DEFAULT_SEED, help="the procedural house's seed")
    p.add_argument("--suite", choices=SUITES, default=Suite.PROCEDURAL.value, help="procedural houses or VirtualHome's apartments")
    p.add_argument("--scene", type=int, default=None, help="--suite virtualhome: the apartment, 1 to 7")
    p.add_argument("--data", default=None, help=DATA_HELP)
    p.add_argument("--out", required=True, help="the PNG to write")
    p.add_argument("--camera", default="floorplan", help="floorplan, overview, follow, robot/head or robot/wrist")
    p.add_argument("--preset", choices=("fast", "quality"), default="fast", help="quality turns shadows and MSAA on")
    p.add_argument("--width", type=int, default=640, help="pixels")
    p.add_argument("--height", type=int, default=480, help="pixels")
    p.set_defaults(func=cmd_render)


def add_virtualhome(sub: argparse._SubParsersAction) -> None:
    p = subcommand(sub, "virtualhome", "import VirtualHome's apartments into physics and ground its programs as tasks",
                   "embodied virtualhome import --json runs/virtualhome_import.json")  # fmt: skip
    p.add_argument("action", choices=("import",), help="what to do")
    p.add_argument("--data", default=None, help=DATA_HELP)
    p.add_argument("--json", default=None, help="write the import report here")
    p.add_argument("--out", default=str(VIRTUALHOME_SUITE), help="folder for the task suite ({split}.jsonl and a data card)")
    p.set_defaults(func=cmd_virtualhome)


def add_state(sub: argparse._SubParsersAction) -> None:
    p = subcommand(sub, "state", "print the symbolic state of a settled house", "embodied state --seed 0 --json graph.json")
    p.add_argument("--seed", type=int, default=DEFAULT_SEED, help="the procedural house's seed")
    p.add_argument("--json", help="also write the VirtualHome-style graph here")
    p.set_defaults(func=cmd_state)
