"""What the symbolic executor makes of a whole plan: the one way to ask it.

`plan_outcome(start, goal, plan)` runs script lines from a start state until one fails and judges
the end against the goal: the failing step's kind, sentence and index, the unmet-goal sentence, or
success. Every caller asks here: the symbolic world model, the labels of the learned world model's
examples, the training rounds' feedback, the oracle episodes' `symbolic_reference`. Torch- and
physics-free, so that the planner side and the benches can import it.

An outcome's kind is a `FailureKind` value for a failure at a step, or one of `PlanEnd`'s two
(`goal_unmet`, `success`) for a plan that ran to its end: one string field, since world models
write it as a word and JSON records carry it.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from enum import StrEnum

from embodied.execution.symbolic import SymbolicExecutor
from embodied.script.actions import parse_action
from embodied.script.parser import ParseIssue
from embodied.state.goals import GoalCondition, unmet_goal_sentence
from embodied.state.symbolic import SymbolicState
from skills.results import FailureKind


class PlanEnd(StrEnum):
    """The outcome kinds of a plan whose every step ran (beside the `FailureKind`s of a failing step)."""

    GOAL_UNMET = "goal_unmet"  # it ran to its end without reaching the goal
    SUCCESS = "success"


def fails_at_step(kind: str) -> bool:
    """Whether an outcome kind is a failure at a step (not success, not an unmet goal)."""
    return kind not in (PlanEnd.SUCCESS, PlanEnd.GOAL_UNMET)


@dataclass(frozen=True)
class Outcome:
    """What the symbolic executor makes of a plan run from a start state."""

    kind: str  # the failing step's FailureKind value, or a PlanEnd value
    sentence: str | None  # the executor's sentence (None on success)
    step: int | None  # index of the failing step (None when every step ran)


def plan_outcome(start: SymbolicState, goal: Iterable[GoalCondition], plan: Sequence[str]) -> Outcome:
    """Run `plan` (script lines) from `start` and judge it against `goal`: a line that does not
    parse fails as INVALID_ARGUMENT with the parser's sentence."""
    executor = SymbolicExecutor(start)
    for i, text in enumerate(plan):
        action = parse_action(text)
        if isinstance(action, ParseIssue):
            return Outcome(FailureKind.INVALID_ARGUMENT.value, action.message, i)
        result = executor.execute(action)
        if not result.success:
            return Outcome(result.kind.value, result.message, i)
    unmet = [g for g in goal if not g.holds(executor.state)]
    if unmet:
        return Outcome(PlanEnd.GOAL_UNMET, unmet_goal_sentence(unmet, executor.class_names()), None)
    return Outcome(PlanEnd.SUCCESS, None, None)
