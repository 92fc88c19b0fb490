"""The `embodied` command line (also `python -m embodied`).

embodied demo   [--seed S] [--out DIR]          build, settle, render and print a house
embodied render [--seed S] --out house.png      a labelled floor plan or a camera image
embodied state  [--seed S] [--json OUT]         the symbolic state after settling
embodied bench world [--quick] --json OUT       settling, agreement and speed figures
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

DEFAULT_SEED = 0


def _settled_world(seed: int, preset_seconds: float = 2.0):
    from embodied.physics.world import World
    from embodied.scene.generator import generate_house

    world = World.from_spec(generate_house(seed))
    report = world.settle(preset_seconds)
    return world, report


def cmd_render(args: argparse.Namespace) -> int:
    import imageio.v3 as iio

    from embodied.render.floorplan import render_floor_plan
    from embodied.render.renderer import RenderConfig, SceneRenderer

    world, _ = _settled_world(args.seed)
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


def cmd_demo(args: argparse.Namespace) -> int:
    import imageio.v3 as iio

    from embodied.manifest import write_manifest
    from embodied.render.floorplan import render_floor_plan
    from embodied.render.renderer import RenderConfig, SceneRenderer
    from embodied.state.declared import declared_state
    from embodied.state.symbolic import agreement

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    world, report = _settled_world(args.seed)
    spec = world.scene.spec
    state = world.state()
    agree = agreement(declared_state(spec), state)
    render_floor_plan(world.scene, world.data, out / "floorplan.png")
    with SceneRenderer(world.model, RenderConfig(640, 480, args.preset)) as r:
        for cam in ("follow", "overview", "robot/head"):
            iio.imwrite(out / f"{cam.replace('/', '_')}.png", r.render(world.data, cam))
    (out / "state.json").write_text(json.dumps(state.to_graph(), indent=1) + "\n")
    (out / "state.txt").write_text(state.describe() + "\n")
    summary = {
        "seed": args.seed,
        "rooms": [r.class_name for r in spec.rooms],
        "fixtures": len(spec.fixtures),
        "props": len(spec.props),
        "settle_max_drift_m": report.max_drift,
        "settle_max_penetration_m": report.max_penetration,
        "predicate_agreement": agree,
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    write_manifest(out / "run_manifest.json", "demo", {"seed": args.seed, "preset": args.preset}, args.seed)
    print(state.describe())
    print()
    print(json.dumps(summary, indent=2))
    print(f"wrote {out}/: floorplan.png, follow.png, overview.png, robot_head.png, state.json, summary.json")
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    if args.target == "world":
        from embodied.bench.world_bench import main as bench_world

        result = bench_world(args.quick, Path(args.json))
    elif args.target == "skills":
        from embodied.bench.skills_bench import main as bench_skills

        result = bench_skills(args.quick, Path(args.json), args.workers)
    else:  # pragma: no cover - argparse restricts choices
        raise SystemExit(f"unknown bench target {args.target}")
    print(json.dumps({k: v for k, v in result.items() if k not in ("per_seed", "infeasible_mistakes")}, indent=2))
    print(f"wrote {args.json}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="embodied", description="Physics-grounded household planning benchmark")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("demo", help="build, settle and render a generated house; print its symbolic state")
    p.add_argument("--seed", type=int, default=DEFAULT_SEED)
    p.add_argument("--out", default="runs/demo")
    p.add_argument("--preset", choices=("fast", "quality"), default="fast")
    p.set_defaults(func=cmd_demo)

    p = sub.add_parser("render", help="render a labelled floor plan or a camera view of a house")
    p.add_argument("--seed", type=int, default=DEFAULT_SEED)
    p.add_argument("--out", required=True)
    p.add_argument("--camera", default="floorplan", help="floorplan, overview, follow, robot/head or robot/wrist")
    p.add_argument("--preset", choices=("fast", "quality"), default="fast")
    p.add_argument("--width", type=int, default=640)
    p.add_argument("--height", type=int, default=480)
    p.set_defaults(func=cmd_render)

    p = sub.add_parser("state", help="print the symbolic state of a settled house")
    p.add_argument("--seed", type=int, default=DEFAULT_SEED)
    p.add_argument("--json", help="also write the VirtualHome-style graph here")
    p.set_defaults(func=cmd_state)

    p = sub.add_parser("bench", help="benchmarks that write JSON figures")
    p.add_argument("target", choices=("world", "skills"))
    p.add_argument("--quick", action="store_true", help="a short run (under a minute)")
    p.add_argument("--json", required=True, help="output JSON path")
    p.add_argument("--workers", type=int, default=None, help="worker processes (bench skills)")
    p.set_defaults(func=cmd_bench)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return int(args.func(args) or 0)


if __name__ == "__main__":
    sys.exit(main())
