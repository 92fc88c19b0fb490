"""Evaluate a planner on a split: episodes in parallel, appended to JSONL as they finish (so an
interrupted run resumes where it stopped), then a summary JSON and a Markdown report with plots.

    embodied evaluate --planner oracle --split novel_scene --episodes 20 --workers 2 --json runs/eval/oracle.json

Files next to `--json OUT`: `OUT` (summary: sr, gcr, exec, episodes, wall_s_per_episode, ...),
`OUT.episodes.jsonl` (one record per episode), `OUT.manifest.json` (config, versions, machine),
and `report.md` with its PNG plots in the same folder, covering every summary in that folder
(so evaluating each split into one folder gives one report across splits).

Everything that can be checked is checked before the first episode runs (`prepare`): the
planner and its options, the world model (which `--feedback wm` and `env+wm` need), the counts,
the dataset file line by line, that each task's house is still the one it
was built in, and that the output path can be written. A resume reuses a finished episode only
when its record carries this run's identity (`identity.RunIdentity`); an output that holds
episodes of another run is refused with the fields that differ, unless `fresh` starts over.
Episodes that ended in an error (a harness exception, a worker that died) are recorded with
their kind and message, reported in the summary, and run again on the next resume.
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import dataclass, field, replace
from enum import StrEnum
from functools import cache
from pathlib import Path

import numpy as np
from tqdm import tqdm

from embodied.episodes.config import ReplanFrom
from embodied.episodes.metrics import summarize
from embodied.episodes.runner import EpisodeConfig, run_episode
from embodied.errors import Interrupted, RunConflict, UsageError
from embodied.evaluation.episode_log import EpisodeLog
from embodied.evaluation.identity import RunIdentity, code_version, dataset_fingerprint, task_fingerprint
from embodied.evaluation.parallel import BACKENDS, run_jobs
from embodied.tasks.dataset import EVAL_SPLITS, check_fresh
from embodied.tasks.spec import TaskSpec
from embodied.tasks.splits import split_tasks
from planner.base import PlannerOptions


class EpisodeError(StrEnum):
    """Why an episode produced no result (it is run again on resume)."""

    EXCEPTION = "EXCEPTION"  # the harness raised: a bug, recorded with its traceback
    WORKER_DIED = "WORKER_DIED"  # the process running it died (killed, out of memory, a native crash)


@dataclass(frozen=True)
class EvalConfig:
    planner: str = "oracle"
    split: str = "novel_scene"
    episodes: int | None = None  # None: the whole split
    dataset: str | None = None  # a folder from `embodied dataset build`; None: build the split in memory
    episode: EpisodeConfig = field(default_factory=EpisodeConfig)
    videos: str | None = None  # folder for one MP4 per episode (physical runs)
    workers: int = 1
    backend: str = "local"
    seed: int = 0  # which episodes are drawn when `episodes` is less than the split
    planner_options: PlannerOptions = field(default_factory=PlannerOptions)  # checkpoint, inner-iteration cap, history
    world_model: str | None = None  # a registered name (`planner.world_models`) or a checkpoint folder

    def __post_init__(self) -> None:
        from planner.registry import planner_factory

        if self.split not in EVAL_SPLITS:
            raise UsageError(f"unknown split {self.split!r}; valid splits: {', '.join(EVAL_SPLITS)}")
        planner_factory(self.planner)  # refuses an unknown name with the valid ones
        if self.episodes is not None and self.episodes < 1:
            raise UsageError(f"episodes must be 1 or more (or left out for the whole split), not {self.episodes}")
        if self.workers < 1:
            raise UsageError(f"workers must be 1 or more, not {self.workers}")
        if self.backend not in BACKENDS:
            raise UsageError(f"unknown backend {self.backend!r}; valid backends: {', '.join(BACKENDS)}")
        if self.episode.feedback.uses_world_model and self.world_model is None:
            from planner.world_models import WORLD_MODELS

            raise UsageError(f"feedback {self.episode.feedback.value!r} needs --world-model (valid: {', '.join(sorted(WORLD_MODELS))}, "
                             "or a checkpoint folder)")  # fmt: skip
        if self.planner_options.wm_bar is not None and not self.episode.feedback.uses_world_model:
            raise UsageError("--wm-bar is the world model's verdict bar: give it with --feedback wm or env+wm")
        if self.planner_options.prune_failed and self.episode.replan_from is not ReplanFrom.RESET:
            raise UsageError("--prune-failed forbids prefixes that fail again from the task's start: give --replan-from reset")
        if self.planner_options.prune_failed and self.planner == "tree-planner":
            raise UsageError("--prune-failed is for planners that decode each plan; tree-planner backtracks its own action tree")
        _check_planner_options(self.planner_options)


def _check_planner_options(o: PlannerOptions) -> None:
    if o.max_iters < 1:
        raise UsageError(f"max_iters must be 1 or more, not {o.max_iters}")
    if o.history < 0:
        raise UsageError(f"history must be 0 or more, not {o.history}")
    if o.restarts < 0:
        raise UsageError(f"restarts must be 0 or more, not {o.restarts}")
    if o.checkpoint is not None and not Path(o.checkpoint).is_dir():
        raise UsageError(f"checkpoint {o.checkpoint} is not a folder; give the folder `embodied train` wrote")
    if o.model is not None and o.checkpoint is not None:
        raise UsageError("--model and --checkpoint both name the planner's model; give one")
    if o.lora is not None and o.model is None:
        raise UsageError("--lora is an adapter over a Hugging Face model: give --model too")
    for name, value, least in (
        ("few_shot", o.few_shot, 0),
        ("tree_samples", o.tree_samples, 1),
        ("retries", o.retries, 0),
        ("batch_size", o.batch_size, 1),
    ):
        if value < least:
            raise UsageError(f"{name} must be {least} or more, not {value}")
    if o.timeout_s <= 0:
        raise UsageError(f"timeout must be more than 0 seconds, not {o.timeout_s}")


def _check_plans(cfg: EvalConfig, split: list[TaskSpec], tasks: list[TaskSpec]) -> int:
    """A plans file is scored one-shot, on the split it was written for; how many of `tasks` it has no plan for."""
    from planner.plans_file import check_task_ids, read_plans

    if cfg.planner != "plans":
        raise UsageError(f"--plans scores a file of plans; it cannot be given with --planner {cfg.planner}")
    if cfg.episode.feedback.value != "none" or cfg.episode.max_corrections:
        raise UsageError("--plans scores one plan a task (no feedback, no corrections); closed loops go through "
                         "--planner package.module:Name or --planner openai-compatible")  # fmt: skip
    plans = read_plans(Path(cfg.planner_options.plans))
    check_task_ids(plans, {t.id for t in split}, cfg.split)
    return sum(t.id not in plans for t in tasks)


def select_tasks(cfg: EvalConfig, tasks: list[TaskSpec] | None = None) -> list[TaskSpec]:
    """The split's tasks in a seeded order, the first `episodes` of them."""
    tasks = sorted(split_tasks(cfg.split, cfg.dataset) if tasks is None else tasks, key=lambda t: t.id)
    order = np.random.default_rng(cfg.seed).permutation(len(tasks))
    chosen = [tasks[int(i)] for i in order]
    return chosen[: cfg.episodes] if cfg.episodes is not None else chosen


