"""What a lower bar on a step world model's `ok` would trade: plans that run rejected against
plans that fail passed.

A step world model fails a plan at the first step whose likeliest verdict is not `ok`
(`LearnedWorldModel.outcome`). Failing it instead at the first step whose p(`ok`) is under a bar
(`LearnedWorldModel.ok_probabilities`) rejects fewer plans as the bar falls. For each bar this
scores the question "does the plan fail at a step?" over rows holding the plan's true outcome kind
and the lowest p(`ok`) over its steps. A bar could only be chosen on the validation houses' plans
(`validation_rows`), never on the held-out ones the bench reports; they have the training
templates only, where the model seldom rejects a plan that runs.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from tqdm import tqdm

from embodied.errors import UsageError
from embodied.evaluation.evaluate import episode_log_path
from embodied.execution.outcome import fails_at_step
from embodied.manifest import manifest_beside
from embodied.state.symbolic import SymbolicState
from embodied.tasks.corrupt import DEFAULT_CORRUPTIONS, corrupt

if TYPE_CHECKING:
    from planner.lm.world_model import LearnedWorldModel
    from planner.training.examples import Example

# p(ok) under which a step fails; 0.5 is about the model's own rule, the bars above it reject more
VERDICT_BARS = (0.95, 0.9, 0.5, 0.2, 0.05, 0.01)


def bar_sweep(rows: list[dict], bars: tuple[float, ...] = VERDICT_BARS) -> dict[str, dict]:
    """For each bar: how often "fails at a step" is judged right, and the two kinds of error.
    `rows`: dicts with `kind` (the true outcome) and `min_p_ok` (the lowest p(ok) over the steps)."""
    truth = np.array([fails_at_step(r["kind"]) for r in rows], dtype=bool)
    lowest = np.array([r["min_p_ok"] for r in rows], dtype=float)
    out = {}
    for bar in bars:
        rejected = lowest < bar
        out[f"{bar:g}"] = {
            "plans": len(rows),
            "failing_plans": int(np.sum(truth)),  # plans that fail at a step
            "step_failure_accuracy": float(np.mean(rejected == truth)) if rows else None,
            "running_plans_rejected": int(np.sum(rejected & ~truth)),
            "failing_plans_passed": int(np.sum(~rejected & truth)),
        }
    return out


def judged_plans(e: Example, corruptions: int, rng: np.random.Generator) -> list[tuple[str, ...]]:
    """The plans the bench judges for a task: its expert plan, then `corruptions` seeded corruptions
    of it (the kinds of `DEFAULT_CORRUPTIONS` in turn)."""
    start, kinds = SymbolicState.from_graph(e.graph), DEFAULT_CORRUPTIONS
    return [e.target] + [corrupt(e.target, kinds[k % len(kinds)], start, rng) for k in range(corruptions)]


def lowest(p_ok: list[float]) -> float:
    """The lowest p(ok) over a plan's steps (1.0 for no step)."""
    return min(p_ok, default=1.0)


def lowest_ok(model: LearnedWorldModel, e: Example, plan: tuple[str, ...] | list[str]) -> float:
    """The lowest p(ok) over `plan`'s steps as `model` reads it from `e`'s start (1.0 for no step)."""
    return lowest(model.ok_probabilities(e.title, e.description, e.graph, list(plan)))


def evenly(items: list, count: int | None) -> list:
    """`count` of `items` at even spacing, first included (all of them for None or count >= len)."""
    if count is None or count >= len(items):
        return list(items)
    if count < 1:
        raise ValueError(f"a sample size is a positive count or None (all), not {count}")
    return [items[i * len(items) // count] for i in range(count)]


def validation_rows(model: LearnedWorldModel, tasks: int | None, corruptions: int, seed: int) -> list[dict]:
    """Plans of the validation houses (procedural houses kept out of training, training templates
    only; ids sort by house, then template): `tasks` of their tasks at even spacing, each task's
    `judged_plans`, with the true kind and lowest p(ok)."""
    from planner.training.procedural_tasks import TrainingData

    rng, rows = np.random.default_rng(seed), []
    for e in tqdm(evenly(TrainingData(state_variants=0).examples("validation"), tasks), desc="world model on validation", unit="task"):
        for plan in judged_plans(e, corruptions, rng):
            kind = e.outcome(plan).kind
            rows.append({"task_id": e.task_id, "kind": kind, "min_p_ok": lowest_ok(model, e, plan)})
    return rows


def run_rows(model: LearnedWorldModel, run: Path, examples: dict[str, Example] | None = None) -> list[dict]:
    """The distinct plans an evaluation asked its world model about (`embodied evaluate --json RUN
    --feedback wm|env+wm --replan-from reset`: every plan judged from the task's start), each
    judged by `model`, with the kind the symbolic executor gives it: the planner's own plans, which
    the expert plans and corruptions of `validation_rows` are not. `examples`: task id -> its
    example (default: the run's split, as it was evaluated)."""
    summary = json.loads(run.read_text()) if run.is_file() else None
    if summary is None or summary.get("replan_from") != "reset" or summary.get("feedback") not in ("wm", "env+wm"):
        raise UsageError(f"--run {run}: give the --json summary of an evaluation with --feedback wm or env+wm and --replan-from reset")
    episodes = [json.loads(line) for line in episode_log_path(run).read_text().splitlines()]
    examples = examples if examples is not None else _run_examples(run, summary["split"], {e["task_id"] for e in episodes})
    rows, seen = [], set()
    for episode in episodes:
        e = examples[episode["task_id"]]
        for plan in (tuple(r["plan"]) for r in episode["rounds"] if r.get("wm_asked")):
            if (e.task_id, plan) not in seen:
                seen.add((e.task_id, plan))
                rows.append({"task_id": e.task_id, "kind": e.outcome(plan).kind, "min_p_ok": lowest_ok(model, e, plan)})
    return rows


def _run_examples(run: Path, split: str, ids: set[str]) -> dict[str, Example]:
    """The examples of the tasks `ids` of `split`, read from the dataset the run was evaluated on (generated when none)."""
    from embodied.tasks.splits import split_tasks
    from planner.training.examples import example_of

    manifest = manifest_beside(run)
    dataset = json.loads(manifest.read_text())["config"].get("dataset") if manifest.is_file() else None
    return {t.id: example_of(t) for t in split_tasks(split, dataset) if t.id in ids}
