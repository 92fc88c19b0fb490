"""Spec -> symbols: the symbolic state a scene spec declares, before any physics runs.

Comparing it with the physics readout after settling (`symbolic.agreement`) checks that the
builder, the physics and the readout agree with what the generator or importer intended.
"""

from __future__ import annotations

from embodied.scene.catalog import DOOR_CLASS, fixture_class, prop_class
from embodied.scene.spec import SceneSpec
from embodied.state.symbolic import Edge, NodeState, SymbolicState


def _with_defaults(states: set[str], properties: frozenset[str]) -> frozenset[str]:
    """Fill unspecified physical states with their defaults (CLOSED, OFF)."""
    out = set(states)
    if "CAN_OPEN" in properties and not out & {"OPEN", "CLOSED"}:
        out.add("CLOSED")
    if "HAS_SWITCH" in properties and not out & {"ON", "OFF"}:
        out.add("OFF")
    return frozenset(out)


def declared_state(scene: SceneSpec) -> SymbolicState:
    """Nodes, states and ON / INSIDE edges exactly as the spec declares them."""
    nodes: dict[int, NodeState] = {}
    edges: set[Edge] = set()
    r = scene.robot
    nodes[r.id] = NodeState(r.id, "character", "Characters", frozenset(), kind="robot")
    edges.add(Edge(r.id, "INSIDE", r.room_id))
    for room in scene.rooms:
        nodes[room.id] = NodeState(room.id, room.class_name, "Rooms", frozenset(), kind="room")
        nodes[room.floor_id] = NodeState(room.floor_id, "floor", "Floor", frozenset({"SURFACES"}), kind="floor")
    for d in scene.doorways:
        if d.door_id is None:
            continue
        nodes[d.door_id] = NodeState(
            d.door_id, "door", DOOR_CLASS.category, DOOR_CLASS.properties, _with_defaults(d.door_states, DOOR_CLASS.properties), kind="door"
        )
        edges |= {Edge(d.door_id, "INSIDE", rid) for rid in d.rooms}
    for fx in scene.fixtures:
        cls = fixture_class(fx.class_name)
        props = frozenset(fx.properties) if fx.properties is not None else cls.properties
        nodes[fx.id] = NodeState(fx.id, fx.class_name, cls.category, props, _with_defaults(fx.states, props), kind="fixture")
        edges.add(Edge(fx.id, "INSIDE", fx.room_id))
        if fx.mounted_on is not None:
            edges.add(Edge(fx.id, "ON", fx.mounted_on))
    for p in scene.props:
        cls = prop_class(p.class_name)
        props = frozenset(p.properties) if p.properties is not None else cls.properties
        nodes[p.id] = NodeState(p.id, p.class_name, cls.category, props, frozenset(p.states), kind="prop")
        edges.add(Edge(p.id, p.relation, p.host_id))
        edges.add(Edge(p.id, "INSIDE", p.room_id))
    return SymbolicState(nodes, frozenset(edges), r.id)