@dataclass(frozen=True)
class RunPlan:
    """A checked evaluation: the tasks to score, this run's identity and where its files go."""

    cfg: EvalConfig
    tasks: list[TaskSpec]
    identity: RunIdentity
    summary_path: Path
    log: EpisodeLog
    tasks_without_plan: int | None = None  # with a plans file: the tasks it has no plan for (each runs the empty plan)


def episode_log_path(out: Path) -> Path:
    out = Path(out)
    return out.with_suffix(".episodes.jsonl") if out.suffix == ".json" else out.with_name(out.name + ".episodes.jsonl")


def prepare(cfg: EvalConfig, out: Path) -> RunPlan:
    """Check everything that can be checked before an episode runs; `UsageError` names the problem."""
    from planner.registry import planner_checkpoint
    from planner.world_models import world_model_identity

    out = Path(out)
    _check_writable(out, "--json")
    if cfg.videos is not None and not cfg.episode.symbolic:
        _check_writable(Path(cfg.videos) / "probe.mp4", "--videos")
    checkpoint = planner_checkpoint(cfg.planner, cfg.planner_options)  # the planner loads (or is refused) before a split is built
    world_model = world_model_identity(cfg.world_model, cfg.planner_options)  # a bad name is refused even where it would go unused
    split = split_tasks(cfg.split, cfg.dataset)
    if not split:
        raise UsageError(f"split {cfg.split} has no tasks" + (f" in {cfg.dataset}" if cfg.dataset else ""))
    tasks = select_tasks(cfg, split)
    check_fresh(tasks)
    without_plan = _check_plans(cfg, split, tasks) if cfg.planner_options.plans is not None else None
    identity = RunIdentity(planner=cfg.planner, planner_checkpoint=checkpoint,
                           planner_options=_jsonable(cfg.planner_options), world_model=world_model if _world_model_name(cfg) else None,
                           episode=_jsonable(cfg.episode), split=cfg.split, dataset=dataset_fingerprint(split),
                           code=code_version())  # fmt: skip
    return RunPlan(cfg, tasks, identity, out, EpisodeLog(episode_log_path(out)), without_plan)


