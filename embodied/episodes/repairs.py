"""Whether re-plans answer the feedback: the `repairs` metric.

A re-plan after an environment failure *repairs* it when it gets past the failing step: run by the
symbolic executor from where it will start, it does not fail again at the same line with the same
sentence. It may remove or rewrite that line, or prepare it anew (grab first what the line needs
held, open what it needs open), anywhere before it. A re-plan that changes only what comes after,
or something unrelated before, fails the same way again: that is feedback left unread.

Judged on failures the symbolic executor reproduces: every failure of a symbolic episode; of a
physical one, those whose plan the executor also stops at that step (a grasp that slipped in
physics is not one, and is left out: retrying the same line may be the right answer to it). Only
the first planner call after the failure is judged (with `env+wm` a world-model re-plan may follow
it, but that one answers the world model's sentence). Failures that end the episode (the action
budget, a physics blow-up) have no re-plan.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

from embodied.execution.outcome import fails_at_step, plan_outcome
from embodied.state.goals import GoalCondition
from embodied.state.symbolic import SymbolicState


def repairs_failure(goal: Iterable[GoalCondition], failed_start: SymbolicState, failed: Sequence[str], failing_index: int,
                    replan_start: SymbolicState, replan: Sequence[str]) -> bool | None:  # fmt: skip
    """Whether `replan` (run from `replan_start`) gets past the step at `failing_index` of `failed`
    (run from `failed_start`); None when the symbolic executor does not stop `failed` there."""
    goal = tuple(goal)
    before = plan_outcome(failed_start, goal, failed)
    if before.step != failing_index or not fails_at_step(before.kind):
        return None
    after = plan_outcome(replan_start, goal, replan)
    again = after.step is not None and fails_at_step(after.kind) and replan[after.step] == failed[failing_index]
    return not (again and after.sentence == before.sentence)


def repair_rate(records: list[dict]) -> dict:
    """`repairs`: the share of judged re-plans after an environment failure that get past it (None
    when none was judged), their count, and the share that changed the plan at all."""
    judged = [(rnd["repairs"], rnd["plan"] != prev["plan"]) for r in records for prev, rnd in _replans(r) if rnd.get("repairs") is not None]
    n = len(judged)
    return {"repairs": sum(ok for ok, _ in judged) / n if n else None, "replans_after_env_failure": n,
            "replans_changed": sum(changed for _, changed in judged) / n if n else None}  # fmt: skip


def _replans(record: dict) -> list[tuple[dict, dict]]:
    """(failed executed round, the first planner call of the next round) pairs of an episode record."""
    rounds = record["rounds"]
    pairs = []
    for i, rnd in enumerate(rounds):
        if rnd.get("executed") and rnd.get("failure") is not None:
            nxt = next((r for r in rounds[i + 1 :] if r.get("round") == rnd.get("round", -2) + 1), None)
            if nxt is not None:
                pairs.append((rnd, nxt))
    return pairs
