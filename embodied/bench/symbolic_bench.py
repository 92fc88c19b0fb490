"""`embodied bench symbolic`: how fast the symbolic executor runs expert plans, and how fast the
dataset's expert plans are found by the classical planner.

Every task of the chosen splits is planned (pyperplan over the PDDL export) and its plan executed
step by step in the symbolic executor from the task's initial state; per-step times and per-task
planning times are reported as mean / median / p95, with the fraction of plans that replay.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from embodied.bench.results import write_bench
from embodied.execution.symbolic import SymbolicExecutor
from embodied.script.actions import to_action
from embodied.script.parser import parse_line
from embodied.state.declared import declared_state
from embodied.tasks.dataset import DatasetConfig, iter_tasks
from embodied.tasks.pddl import expert_plan
from embodied.tasks.spec import TaskSpec, task_scene


@dataclass(frozen=True)
class SymbolicBenchConfig:
    splits: tuple[str, ...] = ("novel_scene", "both_novel")
    dataset: DatasetConfig = DatasetConfig()

    @classmethod
    def quick(cls) -> SymbolicBenchConfig:
        return cls(splits=("novel_scene",), dataset=DatasetConfig.small())


def _stats(xs: list[float]) -> dict[str, float]:
    a = np.asarray(xs, float)
    return {"mean": float(a.mean()), "median": float(np.median(a)), "p95": float(np.percentile(a, 95)), "max": float(a.max())}


def run_symbolic_bench(cfg: SymbolicBenchConfig) -> dict:
    tasks = [t for t in iter_tasks(cfg.dataset, cfg.splits) if isinstance(t, TaskSpec)]
    step_s, plan_s, replayed = [], [], 0
    for task in tqdm(tasks, desc="bench symbolic", unit="task"):
        start = declared_state(task_scene(task))
        t0 = time.perf_counter()
        expert_plan(start, task.goal, tuple(task.metadata.get("tools", ())))
        plan_s.append(time.perf_counter() - t0)
        ex = SymbolicExecutor(start)
        ok = True
        for line in task.expert_plan:
            action = to_action(parse_line(line))
            t0 = time.perf_counter()
            ok &= ex.execute(action).success
            step_s.append(time.perf_counter() - t0)
        replayed += ok and all(g.holds(ex.state) for g in task.goal)
    return {
        "tasks": len(tasks),
        "steps": len(step_s),
        "step_ms": {k: 1000 * v for k, v in _stats(step_s).items()},
        "plan_search_ms": {k: 1000 * v for k, v in _stats(plan_s).items()},
        "plans_replayed": replayed / len(tasks) if tasks else 0.0,
    }


def main(quick: bool, out: Path, workers: int | None = None) -> dict:
    """The bench's entry point (`embodied.bench.BENCHES`); it runs in this process, so `workers` is unused."""
    cfg = SymbolicBenchConfig.quick() if quick else SymbolicBenchConfig()
    result = run_symbolic_bench(cfg)
    return write_bench(out, "symbolic", cfg, None, result)
