"""The symbolic executor: the canonical case of every verb succeeds as it does in physics, its
effects match VirtualHome's, and failures give the same sentences as the physical executor."""

import pytest

from embodied.execution.symbolic import SymbolicExecutor, neighbourhood
from embodied.scene.generator import generate_house
from embodied.state.declared import declared_state
from embodied.state.symbolic import SymbolicState
from skills.actions import Action
from skills.results import FailureKind
from skills.verbs import VERBS
from tests.support.kitchen import CANONICAL, IDS, MOTION_CHECKED, ROBOT, SPEC


class _View:
    """Looks like a World to the canonical checks (they only call .state())."""

    def __init__(self, ex):
        self.ex = ex

    def state(self):
        return self.ex.state


def _fresh() -> SymbolicExecutor:
    return SymbolicExecutor(declared_state(SPEC))


@pytest.mark.parametrize("verb", sorted(v for v in VERBS if CANONICAL.get(v)))
def test_canonical_case_succeeds_symbolically(verb):
    setup, action, check = CANONICAL[verb]
    ex = _fresh()
    for a in setup:
        assert ex.execute(a).success
    before = ex.state.facts()
    r = ex.execute(action)
    assert r.success, r.message
    if verb in MOTION_CHECKED:  # checked in physics by what the motion did; in symbols no fact changes
        assert ex.state.facts() == before
    else:
        assert check(_View(ex), None)
    assert r.sim_seconds == 0.0 and r.symbolic == VERBS[verb].symbolic


def test_grab_put_cycle_edits_the_graph():
    ex = _fresh()
    cup, table, cabinet = IDS["cup"], IDS["table"], IDS["cabinet"]
    assert ex.state.has(cup, "ON", table)
    ex.execute(Action("WALK", (cup,)))
    assert ex.state.has(ROBOT, "CLOSE", cup) and ex.state.has(ROBOT, "CLOSE", table)  # the host is close too
    ex.execute(Action("GRAB", (cup,)))
    assert ex.state.held() == [cup] and not ex.state.has(cup, "ON", table)
    ex.execute(Action("WALK", (cabinet,)))
    assert ex.execute(Action("PUTIN", (cup, cabinet))).success
    assert ex.state.has(cup, "INSIDE", cabinet) and not ex.state.held()
    ex.execute(Action("GRAB", (cup,)))
    assert ex.execute(Action("PUTOBJBACK", (cup,))).success
    assert ex.state.has(cup, "INSIDE", cabinet)


def test_closed_container_blocks_its_contents():
    ex = _fresh()
    milk, fridge = IDS["milk"], IDS["fridge"]
    ex.execute(Action("WALK", (fridge,)))
    assert milk in neighbourhood(ex.state, fridge)
    r = ex.execute(Action("GRAB", (milk,)))
    assert r.kind is FailureKind.PRECONDITION and "closed" in r.message
    assert ex.execute(Action("OPEN", (fridge,))).success
    assert ex.execute(Action("GRAB", (milk,))).success
    r = ex.execute(Action("CLOSE", (fridge,)))
    assert r.kind is FailureKind.PRECONDITION and "hand is full" in r.message


@pytest.mark.parametrize(
    "action, kind",
    [
        (Action("FLY", (3,)), FailureKind.INVALID_ARGUMENT),
        (Action("GRAB", (99999,)), FailureKind.INVALID_ARGUMENT),
        (Action("GRAB", (IDS["cup"],), ("fridge",)), FailureKind.INVALID_ARGUMENT),
        (Action("GRAB", (IDS["table"],)), FailureKind.PRECONDITION),
        (Action("PUTIN", (IDS["cup"], IDS["table"])), FailureKind.PRECONDITION),
        (Action("SWITCHON", (IDS["fridge"],)), FailureKind.PRECONDITION),
    ],
)
def test_failures_match_the_physical_executor(action, kind):
    from embodied.physics.world import World
    from skills.executor import SkillExecutor

    symbolic = _fresh().execute(action)
    physical = SkillExecutor(World.from_spec(SPEC)).execute(action)
    assert symbolic.kind is kind and physical.kind is kind
    assert symbolic.message == physical.message


