"""`SymbolicExecutor`: runs actions on a `SymbolicState` with VirtualHome semantics, in microseconds.

It shares everything that decides *whether* an action may run with the physical executor: the
argument checks (`skills.arguments`), the preconditions (`skills.preconditions`) and the
non-physical effects (`VerbSpec.effect` in `skills.verbs`). Only the effects that physics produces (moving,
grasping, placing, opening, switching) are written here, as graph edits:

- WALK / RUN / FIND x: the robot is in x's room and CLOSE to x, to what x stands on or is in, and
  to what stands on or is in x (a room: CLOSE to nothing). A node in no room cannot be walked to.
- GRAB x: x leaves its ON / INSIDE host and the robot HOLDS it. PUTBACK / PUTIN x y: the reverse,
  onto / into y; PUTOBJBACK x: back where it was grabbed from; DROP / RELEASE x: onto the floor of
  the robot's room (where the physics readout finds it), or just into the room when it has no floor.
- OPEN / CLOSE, SWITCHON / SWITCHOFF flip OPEN <-> CLOSED and ON <-> OFF.
- TURNTO, LOOKAT, POINTAT, TOUCH, PUSH, PULL change no predicate.

Results are the same `SkillResult`s with the same feedback sentences, with zero sim time.
"""

from __future__ import annotations

import time
from collections.abc import Callable

from embodied.scene.spec import PLACEMENTS, Relation
from embodied.state.symbolic import Edge, NodeState, SymbolicState, neighbourhood
from skills.actions import Action
from skills.arguments import check_arguments
from skills.results import FailureKind, SkillFailure, SkillResult
from skills.verbalize import failure_sentence, success_sentence
from skills.verbs import VERBS as SKILLS

PLACED = PLACEMENTS


class SymbolicExecutor:
    """Holds the current symbolic state; `execute` applies one action and returns its result."""

    def __init__(self, state: SymbolicState):
        self.state = state
        self.origin: dict[int, tuple[str, int]] = {}  # prop -> (relation, host) it was grabbed from

    def class_names(self) -> dict[int, str]:
        return {n: s.class_name for n, s in self.state.nodes.items()}

    def execute(self, action: Action) -> SkillResult:
        t0 = time.perf_counter()
        names = self.class_names()
        spec = SKILLS.get(action.verb.upper())
        try:
            check_arguments(action, names)
            assert spec is not None
            action = Action(spec.verb, action.args, action.names)
            reason = spec.precondition(self.state, action.args)
            if reason:
                raise SkillFailure(FailureKind.PRECONDITION, "precondition", reason)
            edges, states = set(self.state.edges), {n: set(s.states) for n, s in self.state.nodes.items()}
            EFFECTS.get(spec.verb, _no_effect)(self, action.args, edges, states)
            if spec.effect is not None:
                node = spec.effect.target(self.state.robot_id, action.args)
                states[node].difference_update(spec.effect.remove)
                states[node].update(spec.effect.add)
            self.state = _rebuild(self.state, edges, states)
            kind, phase, message = FailureKind.NONE, "done", success_sentence(action, names)
        except SkillFailure as f:
            kind, phase, message = f.kind, f.phase, failure_sentence(action, f.reason, names)
        return SkillResult(action=action, success=kind is FailureKind.NONE, kind=kind, phase=phase, message=message,
                           symbolic=bool(spec and spec.symbolic), wall_seconds=time.perf_counter() - t0)  # fmt: skip


Effect = Callable[[SymbolicExecutor, tuple[int, ...], set[Edge], dict[int, set[str]]], None]


def _rebuild(old: SymbolicState, edges: set[Edge], states: dict[int, set[str]]) -> SymbolicState:
    nodes = {
        n: (s if states[n] == s.states else NodeState(s.id, s.class_name, s.category, s.properties, frozenset(states[n]), s.kind))
        for n, s in old.nodes.items()
    }
    return SymbolicState(nodes, frozenset(edges), old.robot_id)


def _no_effect(ex: SymbolicExecutor, args: tuple[int, ...], edges: set[Edge], states: dict[int, set[str]]) -> None:
    return None


def _room_of(ex: SymbolicExecutor, node: int) -> int | None:
    s = ex.state
    if s.nodes[node].kind == "room":
        return node
    if node in s.held():
        return s.room_of(s.robot_id)
    return s.room_of(node)


def _set_room(edges: set[Edge], state: SymbolicState, node: int, room: int | None) -> None:
    for e in [e for e in edges if e.src == node and e.relation == Relation.INSIDE and state.nodes[e.dst].kind == "room"]:
        edges.discard(e)
    if room is not None:
        edges.add(Edge(node, Relation.INSIDE, room))


