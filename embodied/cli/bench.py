"""`embodied bench` and `embodied choose`: benchmark figures, and the validation runs a checkpoint was chosen on."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from embodied.cli.common import subcommand
from embodied.errors import UsageError

CHECKPOINT_BENCHES = ("world-model", "feedback", "tokenizer")  # the benches that take --checkpoint


def cmd_bench(args: argparse.Namespace) -> int:
    from embodied.bench import bench_main

    options: dict = {}  # what only some benches take
    if args.checkpoint is not None:
        if args.target not in CHECKPOINT_BENCHES:
            raise UsageError(f"--checkpoint applies to `bench {'`, `bench '.join(CHECKPOINT_BENCHES)}` only, not `bench {args.target}`")
        if not Path(args.checkpoint).is_dir():
            raise UsageError(f"--checkpoint {args.checkpoint}: no such checkpoint folder")
        options["checkpoint"] = args.checkpoint
    if args.fresh_scenes is not None:
        if args.target != "skills":
            raise UsageError(f"--fresh-scenes applies to `bench skills` only, not `bench {args.target}`")
        options["fresh"] = (args.fresh_scenes, args.seed)
    if args.run is not None:
        if args.target != "world-model":
            raise UsageError(f"--run applies to `bench world-model` only, not `bench {args.target}`")
        options["run"] = args.run
    if args.episodes is not None:
        if args.target != "planners":
            raise UsageError(f"--episodes applies to `bench planners` only, not `bench {args.target}`")
        options["episodes"] = args.episodes
    result = bench_main(args.target)(args.quick, Path(args.json), args.workers, **options)
    print(json.dumps({k: v for k, v in result.items() if k not in ("per_seed", "infeasible_mistakes", "cases", "per_task")}, indent=2))
    print(f"wrote {args.json}")
    return 0


def add_bench(sub: argparse._SubParsersAction) -> None:
    from embodied.bench import BENCHES

    p = subcommand(sub, "bench", "benchmarks that write JSON figures",
                   "embodied bench skills --quick --json runs/bench_skills_quick.json",
                   "embodied bench world-model --json runs/bench_world_model.json")  # fmt: skip
    p.add_argument("target", choices=sorted(BENCHES), help="which bench")
    p.add_argument("--quick", action="store_true", help="a short run (under a minute)")
    p.add_argument("--json", required=True, help="output JSON path")
    p.add_argument("--workers", type=int, default=None, help="worker processes (bench skills, planners)")
    p.add_argument("--fresh-scenes", type=int, default=None, help="bench skills: N houses never used before, drawn with --seed")
    p.add_argument("--episodes", type=int, default=None, help="bench planners: tasks a split, a seeded draw (default 80)")
    p.add_argument("--seed", type=int, default=0, help="the draw of --fresh-scenes")
    p.add_argument("--run", default=None,
                   help="bench world-model: an evaluation's --json summary (--feedback env+wm, --replan-from reset) whose "
                        "plans the world model was asked about are judged again, by each verdict bar")  # fmt: skip
    p.add_argument("--checkpoint", default=None,
                   help="bench world-model / feedback / tokenizer: the checkpoint folder (default: the committed one)")  # fmt: skip
    p.set_defaults(func=cmd_bench)


def cmd_choose(args: argparse.Namespace) -> int:
    from planner.training.selection import record_choice

    choice = record_choice(Path(args.checkpoint), Path(args.run), Path(args.against), args.metric)
    print(f"{args.checkpoint}: chosen on {choice['split']} ({choice['chosen']['episodes']} episodes), {args.metric} "
          f"{choice['chosen'][args.metric]:.3f} against {choice['against'][args.metric]:.3f}; written to its manifest.json")  # fmt: skip
    return 0


def add_choose(sub: argparse._SubParsersAction) -> None:
    p = subcommand(sub, "choose", "record in a checkpoint's manifest the validation runs it was chosen on",
                   "embodied choose --checkpoint runs/train/equilibrium --run runs/val/new.json --against runs/val/old.json")  # fmt: skip
    p.add_argument("--checkpoint", required=True, help="the checkpoint folder chosen")
    p.add_argument("--run", required=True, help="an `embodied evaluate --split validation --json` summary of it")
    p.add_argument("--against", required=True, help="the same evaluation of the checkpoint it replaces")
    p.add_argument("--metric", default="sr", help="what it must score higher on")
    p.set_defaults(func=cmd_choose)
