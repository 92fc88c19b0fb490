"""Symbolic state: agreement metric, graph export and text description on hand-built states."""

import pytest

from embodied.state.symbolic import Edge, NodeState, SymbolicState, agreement, disagreements


def _state(edges, states=None):
    states = states or {}
    nodes = {
        1: NodeState(1, "character", "Characters", frozenset(), kind="robot"),
        2: NodeState(2, "kitchen", "Rooms", frozenset(), kind="room"),
        3: NodeState(3, "fridge", "Appliances", frozenset({"CAN_OPEN"}), frozenset(states.get(3, ())), kind="fixture"),
        4: NodeState(4, "apple", "Food", frozenset({"GRABBABLE"}), kind="prop"),
    }
    return SymbolicState(nodes, frozenset(Edge(*e) for e in edges), 1)


def test_agreement_on_hand_built_cases():
    a = _state([(4, "INSIDE", 3), (4, "INSIDE", 2), (1, "INSIDE", 2)], {3: {"CLOSED"}})
    assert agreement(a, a) == 1.0
    b = _state([(4, "ON", 3), (4, "INSIDE", 2), (1, "INSIDE", 2)], {3: {"CLOSED"}})
    # facts: a = {INSIDE 4 3, INSIDE 4 2, INSIDE 1 2, STATE 3 CLOSED}; b swaps one -> 3 shared of 5
    assert agreement(a, b) == pytest.approx(3 / 5)
    assert disagreements(a, b) == {"missing": [("INSIDE", 4, 3)], "extra": [("ON", 4, 3)]}
    empty = _state([])
    assert agreement(empty, empty) == 1.0


def test_close_is_not_compared_by_default():
    a = _state([(1, "CLOSE", 4)])
    assert agreement(a, _state([])) == 1.0


def test_graph_and_text():
    s = _state([(3, "INSIDE", 2), (4, "INSIDE", 3), (4, "INSIDE", 2), (1, "INSIDE", 2), (1, "HOLDS", 4)], {3: {"OPEN"}})
    g = s.to_graph()
    assert {"from_id": 4, "to_id": 3, "relation_type": "INSIDE"} in g["edges"]
    assert next(n for n in g["nodes"] if n["id"] == 3)["states"] == ["OPEN"]
    text = s.describe()
    assert "<kitchen> (2)" in text and "<fridge> (3) [OPEN]" in text and "holds <apple> (4)" in text
    assert s.held() == [4] and s.room_of(4) == 2


# ---- VirtualHome graphs (issue #15) ----------------------------------------------------------------
def _vh_style_graph() -> dict:
    """A graph as VirtualHome writes it: no kinds, two hands, CLOSE between any two objects."""
    nodes = [(11, "kitchen", "Rooms", []), (12, "floor", "Floor", ["SURFACES"]), (13, "character", "Characters", []),
             (14, "door", "Doors", ["CAN_OPEN"]), (15, "fridge", "Appliances", ["CAN_OPEN", "CONTAINERS"]),
             (16, "apple", "Food", ["GRABBABLE", "EATABLE"])]  # fmt: skip
    edges = [(12, "INSIDE", 11), (13, "INSIDE", 11), (14, "INSIDE", 11), (15, "INSIDE", 11), (16, "INSIDE", 11),
             (13, "HOLDS_LH", 16), (13, "CLOSE", 15), (15, "CLOSE", 16), (13, "FACING", 15)]  # fmt: skip
    return {"nodes": [{"id": i, "class_name": c, "category": k, "properties": p, "states": []} for i, c, k, p in nodes],
            "edges": [{"from_id": a, "relation_type": r, "to_id": b} for a, r, b in edges]}  # fmt: skip


def test_from_graph_infers_kinds_hands_and_the_robot_of_a_virtualhome_graph():
    s = SymbolicState.from_graph(_vh_style_graph())
    kind = {n.class_name: n.kind for n in s.nodes.values()}
    assert kind == {"kitchen": "room", "floor": "floor", "character": "robot", "door": "door", "fridge": "fixture", "apple": "prop"}
    assert s.nodes[s.robot_id].class_name == "character"
    apple = next(n for n, x in s.nodes.items() if x.class_name == "apple")
    assert s.held() == [apple] and s.room_of(s.robot_id) == next(n for n, x in s.nodes.items() if x.kind == "room")
    assert all(e.src == s.robot_id for e in s.edges if e.relation == "CLOSE")  # CLOSE is the robot's here


def test_our_own_graphs_round_trip():
    s = _state([(3, "INSIDE", 2), (4, "INSIDE", 3), (1, "INSIDE", 2), (1, "HOLDS", 4), (1, "CLOSE", 3)], {3: {"OPEN"}})
    back = SymbolicState.from_graph(s.to_graph())
    assert back.edges == s.edges and back.nodes == s.nodes and back.robot_id == s.robot_id


def test_a_virtualhome_testscene_runs_in_the_symbolic_executor(virtualhome_data):
    """TestScene1 read with from_graph: rooms are rooms, so WALK to one puts the robot in it, and
    a DROP lands ON a floor of the robot's room."""
    from embodied.bench.peer_programs import scene_graph
    from embodied.execution.symbolic import SymbolicExecutor
    from skills.actions import Action

    s = SymbolicState.from_graph(scene_graph(1, virtualhome_data))
    rooms = {x.class_name: n for n, x in s.nodes.items() if x.kind == "room"}
    assert set(rooms) == {"bathroom", "bedroom", "kitchen", "livingroom"} and s.nodes[s.robot_id].class_name == "character"
    assert {x.kind for x in s.nodes.values() if x.class_name == "floor"} == {"floor"}
    ex = SymbolicExecutor(s)
    assert ex.execute(Action("WALK", (rooms["kitchen"],))).success and ex.state.room_of(ex.state.robot_id) == rooms["kitchen"]
    prop = min(n for n, x in s.nodes.items() if x.kind == "prop" and s.room_of(n) == rooms["kitchen"] and s.targets(n, "ON"))
    for a in [Action("WALK", (prop,)), Action("GRAB", (prop,)), Action("DROP", (prop,))]:
        r = ex.execute(a)
        assert r.success, r.message
    (floor,) = ex.state.targets(prop, "ON")
    assert ex.state.nodes[floor].kind == "floor" and ex.state.room_of(floor) == rooms["kitchen"] == ex.state.room_of(prop)


def test_an_appliance_on_a_fixture_is_described_once_under_its_host():
    from embodied.scene.generator import generate_house
    from embodied.state.declared import declared_state

    state = declared_state(generate_house(0))
    text = state.describe()
    mounted = [
        n for n, s in state.nodes.items() if s.kind == "fixture" and any(state.nodes[h].kind == "fixture" for h in state.targets(n, "ON"))
    ]
    assert mounted  # house 0 has appliances on counters and cabinets
    for n in mounted:
        assert sum(f"{state.nodes[n].label()}" in line.split(" ON ")[0] for line in text.splitlines()) == 1, n