def test_same_actions_same_state():
    actions = [Action("WALK", (IDS["cup"],)), Action("GRAB", (IDS["cup"],)), Action("WALK", (IDS["counter"],)),
               Action("PUTBACK", (IDS["cup"], IDS["counter"]))]  # fmt: skip
    a, b = _fresh(), _fresh()
    for act in actions:
        a.execute(act)
        b.execute(act)
    assert a.state.facts() == b.state.facts()


# ---- floors and rooms (issue #15) ----------------------------------------------------------------
def _holding_without_floors(obj: int) -> SymbolicExecutor:
    """SPEC's state with every floor node gone (as in a graph without floors) and `obj` in hand
    from the start, so PUTOBJBACK has no origin either."""
    graph = declared_state(SPEC).to_graph()
    floors = {n["id"] for n in graph["nodes"] if n["class_name"] == "floor"}
    graph["nodes"] = [n for n in graph["nodes"] if n["id"] not in floors]
    graph["edges"] = [e for e in graph["edges"] if not {e["from_id"], e["to_id"]} & floors and not
                      (e["from_id"] == obj and e["relation_type"] == "ON")]  # fmt: skip
    graph["edges"].append({"from_id": ROBOT, "to_id": obj, "relation_type": "HOLDS"})
    return SymbolicExecutor(SymbolicState.from_graph(graph))


@pytest.mark.parametrize("verb", ["DROP", "RELEASE", "PUTOBJBACK"])
def test_release_without_a_floor_leaves_the_object_in_the_room(verb):
    cup = IDS["cup"]
    ex = _holding_without_floors(cup)
    room = ex.state.room_of(ROBOT)
    r = ex.execute(Action(verb, (cup,)))
    assert r.success, r.message
    assert ex.state.held() == [] and ex.state.room_of(cup) == room
    assert ex.state.targets(cup, "ON") == [] and ex.state.targets(cup, "INSIDE") == [room]


def _reachable_prop(state, room: int) -> int | None:
    """A prop of `room` the robot can grab: GRABBABLE, on a surface, in no closed container."""
    for n, s in sorted(state.nodes.items()):
        if s.kind == "prop" and "GRABBABLE" in s.properties and state.room_of(n) == room and state.targets(n, "ON"):
            return n
    return None


def test_drop_lands_on_the_floor_of_the_robots_room():
    """In every room of a generated house: the floor the spec gives that room (the one the physics
    readout reports a dropped prop ON), not the lowest-id floor of the house."""
    spec = generate_house(0)
    start = declared_state(spec)
    assert all(start.room_of(room.floor_id) == room.id for room in spec.rooms)
    tried = 0
    for room in spec.rooms:
        prop = _reachable_prop(start, room.id)
        if prop is None:
            continue
        ex = SymbolicExecutor(start)
        for a in [Action("WALK", (prop,)), Action("GRAB", (prop,)), Action("DROP", (prop,))]:
            assert ex.execute(a).success
        assert ex.state.targets(prop, "ON") == [room.floor_id] and ex.state.room_of(prop) == room.id
        tried += 1
    assert tried >= 2  # at least one room whose floor is not the house's first


def test_walk_to_a_floor_puts_the_robot_in_its_room():
    ex = _fresh()
    floor = next(n for n, s in ex.state.nodes.items() if s.class_name == "floor")
    r = ex.execute(Action("WALK", (floor,)))
    assert r.success, r.message
    assert ex.state.room_of(ROBOT) == IDS["room"] and ex.state.has(ROBOT, "CLOSE", floor)


def test_walk_to_a_node_in_no_room_fails_and_changes_nothing():
    graph = declared_state(SPEC).to_graph()
    floor = next(n["id"] for n in graph["nodes"] if n["class_name"] == "floor")
    graph["edges"] = [e for e in graph["edges"] if e["from_id"] != floor]
    ex = SymbolicExecutor(SymbolicState.from_graph(graph))
    before = ex.state
    r = ex.execute(Action("WALK", (floor,)))
    assert r.kind is FailureKind.PRECONDITION and "is in no room" in r.message
    assert ex.state.edges == before.edges and ex.state.room_of(ROBOT) == IDS["room"]
