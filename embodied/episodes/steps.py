"""One plan executed line by line on a backend, and the sentences the executor gives.

`execute_plan` parses each line (`embodied.script.actions.parse_action`), runs it and stops at the
first failure; a malformed line fails like an action does, with a sentence naming the line and
what is valid.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

from embodied.script.actions import parse_action
from embodied.script.parser import ParseIssue
from embodied.state.symbolic import SymbolicState, fact_key
from skills.actions import Action
from skills.results import FailureKind, SkillResult


class Backend(Protocol):
    kind: str

    def state(self) -> SymbolicState: ...

    def execute(self, action: Action, caption: str = "") -> SkillResult: ...


@dataclass
class StepRecord:
    round: int
    index: int
    line: str
    success: bool
    kind: str
    phase: str
    message: str
    verb: str = ""
    symbolic_verb: bool = False
    sim_steps: int = 0
    sim_seconds: float = 0.0
    wall_seconds: float = 0.0
    ik_seconds: float = 0.0
    changes: dict = field(default_factory=dict)  # facts added / removed by this step

    @classmethod
    def from_result(cls, rnd: int, i: int, line: str, r: SkillResult, changes: dict) -> StepRecord:
        return cls(rnd, i, line, r.success, r.kind.value, r.phase, r.message, r.action.verb, r.symbolic, r.sim_steps, r.sim_seconds,
                   r.wall_seconds, r.ik_seconds, changes)  # fmt: skip


@dataclass
class Execution:
    """What one plan did: its steps, the failing one (None: it ran to its end) and the state after."""

    steps: list[StepRecord]
    failure: StepRecord | None
    final: SymbolicState  # the state after the plan; before the blow-up if the physics blew up
    executed: int  # actions that reached the executor


def fact_changes(before, after) -> dict[str, list[list]]:
    """Facts a step added and removed, as sorted lists (JSON-ready)."""
    a, b = before.facts(), after.facts()
    return {"added": [list(f) for f in sorted(b - a, key=fact_key)], "removed": [list(f) for f in sorted(a - b, key=fact_key)]}


def budget_step(rnd: int, i: int, text: str, max_steps: int) -> StepRecord:
    return StepRecord(rnd, i, text, False, FailureKind.TIMEOUT.value, "episode", f"The episode's budget of {max_steps} actions is used up.")


def execute_plan(backend: Backend, lines: list[str], rnd: int, steps_left: int, max_steps: int, names: dict[int, str]) -> Execution:
    """Run `lines` in order until one fails or `steps_left` actions have run."""
    steps: list[StepRecord] = []
    executed = 0
    for i, text in enumerate(lines):
        if executed >= steps_left:
            steps.append(budget_step(rnd, i, text, max_steps))
            return Execution(steps, steps[-1], backend.state(), executed)
        action = parse_action(text)
        if isinstance(action, ParseIssue):
            steps.append(StepRecord(rnd, i, text, False, FailureKind.INVALID_ARGUMENT.value, "parse", action.message))
            if hasattr(backend, "note"):
                backend.note(text, action.message)
            return Execution(steps, steps[-1], backend.state(), executed)
        before = backend.state()
        result = backend.execute(action, caption=f"{rnd + 1}.{i + 1} {action.script(names)}")
        executed += 1
        blew_up = result.kind is FailureKind.PHYSICS_UNSTABLE  # the world after it is not the house: keep the state before
        steps.append(StepRecord.from_result(rnd, i, text, result, {} if blew_up else fact_changes(before, backend.state())))
        if not result.success:
            return Execution(steps, steps[-1], before if blew_up else backend.state(), executed)
    return Execution(steps, None, backend.state(), executed)
