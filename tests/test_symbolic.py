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
