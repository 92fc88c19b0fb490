"""`embodied bench peer`: the symbolic executor against VirtualHome's own evolving-graph executor.

For every task of the held-out splits, the expert plan and seeded corruptions of it (a step
dropped, two steps swapped, an object replaced; `embodied.tasks.corrupt`) run from the task's initial state
in both executors (`peer_compare`). Reported: agreement on expert-plan steps and goals, agreement
on the first failing step of corrupted plans, and every class of disagreement (`peer_classes`)
with its count, reason and examples. A few of VirtualHome's own programs also run on one of its
TestScenes, which our executor reads with `SymbolicState.from_graph` (`peer_programs`).
Needs `virtualhome==2.3.0` (`pip install --no-deps virtualhome==2.3.0`) and the VirtualHome data.
"""

from __future__ import annotations

import zlib
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from tqdm import tqdm

from embodied.bench.peer_classes import Disagreement
from embodied.bench.peer_compare import Comparison, compare_plan
from embodied.bench.peer_programs import grounded_programs, scene_graph, scene_state
from embodied.bench.peer_report import print_table
from embodied.bench.results import write_bench
from embodied.errors import UsageError
from embodied.execution.virtualhome_peer import load_evolving_graph, resources_dir
from embodied.state.declared import declared_state
from embodied.state.symbolic import SymbolicState
from embodied.tasks.corrupt import DEFAULT_CORRUPTIONS, Corruption, corrupt
from embodied.tasks.dataset import SPLITS, DatasetConfig, iter_tasks, split_plan
from embodied.tasks.spec import TaskSpec, task_scene

HELD_OUT = ("novel_scene", "novel_task", "both_novel")


@dataclass(frozen=True)
class PeerBenchConfig:
    """Which tasks, how many corrupted copies of each expert plan, and which VirtualHome programs."""

    splits: tuple[str, ...] = HELD_OUT
    dataset: DatasetConfig = DatasetConfig()
    corruptions: tuple[Corruption, ...] = DEFAULT_CORRUPTIONS
    per_corruption: int = 2  # corrupted copies of each expert plan per corruption kind
    seed: int = 0
    examples: int = 3  # examples kept per disagreement class
    programs: int = 100  # VirtualHome programs tried on its TestScene (0: none)
    program_scene: int = 1

    def __post_init__(self) -> None:
        unknown = [s for s in self.splits if s not in SPLITS]
        if unknown:
            raise UsageError(f"unknown split(s) {', '.join(unknown)}; valid splits: {', '.join(SPLITS)}")
        if self.per_corruption < 0 or self.programs < 0:
            raise UsageError(f"per_corruption and programs must be 0 or more, not {self.per_corruption} and {self.programs}")

    @classmethod
    def quick(cls) -> PeerBenchConfig:
        """The small dataset (3 houses), one corruption of each kind, 20 programs."""
        return cls(dataset=DatasetConfig.small(), per_corruption=1, programs=20)


@dataclass
class Tally:
    """Counts of one group of plans (expert, one corruption kind, programs)."""

    plans: int = 0
    steps: int = 0
    steps_agree: int = 0
    first_failure_agree: int = 0
    goals: int = 0  # plans both ran to the end, so their goals compare
    goals_agree: int = 0

    def add(self, c: Comparison) -> None:
        both, agree = c.steps
        self.plans += 1
        self.steps += both
        self.steps_agree += agree
        self.first_failure_agree += c.first_failure_agrees
        if c.goals_agree is not None:
            self.goals += 1
            self.goals_agree += c.goals_agree

    def figures(self) -> dict:
        """The counts and their ratios (None where nothing was compared)."""
        ratio = lambda a, b: a / b if b else None  # noqa: E731
        return {
            **self.__dict__,
            "step_agreement": ratio(self.steps_agree, self.steps),
            "first_failure_agreement": ratio(self.first_failure_agree, self.plans),
            "goal_agreement": ratio(self.goals_agree, self.goals),
        }

    def __iadd__(self, other: Tally) -> Tally:
        for key, value in other.__dict__.items():
            setattr(self, key, getattr(self, key) + value)
        return self


