"""Action preconditions read from the symbolic state, with VirtualHome's semantics and wording.

Each check returns None when the action may run, or the reason it may not (completing the
sentence "<action> failed: ..."), naming objects with `{0}` / `{1}` / `{node:ID}` placeholders.
The robot has one hand, so "hand full" means it already holds something.
"""

from __future__ import annotations

from collections.abc import Callable

from embodied.scene.spec import Relation
from embodied.state.symbolic import SymbolicState

Check = Callable[[SymbolicState, tuple[int, ...]], str | None]


def _props(s: SymbolicState, n: int) -> frozenset[str]:
    return s.nodes[n].properties


def close(s: SymbolicState, n: int) -> str | None:
    if s.nodes[n].kind == "room" or s.has(s.robot_id, Relation.CLOSE, n) or n in s.held():
        return None
    return f"the robot is not close to {{node:{n}}}"


def hand_free(s: SymbolicState) -> str | None:
    held = s.held()
    return f"the robot's hand is full (it holds {{node:{held[0]}}})" if held else None


def holding(s: SymbolicState, n: int) -> str | None:
    return None if n in s.held() else f"the robot is not holding {{node:{n}}}"


def not_in_closed_container(s: SymbolicState, n: int) -> str | None:
    for c in s.targets(n, Relation.INSIDE):
        if "CLOSED" in s.nodes[c].states:
            return f"{{node:{n}}} is inside {{node:{c}}}, which is closed"
    return None


def first(*reasons: str | None) -> str | None:
    return next((r for r in reasons if r), None)


def grab(s: SymbolicState, a: tuple[int, ...]) -> str | None:
    (o,) = a
    if "GRABBABLE" not in _props(s, o):
        return "{0} cannot be grabbed"
    if o in s.held():
        return "the robot already holds {0}"
    return first(hand_free(s), not_in_closed_container(s, o), close(s, o))


def put(relation: str) -> Check:
    def check(s: SymbolicState, a: tuple[int, ...]) -> str | None:
        o, target = a
        need = "SURFACES" if relation == Relation.ON else "CONTAINERS"
        if target == o:
            return "{0} cannot go " + ("on" if relation == Relation.ON else "in") + " itself"
        if need not in _props(s, target) and s.nodes[target].kind != "floor":
            return "{1} is not a " + ("surface" if relation == Relation.ON else "container")
        if relation == Relation.INSIDE and "CLOSED" in s.nodes[target].states:
            return "{1} is closed"
        return first(holding(s, o), close(s, target))

    return check


def putobjback(s: SymbolicState, a: tuple[int, ...]) -> str | None:
    return holding(s, a[0])


def drop(s: SymbolicState, a: tuple[int, ...]) -> str | None:
    return holding(s, a[0])


def open_(s: SymbolicState, a: tuple[int, ...]) -> str | None:
    (o,) = a
    st = s.nodes[o].states
    if "CAN_OPEN" not in _props(s, o):
        return "{0} cannot be opened"
    if "OPEN" in st:
        return "{0} is already open"
    if "ON" in st and "HAS_SWITCH" in _props(s, o):
        return "{0} is switched on"
    return first(hand_free(s), close(s, o))


def close_(s: SymbolicState, a: tuple[int, ...]) -> str | None:
    (o,) = a
    if "CAN_OPEN" not in _props(s, o):
        return "{0} cannot be closed"
    if "CLOSED" in s.nodes[o].states:
        return "{0} is already closed"
    return first(hand_free(s), close(s, o))


def switch(on: bool) -> Check:
    def check(s: SymbolicState, a: tuple[int, ...]) -> str | None:
        (o,) = a
        st = s.nodes[o].states
        if "HAS_SWITCH" not in _props(s, o):
            return "{0} has no switch"
        if on and "ON" in st:
            return "{0} is already on"
        if not on and "OFF" in st:
            return "{0} is already off"
        if on and "OPEN" in st:
            return "{0} is open"
        return first(hand_free(s), close(s, o))

    return check


def anything(s: SymbolicState, a: tuple[int, ...]) -> str | None:
    return None


def reachable(s: SymbolicState, a: tuple[int, ...]) -> str | None:
    return close(s, a[0])


def free_and_close(s: SymbolicState, a: tuple[int, ...]) -> str | None:
    o = a[0]
    if s.nodes[o].kind == "prop" and "GRABBABLE" not in _props(s, o) and "MOVABLE" not in _props(s, o):
        return "{0} cannot be moved"
    return first(hand_free(s), close(s, o))


def wipe(s: SymbolicState, a: tuple[int, ...]) -> str | None:
    (o,) = a
    if not s.held():
        return "the robot is not holding anything to wipe with"
    if "SURFACES" not in _props(s, o):
        return "{0} is not a surface"
    return close(s, o)


def needs(prop: str, what: str, held: bool = False) -> Check:
    """The object has property `prop`; held (or merely close, when `held` is False)."""

    def check(s: SymbolicState, a: tuple[int, ...]) -> str | None:
        o = a[0]
        if prop not in _props(s, o):
            return f"{{0}} is not {what}"
        return holding(s, o) if held else close(s, o)

    return check


def held_or_close(prop: str | None, what: str) -> Check:
    def check(s: SymbolicState, a: tuple[int, ...]) -> str | None:
        o = a[0]
        if prop is not None and prop not in _props(s, o):
            return f"{{0}} is not {what}"
        return None if o in s.held() else close(s, o)

    return check


def pour(s: SymbolicState, a: tuple[int, ...]) -> str | None:
    o, target = a
    if not ({"POURABLE", "DRINKABLE"} & _props(s, o)):
        return "{0} cannot be poured"
    if not ({"RECIPIENT", "CONTAINERS"} & _props(s, target)):
        return "{1} cannot hold anything poured into it"
    return first(holding(s, o), close(s, target))


def sit(s: SymbolicState, a: tuple[int, ...]) -> str | None:
    if "SITTABLE" not in _props(s, a[0]):
        return "{0} is not something to sit on"
    if {"SITTING", "LYING"} & s.nodes[s.robot_id].states:
        return "the robot is already sitting or lying"
    return close(s, a[0])


def lie(s: SymbolicState, a: tuple[int, ...]) -> str | None:
    if "LIEABLE" not in _props(s, a[0]):
        return "{0} is not something to lie on"
    if "LYING" in s.nodes[s.robot_id].states:
        return "the robot is already lying"
    return close(s, a[0])


def standup(s: SymbolicState, a: tuple[int, ...]) -> str | None:
    return None if {"SITTING", "LYING"} & s.nodes[s.robot_id].states else "the robot is not sitting or lying"


def sleep(s: SymbolicState, a: tuple[int, ...]) -> str | None:
    return None if "LYING" in s.nodes[s.robot_id].states else "the robot is not lying down"


def wakeup(s: SymbolicState, a: tuple[int, ...]) -> str | None:
    return None if "SLEEPING" in s.nodes[s.robot_id].states else "the robot is not asleep"


def greet(s: SymbolicState, a: tuple[int, ...]) -> str | None:
    return None if "PERSON" in _props(s, a[0]) else "{0} is not a person"


def clothes(on: bool) -> Check:
    def check(s: SymbolicState, a: tuple[int, ...]) -> str | None:
        if "CLOTHES" not in _props(s, a[0]):
            return "{0} is not clothing"
        return holding(s, a[0]) if on else None

    return check
