"""Evaluate a planner on a split: episodes in parallel, appended to JSONL as they finish (so an
interrupted run resumes where it stopped), then a summary JSON and a Markdown report with plots.

    embodied evaluate --planner oracle --split novel_scene --episodes 20 --workers 2 --json runs/eval/oracle.json

Files next to `--json OUT`: `OUT` (summary: sr, gcr, exec, episodes, wall_s_per_episode, ...),
`OUT.episodes.jsonl` (one record per episode), `OUT.manifest.json` (config, versions, machine),
and `report.md` with its PNG plots in the same folder, covering every summary in that folder
(so evaluating each split into one folder gives one report across splits).
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from tqdm import tqdm

from embodied.episodes.metrics import summarize
from embodied.episodes.runner import EpisodeConfig, run_episode
from embodied.evaluation.parallel import run_jobs
from embodied.tasks.dataset import SPLITS, DatasetConfig, iter_tasks, load_split
from embodied.tasks.spec import TaskSpec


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

    def __post_init__(self) -> None:
        if self.split not in SPLITS:
            raise ValueError(f"unknown split {self.split!r}; valid splits: {', '.join(SPLITS)}")


def split_tasks(split: str, dataset: str | None = None) -> list[TaskSpec]:
    if dataset is not None:
        path = Path(dataset) / f"{split}.jsonl"
        if not path.exists():
            raise FileNotFoundError(f"{path} does not exist; build it with `embodied dataset build --out {dataset}`")
        return load_split(path)
    return [t for t in iter_tasks(DatasetConfig(), (split,)) if isinstance(t, TaskSpec)]


def select_tasks(cfg: EvalConfig) -> list[TaskSpec]:
    """The split's tasks in a seeded order, the first `episodes` of them."""
    tasks = sorted(split_tasks(cfg.split, cfg.dataset), key=lambda t: t.id)
    order = np.random.default_rng(cfg.seed).permutation(len(tasks))
    chosen = [tasks[int(i)] for i in order]
    return chosen[: cfg.episodes] if cfg.episodes is not None else chosen


def _episode_job(job: tuple[dict, str, EpisodeConfig, str | None]) -> dict:
    from planner.registry import make_planner

    task_json, planner, ep_cfg, video = job
    task = TaskSpec.from_json(task_json)
    try:
        return run_episode(task, make_planner(planner), ep_cfg, Path(video) if video else None)
    except Exception as e:  # a bug in the harness: record it, keep the run going
        import traceback

        return {"task_id": task.id, "split": task.split, "template": task.template, "planner": planner, "error": f"{type(e).__name__}: {e}",
                "traceback": traceback.format_exc()}  # fmt: skip


def load_records(path: Path) -> list[dict]:
    if not path.exists():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def evaluate(cfg: EvalConfig, out: Path, progress: bool = True) -> dict:
    """Run (or resume) the evaluation; write the summary, manifest and report; return the summary."""
    from embodied.evaluation.report import write_report
    from embodied.manifest import write_manifest

    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    log = out.with_name(out.name + ".episodes.jsonl") if out.suffix != ".json" else out.with_suffix(".episodes.jsonl")
    tasks = select_tasks(cfg)
    done = {r["task_id"]: r for r in load_records(log) if "error" not in r}
    todo = [t for t in tasks if t.id not in done]
    ep_cfg = cfg.episode
    jobs = [(t.to_json(), cfg.planner, ep_cfg, str(Path(cfg.videos) / f"{t.id}.mp4") if cfg.videos and not ep_cfg.symbolic else None)
            for t in todo]  # fmt: skip
    t0 = time.perf_counter()
    errors = []
    with log.open("a") as f, tqdm(total=len(tasks), initial=len(tasks) - len(todo), desc=f"evaluate {cfg.planner}/{cfg.split}",
                                  unit="episode", disable=not progress) as bar:  # fmt: skip
        for record in run_jobs(_episode_job, jobs, cfg.workers, cfg.backend):
            if "error" in record:
                errors.append(record)
            else:
                done[record["task_id"]] = record
                f.write(json.dumps(record) + "\n")
                f.flush()
            bar.update(1)
    records = [done[t.id] for t in tasks if t.id in done]
    summary = summarize(records)
    summary.update({"planner": cfg.planner, "split": cfg.split, "mode": "symbolic" if ep_cfg.symbolic else "physical",
                    "feedback": ep_cfg.feedback, "max_corrections": ep_cfg.max_corrections, "workers": cfg.workers,
                    "backend": cfg.backend, "run_wall_s": time.perf_counter() - t0, "resumed_episodes": len(tasks) - len(todo),
                    "errors": [{"task_id": e["task_id"], "error": e["error"]} for e in errors]})  # fmt: skip
    out.write_text(json.dumps(summary, indent=2) + "\n")
    write_manifest(out.with_name(out.stem + ".manifest.json"), "evaluate", cfg, cfg.seed)
    write_report(out.parent)
    return summary


def with_overrides(cfg: EvalConfig, **episode) -> EvalConfig:
    return replace(cfg, episode=replace(cfg.episode, **episode))