@dataclass
class PeerResults:
    groups: dict[str, Tally] = field(default_factory=dict)
    classes: dict[str, Counter] = field(default_factory=dict)  # class name -> group -> count
    cases: dict[str, list[dict]] = field(default_factory=dict)

    def add(self, group: str, c: Comparison, where: str, keep: int) -> None:
        self.groups.setdefault(group, Tally()).add(c)
        if c.disagreement is None:
            return
        name = c.disagreement.name
        self.classes.setdefault(name, Counter())[group] += 1
        if len(self.cases.setdefault(name, [])) < keep:
            self.cases[name].append({"group": group, "where": where, **c.example()})


def _tasks(cfg: PeerBenchConfig) -> list[TaskSpec]:
    plan = split_plan(cfg.dataset)
    total = sum(len(plan[s][0]) * len(plan[s][1]) * cfg.dataset.tasks_per_pair for s in cfg.splits)
    drafts = tqdm(iter_tasks(cfg.dataset, cfg.splits), total=total, desc="tasks", unit="draft")
    return [t for t in drafts if isinstance(t, TaskSpec)]


def run_task(cfg: PeerBenchConfig, task: TaskSpec, start: SymbolicState, results: PeerResults) -> None:
    """The expert plan of `task` and its seeded corruptions, from `start` (its initial state)."""
    results.add("expert", compare_plan(start, task.expert_plan, task.goal), task.id, cfg.examples)
    for k, kind in enumerate(cfg.corruptions):
        for j in range(cfg.per_corruption):
            rng = np.random.default_rng([cfg.seed, zlib.crc32(task.id.encode()), k, j])
            lines = corrupt(task.expert_plan, kind, start, rng)
            results.add(kind.value, compare_plan(start, lines, task.goal), task.id, cfg.examples)


def run_tasks(cfg: PeerBenchConfig, tasks: list[TaskSpec], results: PeerResults) -> None:
    for task in tqdm(tasks, desc="bench peer", unit="task"):
        run_task(cfg, task, declared_state(task_scene(task)), results)


def run_programs(cfg: PeerBenchConfig, results: PeerResults) -> int:
    """VirtualHome's programs on its TestScene; returns how many bound to the scene."""
    if cfg.programs <= 0:
        return 0
    graph = scene_graph(cfg.program_scene)
    state = scene_state(graph)
    programs = grounded_programs(graph, cfg.programs)
    for p in tqdm(programs, desc="programs", unit="program"):
        results.add("programs", compare_plan(state, p.lines, (), peer_state=graph), p.id, cfg.examples)
    return len(programs)


def summary(cfg: PeerBenchConfig, results: PeerResults, tasks: int, programs: int) -> dict:
    """The bench's JSON: figures per plan group, all corrupted plans together, and every
    disagreement class (count per group, reason; examples under `cases`)."""
    classes = {
        name: {"count": sum(by.values()), "by_group": dict(sorted(by.items())), "reason": Disagreement[name].reason}
        for name, by in sorted(results.classes.items(), key=lambda kv: (-sum(kv[1].values()), kv[0]))
    }  # fmt: skip
    corrupted = Tally()
    for kind in cfg.corruptions:
        corrupted += results.groups.get(kind.value, Tally())
    return {
        "tasks": tasks, "splits": list(cfg.splits), "programs_bound": programs, "program_scene": cfg.program_scene,
        "expert": results.groups.get("expert", Tally()).figures(), "corrupted": corrupted.figures(),
        "groups": {g: t.figures() for g, t in results.groups.items()}, "disagreements": classes, "cases": results.cases,
    }  # fmt: skip


def run_peer_bench(cfg: PeerBenchConfig) -> dict:
    load_evolving_graph()  # fail at once, with the install command, when VirtualHome is missing
    resources_dir()
    results = PeerResults()
    tasks = _tasks(cfg)
    run_tasks(cfg, tasks, results)
    programs = run_programs(cfg, results)
    return summary(cfg, results, len(tasks), programs)


def main(quick: bool, out: Path, workers: int | None = None) -> dict:
    """The bench's entry point (`embodied.bench.BENCHES`); it runs in this process, so `workers` is unused."""
    cfg = PeerBenchConfig.quick() if quick else PeerBenchConfig()
    result = run_peer_bench(cfg)
    write_bench(out, "peer", cfg, cfg.seed, result)
    print_table(result)
    return result