def _walk(ex: SymbolicExecutor, args: tuple[int, ...], edges: set[Edge], states: dict[int, set[str]]) -> None:
    s, robot, target = ex.state, ex.state.robot_id, args[0]
    room = _room_of(ex, target)
    if room is None:  # walking there would leave the robot in no room (VirtualHome refuses it too)
        raise SkillFailure(FailureKind.PRECONDITION, "precondition", "{0} is in no room")
    for e in [e for e in edges if e.src == robot and e.relation == Relation.CLOSE]:
        edges.discard(e)
    _set_room(edges, s, robot, room)
    if s.nodes[target].kind != "room":
        edges |= {Edge(robot, Relation.CLOSE, n) for n in neighbourhood(s, target) if n != robot}
    for held in s.held():  # the held object travels with the robot
        _set_room(edges, s, held, room)


def _lift(ex: SymbolicExecutor, obj: int, edges: set[Edge]) -> None:
    s = ex.state
    for e in [e for e in edges if e.src == obj and e.relation in PLACED and s.nodes[e.dst].kind != "room"]:
        edges.discard(e)
        ex.origin.setdefault(obj, (e.relation, e.dst))


def _grab(ex: SymbolicExecutor, args: tuple[int, ...], edges: set[Edge], states: dict[int, set[str]]) -> None:
    (obj,) = args
    ex.origin.pop(obj, None)
    _lift(ex, obj, edges)
    edges.add(Edge(ex.state.robot_id, Relation.HOLDS, obj))
    edges.add(Edge(ex.state.robot_id, Relation.CLOSE, obj))


def _release(ex: SymbolicExecutor, obj: int, relation: str, host: int | None, edges: set[Edge]) -> None:
    """`obj` leaves the hand and goes `relation` `host`; with no host (a room without a floor
    node) it only lies in the robot's room, as VirtualHome's DROP leaves it."""
    s = ex.state
    edges.discard(Edge(s.robot_id, Relation.HOLDS, obj))
    edges.add(Edge(s.robot_id, Relation.CLOSE, obj))  # it was just put down within reach
    if host is None or s.nodes[host].kind == "floor":
        _set_room(edges, s, obj, s.room_of(s.robot_id))
    else:
        _set_room(edges, s, obj, _room_of(ex, host))
    if host is not None:
        edges.add(Edge(obj, relation, host))


def _put(relation: str) -> Effect:
    def effect(ex: SymbolicExecutor, args: tuple[int, ...], edges: set[Edge], states: dict[int, set[str]]) -> None:
        _release(ex, args[0], relation, args[1], edges)
        ex.origin.pop(args[0], None)

    return effect


def _put_back(ex: SymbolicExecutor, args: tuple[int, ...], edges: set[Edge], states: dict[int, set[str]]) -> None:
    obj = args[0]
    relation, host = ex.origin.pop(obj, (Relation.ON, _floor(ex)))
    _release(ex, obj, relation, host, edges)


def _floor(ex: SymbolicExecutor) -> int | None:
    """The floor of the robot's room (the lowest id when a VirtualHome room has several), or None:
    never another room's floor, which is where the physics readout would not find the object."""
    s = ex.state
    room = s.room_of(s.robot_id)
    return min(
        (n.id for n in s.nodes.values() if n.kind == "floor" and room is not None and s.has(n.id, Relation.INSIDE, room)), default=None
    )


def _drop(ex: SymbolicExecutor, args: tuple[int, ...], edges: set[Edge], states: dict[int, set[str]]) -> None:
    _release(ex, args[0], Relation.ON, _floor(ex), edges)
    ex.origin.pop(args[0], None)


def _flip(add: str, remove: str) -> Effect:
    def effect(ex: SymbolicExecutor, args: tuple[int, ...], edges: set[Edge], states: dict[int, set[str]]) -> None:
        states[args[0]].discard(remove)
        states[args[0]].add(add)

    return effect


EFFECTS: dict[str, Effect] = {
    "WALK": _walk, "RUN": _walk, "FIND": _walk,
    "GRAB": _grab, "PUTBACK": _put(Relation.ON), "PUTIN": _put(Relation.INSIDE), "PUTOBJBACK": _put_back, "DROP": _drop, "RELEASE": _drop,
    "OPEN": _flip("OPEN", "CLOSED"), "CLOSE": _flip("CLOSED", "OPEN"),
    "SWITCHON": _flip("ON", "OFF"), "SWITCHOFF": _flip("OFF", "ON"),
}  # fmt: skip
