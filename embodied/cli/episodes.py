"""`embodied demo`, `run` and `tasks`: one task, planned or scripted, executed and printed step by step."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from embodied.cli.common import planner_help, subcommand
from embodied.errors import UsageError

DEMO_TASK = "store_leftovers-s102-0"  # open the fridge, put the chicken in, close it


def cmd_demo(args: argparse.Namespace) -> int:
    """The quick start: one task, planned by the equilibrium planner (its world model predicting the
    feedback before each execution), executed physically, with report and video."""
    import imageio.v3 as iio

    from embodied.episodes.config import EpisodeConfig, Feedback
    from embodied.episodes.metrics import summarize
    from embodied.episodes.runner import run_episode
    from embodied.evaluation.report import write_report
    from embodied.manifest import write_manifest
    from embodied.physics.world import World
    from embodied.render.floorplan import render_floor_plan
    from embodied.render.renderer import RenderConfig, SceneRenderer
    from embodied.tasks.spec import task_scene
    from planner.registry import make_planner
    from planner.world_models import make_world_model

    task = _find_task(args.task)
    planner = make_planner(args.planner)  # a typo is refused before any physics runs
    learned = args.planner != "oracle"  # the oracle needs no world model: its plan is the expert's
    world_model = make_world_model(args.world_model) if learned else None
    out, started = Path(args.out), time.time() - 1.0  # files older than this run are an earlier demo's
    if out.is_dir() and any(out.iterdir()):
        print(f"{out} holds an earlier demo; its files are replaced (give --out DIR to keep both)", file=sys.stderr)
    out.mkdir(parents=True, exist_ok=True)
    print(f"task {task.id}: {task.title}. {task.description}")
    world = World.from_spec(task_scene(task))
    world.settle(1.0)
    render_floor_plan(world.scene, world.data, out / "floorplan.png")
    with SceneRenderer(world.model, RenderConfig(640, 480, args.preset)) as r:
        iio.imwrite(out / "overview.png", r.render(world.data, "overview"))
    cfg = EpisodeConfig(feedback=Feedback.ENV_WM if learned else Feedback.ENV, max_corrections=args.max_corrections)
    record = run_episode(task, planner, cfg, video=out / "episode.mp4", world_model=world_model)
    _print_episode(record)
    (out / "episode.json").write_text(json.dumps(record, indent=1) + "\n")
    summary = summarize([record]) | {"planner": args.planner, "split": task.split, "mode": "physical", "feedback": cfg.feedback,
                                     "max_corrections": cfg.max_corrections}  # fmt: skip
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    write_report(out)
    write_manifest(out / "run_manifest.json", "demo", {"task": task.id, "planner": args.planner, "episode": cfg}, task.scene.seed)
    print(json.dumps({k: summary[k] for k in ("sr", "gcr", "exec", "wall_s_per_episode")}, indent=2))
    written = sorted(p.name for p in out.iterdir() if p.is_file() and p.stat().st_mtime >= started)
    print(f"wrote {out}/: {', '.join(written)} (open report.md first)")
    return 0


def _find_task(task_id: str, dataset: str | None = None):
    from embodied.tasks.dataset import SPLITS, task_by_id
    from embodied.tasks.splits import split_tasks

    if dataset is None:
        try:
            return task_by_id(task_id)
        except KeyError as e:
            raise UsageError(f"{e.args[0]}; list the ids with `embodied tasks list --split SPLIT` ({', '.join(SPLITS)})") from None
    for split in SPLITS:
        for t in split_tasks(split, dataset):
            if t.id == task_id:
                return t
    raise UsageError(f"no task {task_id!r} in {dataset}; list the ids with `embodied tasks list --split SPLIT --dataset {dataset}`")


def _print_episode(record: dict) -> None:
    physical = record.get("mode") == "physical"  # symbolic steps take no simulated time: nothing to print for them
    for k, rnd in enumerate(record["rounds"], start=1):
        trace = rnd.get("trace")
        if trace:
            settled = "converged" if trace.get("converged") else f"cycle of {trace['cycle']}" if trace.get("cycle") else "at the cap"
            print(f"  {record['planner']} call {k}: {trace['inner_iterations']} drafts ({settled}); its plan:")
            print("".join(f"    {line}\n" for line in rnd["plan"]) or "    (an empty plan)\n", end="")
        if rnd.get("wm_asked"):
            print(f"  world model: {rnd.get('wm_prediction') or 'predicts success'}")
        if not rnd.get("executed", True):
            print("  -> not executed; re-planning" if rnd.get("feedback_source") else "  -> the same plan as before; not executed")
            continue
        for s in rnd["steps"]:
            mark = "ok " if s["success"] else "FAIL"
            timing = f"  ({s['sim_seconds']:.1f} s sim, {s['wall_seconds']:.2f} s wall)" if physical else ""
            print(f"  [{mark}] {s['message']}{timing}")
        if rnd.get("goal_unmet"):
            print(f"  script done; goal not reached: {'; '.join(rnd['goal_unmet'])}")
        if (rnd["failure"] or rnd.get("goal_unmet")) and rnd is not record["rounds"][-1]:
            print("  -> feedback to the planner; re-planning")
    for g in record["goal"]:
        print(f"  goal {'met    ' if g['holds'] else 'NOT met'}: {g['condition']}")
    if "ended_because" in record:
        from embodied.episodes.ending import ended_sentence

        print(f"  ended ({record['ended_because']}): {ended_sentence(record)}")


def cmd_run(args: argparse.Namespace) -> int:
    from embodied.episodes.runner import EpisodeConfig, run_episode
    from planner.script_file import ScriptFilePlanner

    task = _find_task(args.task, args.dataset)
    planner = ScriptFilePlanner(Path(args.plan))
    record = run_episode(task, planner, EpisodeConfig(symbolic=args.symbolic), video=Path(args.video) if args.video else None)
    print(f"task {task.id}: {task.title}. {task.description}")
    _print_episode(record)
    print(json.dumps({k: record[k] for k in ("sr", "gcr", "exec", "env_interactions", "sim_seconds", "wall_seconds")}, indent=2))
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(record, indent=1) + "\n")
        print(f"wrote {args.json}")
    return 0


def cmd_tasks(args: argparse.Namespace) -> int:
    from embodied.tasks.splits import split_tasks

    tasks = sorted(split_tasks(args.split, args.dataset), key=lambda t: t.id)
    for t in tasks:
        print(f"{t.id:40s} {t.title}")
        if args.verbose:
            print(f"{'':40s} {t.description}")
            for line in t.expert_plan:
                print(f"{'':44s}{line}")
    print(f"{len(tasks)} tasks in {args.split}")
    return 0


def add_demo(sub: argparse._SubParsersAction) -> None:
    p = subcommand(sub, "demo", "plan a task with the equilibrium planner, execute it physically, write report and video",
                   "embodied demo", "embodied demo --planner oracle --out runs/demo-oracle",
                   "embodied demo --task put_food_in_fridge-s100-0 --max-corrections 3")  # fmt: skip
    p.add_argument("--task", default=DEMO_TASK, help="the task id (`embodied tasks list` shows them)")
    p.add_argument("--planner", default="equilibrium", help=planner_help("equilibrium uses the committed checkpoints"))
    p.add_argument(
        "--world-model",
        default="learned",
        help="the world model a learned planner's env+wm feedback asks: learned (the committed one), symbolic, or a checkpoint folder",
    )
    p.add_argument("--max-corrections", type=int, default=2, help="re-plans after a failure")
    p.add_argument("--out", default="runs/demo", help="folder for the video, report, episode and plots (an earlier demo's are replaced)")
    p.add_argument("--preset", choices=("fast", "quality"), default="fast", help="rendering: quality turns shadows and MSAA on")
    p.set_defaults(func=cmd_demo)


def add_run(sub: argparse._SubParsersAction) -> None:
    p = subcommand(sub, "run", "execute a script file (one line per action) on a task",
                   "embodied run --task store_leftovers-s102-0 --plan my_plan.txt --symbolic",
                   "embodied run --task store_leftovers-s102-0 --plan my_plan.txt --video runs/run.mp4 --json runs/run.json")  # fmt: skip
    p.add_argument("--task", required=True, help="the task id (`embodied tasks list` shows them)")
    p.add_argument("--plan", required=True, help="text file, one script line per line ('#' comments allowed)")
    p.add_argument("--symbolic", action="store_true", help="execute in the symbolic executor instead of physics")
    p.add_argument("--video", default=None, help="write a captioned MP4 of the episode here (physics only)")
    p.add_argument("--dataset", default=None, help="folder from `embodied dataset build` that holds the task (default: generated)")
    p.add_argument("--json", default=None, help="write the episode record here")
    p.set_defaults(func=cmd_run)


def add_tasks(sub: argparse._SubParsersAction) -> None:
    from embodied.tasks.dataset import EVAL_SPLITS

    p = subcommand(sub, "tasks", "list tasks", "embodied tasks list --split novel_scene -v")
    p.add_argument("action", choices=("list",), help="what to do with them")
    p.add_argument("--split", choices=EVAL_SPLITS, default="train", help="the split whose tasks to list")
    p.add_argument("--dataset", default=None, help="folder from `embodied dataset build` (default: generated)")
    p.add_argument("--verbose", "-v", action="store_true", help="also print descriptions and expert plans")
    p.set_defaults(func=cmd_tasks)
