"""`embodied evaluate` and `prompts`: a planner over a split, and the prompts for a model that runs elsewhere."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from embodied.cli.common import DATA_HELP, VIRTUALHOME_SUITE, planner_help, subcommand, virtualhome_suite
from embodied.errors import UsageError
from embodied.tasks.suites import SUITES, Suite

# `evaluate`'s re-plans when feedback is on and --max-corrections is not given: the paper's reported K (its code's default is 3)
FEEDBACK_CORRECTIONS = 10


def cmd_evaluate(args: argparse.Namespace) -> int:
    from embodied.episodes.config import EpisodeConfig, Feedback
    from embodied.evaluation.evaluate import EvalConfig, evaluate
    from embodied.planner_flags import planner_options

    corrections = args.max_corrections
    if corrections is None:  # feedback without a correction to spend would change nothing: the paper's K unless told
        corrections = 0 if args.feedback == Feedback.NONE else FEEDBACK_CORRECTIONS
    ep = EpisodeConfig(symbolic=args.symbolic, feedback=args.feedback, max_corrections=corrections,
                       goal_feedback=args.goal_feedback, replan_from=args.replan_from)  # fmt: skip
    options = planner_options(args)
    planner = args.planner or ("plans" if options.plans else "oracle")
    dataset = args.dataset
    if args.suite == Suite.VIRTUALHOME:
        dataset = str(virtualhome_suite(args.data, dataset))
    if args.fresh_scenes is not None:
        from embodied.tasks.fresh import check_fresh_split, fresh_dataset

        if dataset is not None:
            raise UsageError("--fresh-scenes builds its own dataset; give it or --dataset, not both")
        check_fresh_split(args.split)
        dataset = str(fresh_dataset(args.fresh_scenes, args.seed))
        print(f"{args.fresh_scenes} fresh houses drawn with seed {args.seed}: dataset {dataset}", file=sys.stderr)
    cfg = EvalConfig(planner=planner, split=args.split, episodes=args.episodes, dataset=dataset, episode=ep,
                     videos=args.videos, workers=args.workers, backend=args.backend, seed=args.seed, planner_options=options,
                     world_model=args.world_model)  # fmt: skip
    summary = evaluate(cfg, Path(args.json), fresh=args.fresh)
    if summary.get("tasks_without_plan"):  # said after the run, so a refusal before it stays one line
        print(f"{summary['tasks_without_plan']} of {summary['episodes']} tasks had no plan in {options.plans}: each ran the empty plan "
              "and failed", file=sys.stderr)  # fmt: skip
    if args.max_corrections is None and corrections:  # said after the run, so a refusal before it stays one line
        print(f"--feedback {args.feedback}: up to {corrections} corrections an episode (--max-corrections N to change)", file=sys.stderr)
    keys = ("episodes", "sr", "gcr", "exec", "exec_lax", "wall_s_per_episode", "planner_s_per_episode", "mean_inner_iterations",
            "repairs", "repairs_stopping_earlier", "replans_after_env_failure", "env_interactions_per_episode", "wm_calls_per_episode",
            "wm_false_pass_rate", "wm_false_reject_rate", "ended_because",
            "symbolic_physical_agreement", "failure_kinds", "tasks_without_plan",
            "run_wall_s", "resumed_episodes", "errored_episodes")  # fmt: skip
    print(json.dumps({k: summary[k] for k in keys if k in summary}, indent=2))
    print(f"wrote {args.json} and {Path(args.json).parent / 'report.md'}")
    if summary["errors"]:
        print(f"{len(summary['errors'])} episodes ended in an error (listed in {args.json}); they run again on resume", file=sys.stderr)
        return 1
    return 0


def cmd_prompts(args: argparse.Namespace) -> int:
    from embodied.evaluation.evaluate import EvalConfig, select_tasks
    from embodied.evaluation.prompts import export_prompts

    tasks = select_tasks(EvalConfig(planner="noop", split=args.split, episodes=args.episodes, dataset=args.dataset, seed=args.seed))
    n = export_prompts(tasks, Path(args.out))
    draw = f" --episodes {args.episodes} --seed {args.seed}" if args.episodes else ""
    print(f"wrote {n} prompts of split {args.split} to {args.out}; score the answers with "
          f"`embodied evaluate --plans PLANS.jsonl --split {args.split}{draw}`")  # fmt: skip
    return 0


def add_evaluate(sub: argparse._SubParsersAction) -> None:
    from embodied.episodes.config import FEEDBACK_MODES, REPLAN_MODES, Feedback, ReplanFrom
    from embodied.evaluation.parallel import BACKENDS
    from embodied.planner_flags import add_planner_flags
    from embodied.tasks.dataset import EVAL_SPLITS

    p = subcommand(sub, "evaluate", "run a planner over a split and report SR / GCR / Exec",
                   "embodied evaluate --planner oracle --split novel_scene --episodes 20 --workers 2 --json runs/eval/oracle.json",
                   "embodied evaluate --planner equilibrium --split novel_scene --symbolic --feedback env+wm --world-model learned "
                   "--replan-from reset --json runs/eval/eq.json",
                   "embodied evaluate --plans answers.jsonl --split novel_scene --symbolic --json runs/eval/offline.json")  # fmt: skip
    p.add_argument(
        "--planner",
        default=None,
        help=planner_help("learned ones read --checkpoint or the committed one (default oracle; with --plans, plans)"),
    )
    p.add_argument("--split", choices=EVAL_SPLITS, default="novel_scene",
                   help="train, a held-out split, or validation (training templates in houses kept for choosing)")  # fmt: skip
    p.add_argument("--episodes", type=int, default=None, help="how many tasks of the split (default: all)")
    p.add_argument("--dataset", default=None, help="folder from `embodied dataset build` (default: generate the split)")
    p.add_argument(
        "--suite",
        choices=SUITES,
        default=Suite.PROCEDURAL.value,
        help=f"virtualhome: VirtualHome's programs in its apartments (the suite in --dataset, default {VIRTUALHOME_SUITE})",
    )
    p.add_argument("--data", default=None, help=DATA_HELP)
    p.add_argument("--symbolic", action="store_true", help="execute in the symbolic executor instead of physics")
    p.add_argument("--feedback", choices=FEEDBACK_MODES, default=Feedback.NONE.value, help="wm and env+wm need --world-model")
    p.add_argument("--max-corrections", type=int, default=None,
                   help=f"re-plans after a failure (default: 0 without feedback, else {FEEDBACK_CORRECTIONS}, "
                        "as the paper reports)")  # fmt: skip
    p.add_argument(
        "--replan-from",
        choices=REPLAN_MODES,
        default=ReplanFrom.CURRENT.value,
        help="current: a re-planned round goes on from where the robot is; reset: the world goes back to the task's start",
    )
    p.add_argument("--world-model", default=None, help="world model for --feedback wm / env+wm: a name (symbolic) or a checkpoint folder")
    p.add_argument("--wm-bar", type=float, default=None,
                   help="a learned step world model fails the first step whose p(ok) is under this (default: the first whose "
                        "likeliest verdict is not ok; `embodied bench world-model --run` shows each bar's trade)")  # fmt: skip
    add_planner_flags(p)
    p.add_argument(
        "--goal-feedback",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="tell the planner which goal conditions are unmet when its script ran to the end (default: on)",
    )
    p.add_argument("--videos", default=None, help="folder for one MP4 per episode")
    p.add_argument("--workers", type=int, default=1, help="episode processes (one per core)")
    p.add_argument("--backend", choices=BACKENDS, default="local", help="local processes, or a Ray cluster")
    p.add_argument("--seed", type=int, default=0, help="the order of the tasks, and the draw of --fresh-scenes")
    p.add_argument(
        "--fresh-scenes", type=int, default=None, help="N houses never used before, drawn with --seed (built once into runs/fresh/)"
    )
    p.add_argument("--json", required=True, help="summary JSON path; episodes go to <json stem>.episodes.jsonl")
    p.add_argument("--fresh", action="store_true", help="start over: move an existing episode log aside (.prev) instead of resuming it")
    p.set_defaults(func=cmd_evaluate)


def add_prompts(sub: argparse._SubParsersAction) -> None:
    from embodied.tasks.dataset import EVAL_SPLITS

    p = subcommand(sub, "prompts", "write each task's prompt to a JSONL file, for models that run elsewhere",
                   "embodied prompts export --split novel_scene --out runs/prompts/novel_scene.jsonl",
                   "embodied prompts export --split both_novel --episodes 20 --seed 3 --out runs/prompts/both_novel-20.jsonl")  # fmt: skip
    p.add_argument("action", choices=("export",), help="what to do")
    p.add_argument("--split", choices=EVAL_SPLITS, default="novel_scene", help="the split whose tasks to write")
    p.add_argument("--episodes", type=int, default=None, help="the first N tasks `embodied evaluate` draws with --seed (default: all)")
    p.add_argument("--seed", type=int, default=0, help="the draw of --episodes, as evaluate's")
    p.add_argument("--dataset", default=None, help="folder from `embodied dataset build` (default: generate the split)")
    p.add_argument("--out", required=True, help="the JSONL file to write")
    p.set_defaults(func=cmd_prompts)