def _jsonable(config) -> dict:
    """A config dataclass as plain JSON (enums by value), as a stored identity reads back."""
    from embodied.manifest import to_jsonable

    return json.loads(json.dumps(to_jsonable(config)))


def _world_model_name(cfg: EvalConfig) -> str | None:
    """The world model this run's episodes use: none unless the feedback mode asks one."""
    return cfg.world_model if cfg.episode.feedback.uses_world_model else None


def _check_writable(path: Path, flag: str) -> None:
    if path.is_dir():
        raise UsageError(f"{flag} {path} is a directory; give a file path such as {path / 'summary.json'}")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise UsageError(f"{flag} {path}: cannot create its folder ({e.strerror})") from None
    if not os.access(path.parent, os.W_OK | os.X_OK) or (path.exists() and not os.access(path, os.W_OK)):
        raise UsageError(f"{flag} {path} cannot be written (permission denied)")


@dataclass(frozen=True)
class EpisodeJob:
    """One episode to run in a worker; plain data, so it pickles for processes and Ray."""

    task: dict  # `TaskSpec.to_json()`
    planner: str
    planner_options: PlannerOptions
    episode: EpisodeConfig
    world_model: str | None
    video: str | None


@cache
def _world_model(name: str, options: PlannerOptions):
    """One world model per worker process: a learned one loads its weights once, not per episode."""
    from planner.world_models import make_world_model

    return make_world_model(name, options)


def _episode_job(job: EpisodeJob) -> dict:
    from planner.registry import make_planner

    task = TaskSpec.from_json(job.task)
    try:
        world_model = _world_model(job.world_model, job.planner_options) if job.world_model else None
        planner = make_planner(job.planner, job.planner_options)
        return run_episode(task, planner, job.episode, Path(job.video) if job.video else None, world_model=world_model)
    except Exception as e:  # a bug in the harness: record it, keep the run going
        import traceback

        return error_record(task, EpisodeError.EXCEPTION, f"{type(e).__name__}: {e}", traceback.format_exc())


def error_record(task: TaskSpec, kind: EpisodeError, message: str, traceback: str = "") -> dict:
    return {"task_id": task.id, "split": task.split, "template": task.template, "error_kind": kind.value, "error": message,
            "traceback": traceback}  # fmt: skip


def load_records(path: Path) -> list[dict]:
    """The complete records of an episode log (a half-written last line is dropped)."""
    return EpisodeLog(Path(path)).read()


