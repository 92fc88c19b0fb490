"""The `embodied` command line (also `python -m embodied`).

embodied demo   [--task ID] [--out DIR]          plan a task with the equilibrium planner, execute it
                                                 physically, write the report and a video (the quick start)
embodied evaluate --planner P --split S ...      SR / GCR / Exec over a split, report with plots
embodied run --task ID --plan FILE [--symbolic]  execute a script a person wrote, step by step
embodied tasks list --split S                    task ids and titles
embodied dataset build --out DIR                 the four splits as JSONL, with a data card
embodied train supervised|planner|world-model    train the planner from scratch, then in equilibrium rounds; the world model
embodied render [--seed S] --out house.png       a labelled floor plan or a camera image (--suite virtualhome --scene N)
embodied virtualhome import [--data DIR]         VirtualHome's apartments in physics and its programs as tasks
embodied state  [--seed S] [--json OUT]          the symbolic state after settling
embodied bench NAME --json OUT                   benchmark figures (world, skills, symbolic, ...)
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import NoReturn

from embodied.errors import Interrupted, UsageError
from embodied.paths import ASSETS_DIR, virtualhome_dir
from embodied.tasks.suites import SUITES, Suite

DEFAULT_SEED = 0


VIRTUALHOME_SUITE = Path("runs/virtualhome")  # where `embodied virtualhome import` writes the task suite
DATA_HELP = "the VirtualHome data directory (default: $VIRTUALHOME_DIR or ../shared/virtualhome)"


def _use_virtualhome_data(data: str | None) -> Path:
    """Point VIRTUALHOME_DIR at `--data` (worker processes inherit it); error out when the data is missing."""
    import os

    from embodied.virtualhome.graph import data_file

    if data:
        os.environ["VIRTUALHOME_DIR"] = str(Path(data).resolve())
    root = virtualhome_dir()
    data_file(root, "programs.jsonl")
    return root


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
        _use_virtualhome_data(args.data)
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


DEMO_TASK = "store_leftovers-s102-0"  # open the fridge, put the chicken in, close it
# `evaluate`'s re-plans when feedback is on and --max-corrections is not given: the paper's reported K (its code's default is 3)
FEEDBACK_CORRECTIONS = 10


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
        dataset = str(_virtualhome_suite(args.data, dataset))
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
            "repairs", "replans_after_env_failure", "env_interactions_per_episode", "wm_calls_per_episode", "wm_false_pass_rate",
            "wm_false_reject_rate", "ended_because",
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


def _virtualhome_suite(data: str | None, dataset: str | None) -> Path:
    """The VirtualHome task suite folder: `dataset`, else VIRTUALHOME_SUITE, built there when missing."""
    root = _use_virtualhome_data(data)
    out = Path(dataset) if dataset else VIRTUALHOME_SUITE
    if not (out / "data_card.json").is_file():
        from embodied.tasks.virtualhome_suite import build_suite

        print(f"building the VirtualHome task suite into {out} (once)", file=sys.stderr)
        build_suite(str(root), out)
    return out


def cmd_virtualhome(args: argparse.Namespace) -> int:
    from embodied.bench.virtualhome_report import import_report, print_report, write_report

    root = _use_virtualhome_data(args.data)
    report = import_report(str(root), Path(args.out))
    print_report(report)
    if args.json:
        write_report(report, Path(args.json))
        print(f"wrote {args.json}; the task suite is in {args.out}")
    return 0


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


def cmd_train(args: argparse.Namespace) -> int:
    """Train a planner model; the whole config is a dataclass, the flags override a few fields.
    `all` trains the three default checkpoints in order into --out (default: assets/checkpoints;
    with --suite virtualhome, runs/train/virtualhome)."""
    if args.epochs is not None and args.epochs <= 0:
        raise UsageError(f"--epochs must be more than 0, not {args.epochs}")
    for flag, value in (("--rounds", args.rounds), ("--tasks-per-round", args.tasks_per_round), ("--max-examples", args.max_examples)):
        if value is not None and value < 1:
            raise UsageError(f"{flag} must be 1 or more, not {value}")
    if args.curriculum < 0 or args.subwords < 0:
        raise UsageError(f"--curriculum and --subwords must be 0 or more, not {args.curriculum} and {args.subwords}")
    if args.state_variants is not None and (
        args.state_variants < 0 or args.stage != "world-model" or args.model or args.suite == Suite.VIRTUALHOME
    ):
        raise UsageError(f"--state-variants is 0 or more, for train world-model on the procedural houses without --model; "
                         f"not {args.state_variants} for {args.stage}")  # fmt: skip
    if args.suite != Suite.VIRTUALHOME and (args.dataset or args.data):
        raise UsageError("--dataset and --data name the VirtualHome suite and data: give them with --suite virtualhome")
    runs = Path("runs/train/virtualhome" if args.suite == Suite.VIRTUALHOME else "runs/train")
    if args.out is not None and Path(args.out).exists() and not Path(args.out).is_dir():  # before minutes of building data
        raise UsageError(f"--out {args.out} is a file; give a folder for the checkpoint")
    if args.model is not None:
        return _train_lora(args)
    if args.stage == "all":
        root = Path(args.out or (runs if args.suite == Suite.VIRTUALHOME else ASSETS_DIR / "checkpoints"))
        first = _train_supervised(args, runs / "supervised-first")
        supervised = _train_supervised(argparse.Namespace(**{**vars(args), "epochs": None}), root / "planner-supervised", init=first)
        _train_rounds(args, supervised, root / "planner-equilibrium")
        _train_world_model(args, root / "world-model", None, None)  # as committed: without the rounds' pairs (--pairs adds them)
        return 0
    if args.stage == "supervised":
        _train_supervised(args, Path(args.out or runs / "supervised"), Path(args.init) if args.init else None)
    elif args.stage == "world-model":
        _train_world_model(args, Path(args.out or runs / "world-model"), Path(args.pairs) if args.pairs else None, args.init)
    else:
        init = Path(args.init or runs / "supervised")
        if not init.is_dir():
            suite = " --suite virtualhome" if args.suite == Suite.VIRTUALHOME else ""
            raise UsageError(f"--init {init} is not a checkpoint folder; train one with `embodied train supervised{suite}`")
        _train_rounds(args, init, Path(args.out or runs / "equilibrium"))
    return 0


def _training_data(args: argparse.Namespace, **fields: int) -> dict:
    """`{"data": ...}` for a training config: the VirtualHome suite's train split with `--suite
    virtualhome`; the procedural houses with `--curriculum N` drafts each; else nothing (the
    config's own procedural houses). `fields` override the data's."""
    if args.suite != Suite.VIRTUALHOME:
        if not args.curriculum:
            return {}
        from planner.training.procedural_tasks import TrainingData

        return {"data": TrainingData(curriculum_per_house=args.curriculum, **fields)}
    if args.curriculum:
        raise UsageError("--curriculum draws procedural tasks; the VirtualHome suite has none yet")
    from planner.training.virtualhome_tasks import VirtualHomeTrainingData

    return {"data": VirtualHomeTrainingData(suite_dir=str(_virtualhome_suite(args.data, args.dataset)), **fields)}


def _train_supervised(args: argparse.Namespace, out: Path, init: Path | None = None) -> Path:
    """The supervised stage from scratch, or (`init`) its continuation (`planner.training.supervised.continued`)."""
    from dataclasses import replace

    from planner.training.supervised import TrainConfig, continued, train_supervised

    cfg = TrainConfig(out=str(out), seed=args.seed, device=args.device, subwords=args.subwords, **_training_data(args))
    if init is not None:
        cfg = continued(cfg, str(init))
    out = train_supervised(replace(cfg, epochs=args.epochs) if args.epochs is not None else cfg)
    return _trained(out, ("parameters", "steps", "tokens_per_s", "wall_s", "final_val_loss"))


def _train_lora(args: argparse.Namespace) -> int:
    """LoRA adapters over `--model`: the supervised stage, the equilibrium rounds (`--init` a supervised adapter) or the world model."""
    if args.stage == "all":
        raise UsageError("--model trains one stage at a time: supervised, then planner --init ADAPTER, then world-model")
    if args.suite != Suite.PROCEDURAL or args.curriculum or args.subwords or (args.init and args.stage != "planner"):
        raise UsageError("--model takes the procedural training data as it is: leave out --suite, --curriculum and --subwords "
                         "(and --init, except for planner: the supervised adapter the rounds go on training)")  # fmt: skip
    if args.stage == "planner" and (args.epochs is not None or args.max_examples is not None):
        raise UsageError("train planner --model runs one epoch a round over that round's examples: give --rounds and "
                         "--tasks-per-round, not --epochs or --max-examples")  # fmt: skip
    from planner.training.lora import LoraTrainConfig

    epochs = {"epochs": args.epochs} if args.epochs is not None else {}
    out = args.out or f"runs/train/lora{'' if args.stage == 'supervised' else '-' + args.stage}"
    cfg = LoraTrainConfig(model=args.model, out=str(out), r=args.lora_r, qlora=args.qlora, max_examples=args.max_examples,
                          device=args.device, seed=args.seed, **epochs)  # fmt: skip
    if args.stage == "planner":
        from planner.training.lora_rounds import LoraRoundsConfig, train_lora_rounds

        rounds = LoraRoundsConfig(model=args.model, init=args.init, out=str(out), r=args.lora_r, qlora=args.qlora, device=args.device,
                                  seed=args.seed, **_round_counts(args))  # fmt: skip
        written, keys = train_lora_rounds(rounds), ("rounds", "trainable_parameters", "steps", "first_loss", "final_loss")
        use = f"plan with --planner equilibrium --model {args.model} --lora {written}"
    elif args.stage == "world-model":
        from planner.training.world_model import WorldModelConfig, train_world_model_lora

        written = train_world_model_lora(cfg, WorldModelConfig(pairs=args.pairs, pairs_from=args.pairs_from))
        keys = ("examples", "trainable_parameters", "steps", "wall_s", "first_loss", "final_loss")
        use = f"judge with --world-model {written}"
    else:
        from planner.training.lora import train_lora

        written, keys = train_lora(cfg), ("examples", "trainable_parameters", "steps", "wall_s", "first_loss", "final_loss")
        use = f"plan with --model {args.model} --lora {written}; go on with `embodied train planner --model {args.model} --init {written}`"
    manifest = json.loads((Path(written) / "manifest.json").read_text())
    print(json.dumps({k: manifest[k] for k in keys if k in manifest}, indent=2, default=str))
    print(f"wrote {written}/: the adapter, manifest.json and its plots; {use}")
    return 0


def _round_counts(args: argparse.Namespace) -> dict:
    """The rounds config's fields the flags set: `rounds`, `tasks_per_round`."""
    return {k: v for k, v in (("rounds", args.rounds), ("tasks_per_round", args.tasks_per_round)) if v is not None}


def _train_rounds(args: argparse.Namespace, init: Path, out: Path) -> Path:

    from planner.training.equilibrium_rounds import EquilibriumConfig, train_equilibrium

    cfg = EquilibriumConfig(init=str(init), out=str(out), seed=args.seed, **_training_data(args), **_round_counts(args))
    return _trained(train_equilibrium(cfg), ("parameters", "rounds"))


def _train_world_model(args: argparse.Namespace, out: Path, pairs: Path | None, init: str | None) -> Path:
    """The world model from scratch, or (`init`, a world-model checkpoint) one more epoch of it."""
    from dataclasses import replace

    from planner.training.world_model import WorldModelConfig, train_world_model

    for flag, folder, kind in (("--init", init, "world_model"), ("--pairs-from", args.pairs_from, "planner")):  # before minutes of data
        manifest = Path(folder or "") / "manifest.json"
        if folder is not None and (not manifest.is_file() or json.loads(manifest.read_text()).get("kind") != kind):
            raise UsageError(f"{flag} {folder} is not a {kind.replace('_', '-')} checkpoint (no manifest.json of kind {kind})")
    variants = args.state_variants or 0  # without --curriculum: the committed world model's data with these variants
    data = _training_data(args, state_variants=variants) or {"data": replace(WorldModelConfig().data, state_variants=variants)}
    cfg = WorldModelConfig(seed=args.seed, pairs=str(pairs) if pairs else None, pairs_from=args.pairs_from, **data)
    train = replace(cfg.train, out=str(out), device=args.device)
    if init:  # one more epoch at the rate the planner's second stage goes on with (`supervised.continued`)
        train = replace(train, init=init, epochs=1.0, lr=5e-4, warmup_steps=20)
    train = replace(train, **({"epochs": args.epochs} if args.epochs is not None else {}))
    keys = ("parameters", "steps", "tokens_per_s", "wall_s", "final_val_loss", "data")
    return _trained(train_world_model(replace(cfg, train=train)), keys)


def _trained(out: Path, keys: tuple[str, ...]) -> Path:
    manifest = json.loads((out / "manifest.json").read_text())
    print(json.dumps({k: manifest[k] for k in keys}, indent=2))
    print(f"wrote {out}/: model.safetensors, tokenizer.json, manifest.json and its plots")
    return out


def cmd_dataset(args: argparse.Namespace) -> int:
    from embodied.tasks.dataset import DatasetConfig, build_dataset

    cfg = DatasetConfig.small() if args.small else DatasetConfig()
    card = build_dataset(Path(args.out), cfg)
    for split, s in card["splits"].items():
        print(f"{split:12s} {s['tasks']:4d} tasks, {len(s['scenes'])} scenes, {len(s['templates'])} templates")
    print(f"wrote {args.out}/: {', '.join(f'{s}.jsonl' for s in card['splits'])}, data_card.json, README.md")
    return 0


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


class _Parser(argparse.ArgumentParser):
    """Bad flags give one line on stderr (and exit status 2), like every other refusal."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


class _HelpFormatter(argparse.ArgumentDefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    """Every option's default shown (unless it is unset or the help already says it); the examples kept as written."""

    def _get_help_string(self, action: argparse.Action) -> str:
        said = "(default" in (action.help or "")
        return action.help if said or action.default is None or action.default is False else super()._get_help_string(action)


def _subcommand(sub: argparse._SubParsersAction, name: str, summary: str, *examples: str) -> argparse.ArgumentParser:
    """A subcommand whose --help opens with `summary` and ends with runnable examples."""
    epilog = "examples:\n" + "\n".join(f"  {e}" for e in examples) if examples else None
    return sub.add_parser(name, help=summary, description=summary[0].upper() + summary[1:] + ".", epilog=epilog,
                          formatter_class=_HelpFormatter)  # fmt: skip


def _planner_help(default_note: str) -> str:
    from planner.registry import planner_names

    return f"one of {', '.join(planner_names())}, or package.module:Name; {default_note}"


def _add_demo(sub: argparse._SubParsersAction) -> None:
    p = _subcommand(sub, "demo", "plan a task with the equilibrium planner, execute it physically, write report and video",
                    "embodied demo", "embodied demo --planner oracle --out runs/demo-oracle",
                    "embodied demo --task put_food_in_fridge-s100-0 --max-corrections 3")  # fmt: skip
    p.add_argument("--task", default=DEMO_TASK, help="the task id (`embodied tasks list` shows them)")
    p.add_argument("--planner", default="equilibrium", help=_planner_help("equilibrium uses the committed checkpoints"))
    p.add_argument(
        "--world-model",
        default="learned",
        help="the world model a learned planner's env+wm feedback asks: learned (the committed one), symbolic, or a checkpoint folder",
    )
    p.add_argument("--max-corrections", type=int, default=2, help="re-plans after a failure")
    p.add_argument("--out", default="runs/demo", help="folder for the video, report, episode and plots (an earlier demo's are replaced)")
    p.add_argument("--preset", choices=("fast", "quality"), default="fast", help="rendering: quality turns shadows and MSAA on")
    p.set_defaults(func=cmd_demo)


def _add_evaluate(sub: argparse._SubParsersAction) -> None:
    from embodied.episodes.config import FEEDBACK_MODES, REPLAN_MODES, Feedback, ReplanFrom
    from embodied.evaluation.parallel import BACKENDS
    from embodied.planner_flags import add_planner_flags
    from embodied.tasks.dataset import EVAL_SPLITS

    p = _subcommand(sub, "evaluate", "run a planner over a split and report SR / GCR / Exec",
                    "embodied evaluate --planner oracle --split novel_scene --episodes 20 --workers 2 --json runs/eval/oracle.json",
                    "embodied evaluate --planner equilibrium --split novel_scene --symbolic --feedback env+wm --world-model learned "
                    "--replan-from reset --json runs/eval/eq.json",
                    "embodied evaluate --plans answers.jsonl --split novel_scene --symbolic --json runs/eval/offline.json")  # fmt: skip
    p.add_argument(
        "--planner",
        default=None,
        help=_planner_help("learned ones read --checkpoint or the committed one (default oracle; with --plans, plans)"),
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


def _add_prompts(sub: argparse._SubParsersAction) -> None:
    from embodied.tasks.dataset import EVAL_SPLITS

    p = _subcommand(sub, "prompts", "write each task's prompt to a JSONL file, for models that run elsewhere",
                    "embodied prompts export --split novel_scene --out runs/prompts/novel_scene.jsonl",
                    "embodied prompts export --split both_novel --episodes 20 --seed 3 --out runs/prompts/both_novel-20.jsonl")  # fmt: skip
    p.add_argument("action", choices=("export",), help="what to do")
    p.add_argument("--split", choices=EVAL_SPLITS, default="novel_scene", help="the split whose tasks to write")
    p.add_argument("--episodes", type=int, default=None, help="the first N tasks `embodied evaluate` draws with --seed (default: all)")
    p.add_argument("--seed", type=int, default=0, help="the draw of --episodes, as evaluate's")
    p.add_argument("--dataset", default=None, help="folder from `embodied dataset build` (default: generate the split)")
    p.add_argument("--out", required=True, help="the JSONL file to write")
    p.set_defaults(func=cmd_prompts)


def _add_run(sub: argparse._SubParsersAction) -> None:
    p = _subcommand(sub, "run", "execute a script file (one line per action) on a task",
                    "embodied run --task store_leftovers-s102-0 --plan my_plan.txt --symbolic",
                    "embodied run --task store_leftovers-s102-0 --plan my_plan.txt --video runs/run.mp4 --json runs/run.json")  # fmt: skip
    p.add_argument("--task", required=True, help="the task id (`embodied tasks list` shows them)")
    p.add_argument("--plan", required=True, help="text file, one script line per line ('#' comments allowed)")
    p.add_argument("--symbolic", action="store_true", help="execute in the symbolic executor instead of physics")
    p.add_argument("--video", default=None, help="write a captioned MP4 of the episode here (physics only)")
    p.add_argument("--dataset", default=None, help="folder from `embodied dataset build` that holds the task (default: generated)")
    p.add_argument("--json", default=None, help="write the episode record here")
    p.set_defaults(func=cmd_run)


def _add_tasks(sub: argparse._SubParsersAction) -> None:
    from embodied.tasks.dataset import EVAL_SPLITS

    p = _subcommand(sub, "tasks", "list tasks", "embodied tasks list --split novel_scene -v")
    p.add_argument("action", choices=("list",), help="what to do with them")
    p.add_argument("--split", choices=EVAL_SPLITS, default="train", help="the split whose tasks to list")
    p.add_argument("--dataset", default=None, help="folder from `embodied dataset build` (default: generated)")
    p.add_argument("--verbose", "-v", action="store_true", help="also print descriptions and expert plans")
    p.set_defaults(func=cmd_tasks)


def _add_train(sub: argparse._SubParsersAction) -> None:
    p = _subcommand(sub, "train", "train the language-model planner: supervised first, then the equilibrium rounds (planner)",
                    "embodied train supervised --out runs/train/supervised",
                    "embodied train planner --init runs/train/supervised --out runs/train/equilibrium",
                    "embodied train all",
                    "embodied train supervised --model my-hf-model --lora-r 8 --max-examples 2000 --out runs/train/lora",
                    "embodied train planner --model my-hf-model --init runs/train/lora --rounds 2 --tasks-per-round 64",
                    "embodied train world-model --model my-hf-model --lora-r 8 --max-examples 4000")  # fmt: skip
    p.add_argument(
        "stage",
        choices=("supervised", "planner", "world-model", "all"),
        help="all: the three default checkpoints in order (supervised, planner, world-model)",
    )
    p.add_argument(
        "--out",
        default=None,
        help="checkpoint folder (default: runs/train[/virtualhome]/STAGE; all: assets/checkpoints, or runs/train/virtualhome)",
    )
    p.add_argument(
        "--epochs", type=float, default=None, help="supervised, world-model: passes over the training examples (default: the config's)"
    )
    p.add_argument(
        "--init",
        default=None,
        help="planner: the supervised checkpoint the rounds start from (runs/train[/virtualhome]/supervised); supervised: a checkpoint "
        "to go on training one epoch, expert plans in id order (the committed planner's second stage); world-model: a world-model "
        "checkpoint to go on training one epoch",
    )
    p.add_argument("--rounds", type=int, default=None, help="planner: equilibrium training rounds (default: the config's)")
    p.add_argument("--tasks-per-round", type=int, default=None, help="planner: training tasks solved a round (default: the config's)")
    p.add_argument("--curriculum", type=int, default=0,
                   help="curriculum drafts per training house (embodied/tasks/curriculum.py; about half are kept); "
                        "default 0, as the committed checkpoints")  # fmt: skip
    p.add_argument("--subwords", type=int, default=0,
                   help="supervised from scratch: WordPiece pieces in the tokenizer beyond its words (default 0: word level, "
                        "as the committed checkpoints)")  # fmt: skip
    p.add_argument("--state-variants", type=int, default=None,
                   help="world-model: draws of flipped start states per training task, as the planner's data has one "
                        "(default 0, as the committed world model)")  # fmt: skip
    p.add_argument("--pairs", default=None, help="world-model: the (plan, feedback) pairs of a planner's rounds (world_model_pairs.jsonl)")
    p.add_argument("--pairs-from", default=None,
                   help="world-model: a planner checkpoint; its equilibria on 1,024 training tasks, labelled by the executor, are "
                        "trained on too")  # fmt: skip
    p.add_argument("--device", choices=("cpu", "cuda"), default="cpu", help="where the model trains")
    p.add_argument("--seed", type=int, default=0, help="the training seed (same seed, same weights)")
    p.add_argument(
        "--suite",
        choices=SUITES,
        default=Suite.PROCEDURAL.value,
        help="procedural: the training houses and templates (default); virtualhome: the train split of the VirtualHome suite "
        f"(in --dataset, default {VIRTUALHOME_SUITE}, built there when missing); outputs default to runs/train/virtualhome/STAGE",
    )
    p.add_argument("--dataset", default=None, help="--suite virtualhome: the suite folder")
    p.add_argument("--data", default=None, help=DATA_HELP)
    g = p.add_argument_group("LoRA on any Hugging Face model (supervised, planner: the equilibrium rounds, world-model)")
    g.add_argument("--model", default=None, help="a local Hugging Face causal LM folder to fine-tune with LoRA adapters; "
                   "planner: --init is the supervised adapter (without one, new adapters)")  # fmt: skip
    g.add_argument("--lora-r", type=int, default=8, help="the adapters' rank")
    g.add_argument("--qlora", action="store_true", help="the base model in 4 bits (bitsandbytes; --device cuda)")
    g.add_argument("--max-examples", type=int, default=None,
                   help="supervised, world-model: a seeded draw of N training examples (default: all)")  # fmt: skip

    p.set_defaults(func=cmd_train)


def _add_dataset(sub: argparse._SubParsersAction) -> None:
    p = _subcommand(sub, "dataset", "build the task dataset", "embodied dataset build --out runs/dataset")
    p.add_argument("action", choices=("build",), help="what to do")
    p.add_argument("--out", required=True, help="folder for the splits ({split}.jsonl) and the data card")
    p.add_argument("--small", action="store_true", help="three scenes only (tests, quick looks)")
    p.set_defaults(func=cmd_dataset)


def _add_render(sub: argparse._SubParsersAction) -> None:
    p = _subcommand(sub, "render", "render a labelled floor plan or a camera view of a house",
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


def _add_virtualhome(sub: argparse._SubParsersAction) -> None:
    p = _subcommand(sub, "virtualhome", "import VirtualHome's apartments into physics and ground its programs as tasks",
                    "embodied virtualhome import --json runs/virtualhome_import.json")  # fmt: skip
    p.add_argument("action", choices=("import",), help="what to do")
    p.add_argument("--data", default=None, help=DATA_HELP)
    p.add_argument("--json", default=None, help="write the import report here")
    p.add_argument("--out", default=str(VIRTUALHOME_SUITE), help="folder for the task suite ({split}.jsonl and a data card)")
    p.set_defaults(func=cmd_virtualhome)


def _add_state(sub: argparse._SubParsersAction) -> None:
    p = _subcommand(sub, "state", "print the symbolic state of a settled house", "embodied state --seed 0 --json graph.json")
    p.add_argument("--seed", type=int, default=DEFAULT_SEED, help="the procedural house's seed")
    p.add_argument("--json", help="also write the VirtualHome-style graph here")
    p.set_defaults(func=cmd_state)


def _add_bench(sub: argparse._SubParsersAction) -> None:
    from embodied.bench import BENCHES

    p = _subcommand(sub, "bench", "benchmarks that write JSON figures",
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


def _add_choose(sub: argparse._SubParsersAction) -> None:
    p = _subcommand(sub, "choose", "record in a checkpoint's manifest the validation runs it was chosen on",
                    "embodied choose --checkpoint runs/train/equilibrium --run runs/val/new.json --against runs/val/old.json")  # fmt: skip
    p.add_argument("--checkpoint", required=True, help="the checkpoint folder chosen")
    p.add_argument("--run", required=True, help="an `embodied evaluate --split validation --json` summary of it")
    p.add_argument("--against", required=True, help="the same evaluation of the checkpoint it replaces")
    p.add_argument("--metric", default="sr", help="what it must score higher on")
    p.set_defaults(func=cmd_choose)


SUBCOMMANDS = (
    _add_demo,
    _add_evaluate,
    _add_prompts,
    _add_run,
    _add_tasks,
    _add_train,
    _add_dataset,
    _add_render,
    _add_virtualhome,
    _add_state,
    _add_bench,
    _add_choose,
)  # in the order `embodied --help` lists them


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="embodied", description="Physics-grounded household planning benchmark")
    sub = parser.add_subparsers(dest="command", required=True)
    for add in SUBCOMMANDS:
        add(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run one command; bad input prints one line on stderr and returns 2, Ctrl-C returns 130."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except UsageError as e:
        print(f"embodied {args.command}: error: {e}", file=sys.stderr)
        return 2
    except Interrupted as e:
        print(e, file=sys.stderr)
        return 130
    except KeyboardInterrupt:
        print(f"embodied {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
