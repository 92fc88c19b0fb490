"""One plan through both executors, ours and VirtualHome's, from the same state; what differs.

Each executor runs the lines until its first failure. They are compared per step (success or
failure, on the steps both ran), on the first failing step, on the goal conditions and on the
final ON / INSIDE / HOLDS / state facts (rooms left out: VirtualHome files a carried object under
the room it was grabbed in, not the one the character walked to). The first disagreement gets a
`Disagreement` class.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from embodied.bench.peer_classes import Disagreement, classify_final, classify_step
from embodied.execution.symbolic import SymbolicExecutor
from embodied.execution.virtualhome_peer import VirtualHomePeer
from embodied.script.actions import to_action
from embodied.script.parser import ScriptLine, parse_line
from embodied.state.goals import GoalCondition
from embodied.state.symbolic import SymbolicState, fact_key
from skills.actions import Action


@dataclass(frozen=True)
class Run:
    """One executor's run: success of each step it ran (it stops after the first failure)."""

    success: tuple[bool, ...]
    messages: tuple[str, ...]
    raised: bool = False  # the last step raised instead of failing (VirtualHome only)

    @property
    def first_failure(self) -> int | None:
        """Index of the first failing step, or None when every step succeeded."""
        return next((i for i, ok in enumerate(self.success) if not ok), None)


def run_ours(state: SymbolicState, lines: tuple[str, ...]) -> tuple[Run, SymbolicState]:
    ex = SymbolicExecutor(state)
    success, messages = [], []
    for text in lines:
        parsed = parse_line(text)
        action = to_action(parsed) if isinstance(parsed, ScriptLine) else parsed
        if isinstance(action, Action):
            r = ex.execute(action)
            ok, message = r.success, r.message
        else:  # a line that does not parse fails as a step, as in the episode runner
            ok, message = False, action.message
        success.append(ok)
        messages.append(message)
        if not ok:
            break
    return Run(tuple(success), tuple(messages)), ex.state


def run_peer(state: SymbolicState | dict, lines: tuple[str, ...], resources: Path | None = None) -> tuple[Run, SymbolicState]:
    peer = VirtualHomePeer(state, resources)
    success, messages, raised = [], [], False
    for text in lines:
        step = peer.execute(text)
        success.append(step.success)
        messages.append(step.message)
        raised = step.raised
        if not step.success:
            break
    return Run(tuple(success), tuple(messages), raised), peer.state()


def placement_facts(state: SymbolicState) -> set[tuple]:
    """ON / INSIDE / HOLDS / state facts without those that name a room."""
    return {f for f in state.facts() if f[0] == "STATE" or state.nodes[f[2]].kind != "room" and state.nodes[f[1]].kind != "room"}


@dataclass(frozen=True)
class Comparison:
    lines: tuple[str, ...]
    ours: Run
    peer: Run
    goals_ours: tuple[bool, ...] | None  # per goal condition, when the plan ran to its end there
    goals_peer: tuple[bool, ...] | None
    ours_only: tuple[tuple, ...]  # final facts only ours has (both ran to the end)
    peer_only: tuple[tuple, ...]
    disagreement: Disagreement | None
    step: int | None  # the step the disagreement is on (None: none, or the final state)

    @property
    def steps(self) -> tuple[int, int]:
        """(steps both ran, steps on which they agree)."""
        both = min(len(self.ours.success), len(self.peer.success))
        return both, sum(a == b for a, b in zip(self.ours.success[:both], self.peer.success[:both], strict=True))

    @property
    def first_failure_agrees(self) -> bool:
        return self.ours.first_failure == self.peer.first_failure

    @property
    def goals_agree(self) -> bool | None:
        return None if self.goals_ours is None or self.goals_peer is None else self.goals_ours == self.goals_peer

    def example(self) -> dict:
        """A JSON-ready record for the report: the plan, where it split, both messages."""
        k = self.step
        return {
            "lines": list(self.lines), "step": k, "line": self.lines[k] if k is not None else None,
            "ours": _said(self.ours, k), "virtualhome": _said(self.peer, k),
            "ours_only": [list(f) for f in self.ours_only], "virtualhome_only": [list(f) for f in self.peer_only],
        }  # fmt: skip


def _said(run: Run, k: int | None) -> str | None:
    """What an executor said at step `k` ("succeeded" where VirtualHome says nothing)."""
    if k is None or k >= len(run.messages):
        return None
    return run.messages[k] or ("succeeded" if run.success[k] else "failed, without a message")


def compare_plan(
    state: SymbolicState,
    lines: tuple[str, ...],
    goal: tuple[GoalCondition, ...] = (),
    peer_state: dict | None = None,
    resources: Path | None = None,
) -> Comparison:
    """Run `lines` from `state` in both executors and compare them. `peer_state` gives VirtualHome
    its own graph instead of `state` converted (a TestScene that `state` was read from)."""
    ours, ours_end = run_ours(state, lines)
    peer, peer_end = run_peer(state if peer_state is None else peer_state, lines, resources)
    complete = len(lines)
    goals_ours = tuple(g.holds(ours_end) for g in goal) if ours.first_failure is None and len(ours.success) == complete else None
    goals_peer = tuple(g.holds(peer_end) for g in goal) if peer.first_failure is None and len(peer.success) == complete else None
    ours_only, peer_only, disagreement, step = (), (), None, None
    if ours.first_failure != peer.first_failure:
        step = min(i for i in (ours.first_failure, peer.first_failure) if i is not None)
        parsed = parse_line(lines[step])
        verb = parsed.verb if isinstance(parsed, ScriptLine) else ""
        ours_failed = ours.first_failure == step
        disagreement = classify_step(verb, ours_failed, ours.messages[step], peer.messages[step], peer.raised and not ours_failed)
    elif goals_ours is not None and goals_peer is not None:
        a, b = placement_facts(ours_end), placement_facts(peer_end)
        ours_only, peer_only = tuple(sorted(a - b, key=fact_key)), tuple(sorted(b - a, key=fact_key))
        if ours_only or peer_only or goals_ours != goals_peer:
            floors = {n for n, s in ours_end.nodes.items() if s.kind == "floor"}
            disagreement = classify_final(set(ours_only), set(peer_only), floors, ours_end.robot_id)
    return Comparison(lines, ours, peer, goals_ours, goals_peer, ours_only, peer_only, disagreement, step)
