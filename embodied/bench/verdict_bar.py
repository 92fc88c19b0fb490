"""What a lower bar on a step world model's `ok` would trade: plans that run rejected against
plans that fail passed.

A step world model fails a plan at the first step whose likeliest verdict is not `ok`
(`LearnedWorldModel.outcome`). Failing it instead at the first step whose p(`ok`) is under a bar
(`LearnedWorldModel.ok_probabilities`) rejects fewer plans as the bar falls. For each bar this
scores the question "does the plan fail at a step?" over rows holding the plan's true outcome kind
and the lowest p(`ok`) over its steps. A bar could only be chosen on the training houses'
validation plans (`validation_rows`), never on the held-out ones the bench reports.
"""

from __future__ import annotations

import numpy as np
from tqdm import tqdm

from embodied.state.symbolic import SymbolicState
from embodied.tasks.corrupt import DEFAULT_CORRUPTIONS, corrupt
from planner.outcomes import GOAL_UNMET, SUCCESS

VERDICT_BARS = (0.5, 0.2, 0.05, 0.01)  # p(ok) under which a step fails; 0.5 is about the model's own rule


def fails_at_step(kind: str) -> bool:
    """Whether an outcome kind is a failure at a step (not success, not an unmet goal)."""
    return kind not in (SUCCESS, GOAL_UNMET)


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
            "step_failure_accuracy": float(np.mean(rejected == truth)) if rows else None,
            "running_plans_rejected": int(np.sum(rejected & ~truth)),
            "failing_plans_passed": int(np.sum(~rejected & truth)),
        }
    return out


def lowest_ok(model, e, plan: tuple[str, ...] | list[str]) -> float:
    """The lowest p(ok) over `plan`'s steps as `model` reads it from `e`'s start (1.0 for no step)."""
    return min(model.ok_probabilities(e.title, e.description, e.graph, list(plan)), default=1.0)


def validation_rows(model, tasks: int | None, corruptions: int, seed: int) -> list[dict]:
    """The training houses' validation plans (expert plans and seeded corruptions, `tasks` of them
    taken at even strides, so across templates), each with its true kind and lowest p(ok)."""
    from planner.equilibria import symbolic_outcome
    from planner.train_data import TrainingData

    examples = TrainingData(state_variants=0).examples("validation")
    if tasks is not None and tasks < len(examples):
        examples = examples[:: len(examples) // tasks][:tasks]
    rng, rows = np.random.default_rng(seed), []
    for e in tqdm(examples, desc="world model on validation", unit="task"):
        start = SymbolicState.from_graph(e.graph)
        plans = [e.target] + [corrupt(e.target, DEFAULT_CORRUPTIONS[k % len(DEFAULT_CORRUPTIONS)], start, rng) for k in range(corruptions)]
        for plan in plans:
            kind, _ = symbolic_outcome(e, plan)
            rows.append({"task_id": e.task_id, "kind": kind, "min_p_ok": lowest_ok(model, e, plan)})
    return rows
