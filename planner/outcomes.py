"""What the symbolic executor makes of a plan: the first failing step's kind and sentence, the
unmet-goal sentence, or success. One function (`plan_outcome`) for every caller: the symbolic
world model, the labels of the learned world model's examples, and the training rounds' feedback.
Torch-free, so that the world-model registry and the benches can import it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from embodied.episodes.steps import goal_from_rows, parse_action, unmet_goal_sentence
from embodied.execution.symbolic import SymbolicExecutor
from embodied.script.parser import ParseIssue
from embodied.state.symbolic import SymbolicState
from skills.results import FailureKind

GOAL_UNMET = "goal_unmet"  # the outcome kind of a plan that ran to its end without reaching the goal
SUCCESS = "success"


def fails_at_step(kind: str) -> bool:
    """Whether an outcome kind is a failure at a step (not success, not an unmet goal)."""
    return kind not in (SUCCESS, GOAL_UNMET)


@dataclass(frozen=True)
class Outcome:
    """What the symbolic executor makes of a plan run from a start graph."""

    kind: str  # the failing step's FailureKind value, `goal_unmet` or `success`
    sentence: str | None  # the executor's sentence (None on success)
    step: int | None  # index of the failing step (None when every step ran)


def plan_outcome(graph: dict, goal_rows: Sequence[Sequence], plan: Sequence[str]) -> Outcome:
    """Run `plan` (script lines) from the scene `graph` and judge it against the goal `goal_rows`
    ((relation, node, target) rows): a line that does not parse fails as INVALID_ARGUMENT with the
    parser's sentence."""
    executor = SymbolicExecutor(SymbolicState.from_graph(graph))
    for i, text in enumerate(plan):
        action = parse_action(text)
        if isinstance(action, ParseIssue):
            return Outcome(FailureKind.INVALID_ARGUMENT.value, action.message, i)
        result = executor.execute(action)
        if not result.success:
            return Outcome(result.kind.value, result.message, i)
    unmet = [g for g in goal_from_rows([list(g) for g in goal_rows]) if not g.holds(executor.state)]
    return Outcome(GOAL_UNMET, unmet_goal_sentence(unmet, executor.class_names()), None) if unmet else Outcome(SUCCESS, None, None)
