"""Whether re-plans answer the feedback: the `repairs` metric.

A re-plan after an environment failure *repairs* it when it does not fail there again: run by the
symbolic executor from where it will start, it does not stop at the same line with the same
sentence. It may remove or rewrite that line, or prepare it anew (grab first what the line needs
held, open what it needs open), anywhere before it. A re-plan that changes only what comes after,
or something unrelated before, fails the same way again: that is feedback left unread. One that
stops earlier (re-planned from the task's start: at a step before the failing step's position),
at another line, counts as a repair: it answered the sentence, and what it broke is new
feedback. `Repair` names the three cases, and the summary says how many repairs stopped earlier.

Judged on failures the symbolic executor reproduces: every failure of a symbolic episode; of a
physical one, those whose plan the executor also stops at that step (a grasp that slipped in
physics is not one, and is left out: retrying the same line may be the right answer to it). Only
the first planner call after the failure is judged (with `env+wm` a world-model re-plan may follow
it, but that one answers the world model's sentence). Failures that end the episode (the action
budget, a physics blow-up) have no re-plan.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from enum import StrEnum

from embodied.execution.outcome import fails_at_step, plan_outcome
from embodied.state.goals import GoalCondition
from embodied.state.symbolic import SymbolicState


class Repair(StrEnum):
    """What a re-plan did with the step failure before it."""

    REPEATED = "repeated"  # it stops again at the same line with the same sentence: the feedback left unread
    STOPS_EARLIER = "stops_earlier"  # it stops at another line before the failing step's position
    GOES_ON = "goes_on"  # it reaches the failing step's position and does not stop there the same way: it runs on, or fails another way

    @property
    def repairs(self) -> bool:
        return self is not Repair.REPEATED


def judge_repair(goal: Iterable[GoalCondition], failed_start: SymbolicState, failed: Sequence[str], failing_index: int,
                 replan_start: SymbolicState, replan: Sequence[str], from_same_start: bool) -> Repair | None:  # fmt: skip
    """What `replan` (run from `replan_start`) did with the step at `failing_index` of `failed` (run
    from `failed_start`); None when the symbolic executor does not stop `failed` there.
    `from_same_start`: the re-plan runs from where `failed` began (re-planning from the task's
    start), so its step indices and the failing step's are counted from the same place; otherwise it
    starts where the failure left the world, at the failing step's position, and cannot stop earlier."""
    goal = tuple(goal)
    before = plan_outcome(failed_start, goal, failed)
    if before.step != failing_index or not fails_at_step(before.kind):
        return None
    after = plan_outcome(replan_start, goal, replan)
    if after.step is None or not fails_at_step(after.kind):
        return Repair.GOES_ON
    if replan[after.step] == failed[failing_index] and after.sentence == before.sentence:
        return Repair.REPEATED
    return Repair.STOPS_EARLIER if from_same_start and after.step < failing_index else Repair.GOES_ON


def repair_rate(records: list[dict]) -> dict:
    """`repairs`: the share of judged re-plans after an environment failure that do not fail there
    again (None when none was judged), their count, the share that changed the plan at all, and of
    the repairs the share that stop earlier at another line (`Repair.STOPS_EARLIER`)."""
    judged = [(rnd["repairs"], rnd["plan"] != prev["plan"], rnd.get("repair")) for r in records for prev, rnd in _replans(r)
              if rnd.get("repairs") is not None]  # fmt: skip
    n, repaired = len(judged), sum(ok for ok, _, _ in judged)
    earlier = sum(kind == Repair.STOPS_EARLIER.value for _, _, kind in judged)
    typed = all(kind is not None for _, _, kind in judged)  # episode logs from before `Repair` have no kind
    return {"repairs": repaired / n if n else None, "replans_after_env_failure": n,
            "replans_changed": sum(changed for _, changed, _ in judged) / n if n else None,
            "repairs_stopping_earlier": earlier / repaired if repaired and typed else None}  # fmt: skip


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
