"""Goal conditions: predicates over a `SymbolicState`, and the sentence an unmet goal earns.

- `GoalCondition("INSIDE", 12, 5)`: prop 12 is inside container 5;
- `GoalCondition("ON", 12, 7)`: prop 12 is on surface 7;
- `GoalCondition("STATE", 5, "CLOSED")`: node 5 is CLOSED (OPEN / CLOSED / ON / OFF / CLEAN / DIRTY);
- `GoalCondition("HOLDS", 1, 12)`: the robot (node 1) holds prop 12 (VirtualHome programs that end holding something).

They live with the state they judge, below tasks and execution, so that the symbolic executor's
verdict on a plan (`embodied.execution.outcome`) and a task's spec share one definition. A goal is
written to JSON as rows `[relation, node, target]` (`to_row` / `goal_from_rows`).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from embodied.scene.spec import Relation
from embodied.state.symbolic import NODE_STATES, SymbolicState

GOAL_RELATIONS = (Relation.ON, Relation.INSIDE, "STATE", Relation.HOLDS)  # STATE: the node is in a state


@dataclass(frozen=True)
class GoalCondition:
    relation: str  # ON, INSIDE, STATE or HOLDS
    node: int
    target: int | str  # a node id, or a state name for STATE

    def __post_init__(self) -> None:
        if self.relation not in GOAL_RELATIONS:
            raise ValueError(f"goal relation {self.relation!r} is not one of {GOAL_RELATIONS}")
        if self.relation == "STATE" and self.target not in NODE_STATES:
            raise ValueError(f"goal state {self.target!r} is not one of {NODE_STATES}")

    def holds(self, state: SymbolicState) -> bool:
        if self.relation == "STATE":
            return self.target in state.nodes[self.node].states
        return state.has(self.node, self.relation, int(self.target))

    def describe(self, class_names: dict[int, str]) -> str:
        """`<apple> (12) is INSIDE <fridge> (5)`, `<fridge> (5) is CLOSED` or `the robot holds <book> (12)`."""
        a = f"<{class_names.get(self.node, 'object')}> ({self.node})"
        if self.relation == "STATE":
            return f"{a} is {self.target}"
        if self.relation == Relation.HOLDS:
            return f"the robot holds <{class_names.get(int(self.target), 'object')}> ({self.target})"
        return f"{a} is {self.relation} <{class_names.get(int(self.target), 'object')}> ({self.target})"

    def to_row(self) -> list:
        """`[relation, node, target]`, as task JSON writes a goal."""
        return [self.relation, self.node, self.target]


def goal_from_rows(rows: Iterable[Sequence]) -> tuple[GoalCondition, ...]:
    """A goal from its rows `[relation, node, target]` (as `TaskSpec.to_json` writes them)."""
    return tuple(GoalCondition(r, int(n), t if r == "STATE" else int(t)) for r, n, t in rows)


def unmet_goal_sentence(unmet: Iterable[GoalCondition], names: dict[int, str]) -> str:
    """Feedback for a script that ran to the end without reaching the goal."""
    return "The script ran to the end, but the task is not done: " + "; ".join(f"{g.describe(names)} does not hold" for g in unmet) + "."