def reusable(plan: RunPlan, records: list[dict]) -> dict[str, dict]:
    """Finished episodes of this run, by task id; `RunConflict` when the log holds another run's."""
    ours = plan.identity.to_json()
    fingerprints = {t.id: task_fingerprint(t) for t in plan.tasks}
    done: dict[str, dict] = {}
    for r in records:
        if r.get("run") != ours:
            diff = plan.identity.differences(r.get("run") or {})
            raise RunConflict(f"{plan.log.path} holds episodes of another run ({'; '.join(diff[:4])}{'; ...' if len(diff) > 4 else ''}); "
                              "use --fresh to start over, or another --json path")  # fmt: skip
        if "error" not in r and r.get("task_fingerprint") == fingerprints.get(r["task_id"]):
            done[r["task_id"]] = r
    return done


def evaluate(cfg: EvalConfig, out: Path, progress: bool = True, fresh: bool = False) -> dict:
    """Run (or resume) the evaluation; write the summary, manifest and report; return the summary.

    `fresh` moves an existing episode log aside (`.prev`) instead of resuming from it."""
    plan = prepare(cfg, out)
    with plan.log.locked():
        if fresh:
            plan.log.move_aside()
        done = reusable(plan, plan.log.read())
        return _run(plan, done, progress)


def _run(plan: RunPlan, done: dict[str, dict], progress: bool) -> dict:
    from embodied.evaluation.report import write_report
    from embodied.manifest import manifest_beside, write_manifest

    cfg, ep_cfg = plan.cfg, plan.cfg.episode
    todo = [t for t in plan.tasks if t.id not in done]
    resumed = len(plan.tasks) - len(todo)
    jobs = [EpisodeJob(t.to_json(), cfg.planner, cfg.planner_options, ep_cfg, _world_model_name(cfg),
                       str(Path(cfg.videos) / f"{t.id}.mp4") if cfg.videos and not ep_cfg.symbolic else None) for t in todo]  # fmt: skip
    stamp = {"run": plan.identity.to_json()}
    t0, errors = time.perf_counter(), []
    bar = tqdm(total=len(plan.tasks), initial=resumed, desc=f"evaluate {cfg.planner}/{cfg.split}", unit="episode", disable=not progress)
    try:
        for outcome in run_jobs(_episode_job, jobs, cfg.workers, cfg.backend):
            task = todo[outcome.index]
            record = outcome.result or error_record(task, EpisodeError.WORKER_DIED, outcome.lost or "no result came back")
            record |= stamp | {"task_fingerprint": task_fingerprint(task), "scene_fingerprint": task.metadata.get("scene_fingerprint")}
            plan.log.append(record)
            if "error" in record:
                errors.append(record)
                tqdm.write(f"error in {task.id} ({record['error_kind']}): {record['error']}")
            else:
                done[task.id] = record
            bar.update(1)
    except KeyboardInterrupt:
        raise Interrupted(len(done)) from None
    finally:
        bar.close()
    records = [done[t.id] for t in plan.tasks if t.id in done]
    summary = summarize(records)
    summary.update({"planner": cfg.planner, "split": cfg.split, "mode": "symbolic" if ep_cfg.symbolic else "physical",
                    "feedback": ep_cfg.feedback.value, "replan_from": ep_cfg.replan_from.value, "max_corrections": ep_cfg.max_corrections,
                    "world_model": plan.identity.world_model, "planner_options": plan.identity.planner_options, "workers": cfg.workers,
                    "backend": cfg.backend, "run_wall_s": time.perf_counter() - t0, "resumed_episodes": resumed,
                    "run": plan.identity.to_json(), "errored_episodes": len(errors),
                    "errors": [{"task_id": e["task_id"], "kind": e["error_kind"], "error": e["error"]} for e in errors]})  # fmt: skip
    if plan.tasks_without_plan is not None:
        summary["tasks_without_plan"] = plan.tasks_without_plan
    plan.summary_path.write_text(json.dumps(summary, indent=2) + "\n")
    write_manifest(manifest_beside(plan.summary_path), "evaluate", cfg, cfg.seed)
    write_report(plan.summary_path.parent)
    return summary


def with_overrides(cfg: EvalConfig, **episode) -> EvalConfig:
    return replace(cfg, episode=replace(cfg.episode, **episode))
