"""Spec -> symbols: the symbolic state a scene spec declares, before any physics runs.

Comparing it with the physics readout after settling (`symbolic.agreement`) checks that the
builder, the physics and the readout agree with what the generator or importer intended.
"""

from __future__ import annotations

import math

from embodied.scene.catalog import DOOR_CLASS, fixture_class, prop_class
from embodied.scene.spec import Relation, SceneSpec
from embodied.state.symbolic import CLOSE_DISTANCE, Edge, NodeState, SymbolicState


def _with_defaults(states: set[str], properties: frozenset[str]) -> frozenset[str]:
    """Fill unspecified physical states with their defaults (CLOSED, OFF)."""
    out = set(states)
    if "CAN_OPEN" in properties and not out & {"OPEN", "CLOSED"}:
        out.add("CLOSED")
    if "HAS_SWITCH" in properties and not out & {"ON", "OFF"}:
        out.add("OFF")
    return frozenset(out)


def declared_state(scene: SceneSpec, close_distance: float | None = CLOSE_DISTANCE) -> SymbolicState:
    """Nodes, states and ON / INSIDE edges exactly as the spec declares them, plus CLOSE(robot, a)
    for every node whose declared box is within `close_distance` of the robot's start (the
    readout's rule; None leaves CLOSE out)."""
    nodes: dict[int, NodeState] = {}
    edges: set[Edge] = set()
    r = scene.robot
    nodes[r.id] = NodeState(r.id, "character", "Characters", frozenset(), kind="robot")
    edges.add(Edge(r.id, Relation.INSIDE, r.room_id))
    for room in scene.rooms:
        nodes[room.id] = NodeState(room.id, room.class_name, "Rooms", frozenset(), kind="room")
        nodes[room.floor_id] = NodeState(room.floor_id, "floor", "Floor", frozenset({"SURFACES"}), kind="floor")
        edges.add(Edge(room.floor_id, Relation.INSIDE, room.id))  # which floor is whose: DROP and WALK read it
    for d in scene.doorways:
        if d.door_id is None:
            continue
        nodes[d.door_id] = NodeState(
            d.door_id, "door", DOOR_CLASS.category, DOOR_CLASS.properties, _with_defaults(d.door_states, DOOR_CLASS.properties), kind="door"
        )
        edges |= {Edge(d.door_id, Relation.INSIDE, rid) for rid in d.rooms}
    for fx in scene.fixtures:
        cls = fixture_class(fx.class_name)
        props = frozenset(fx.properties) if fx.properties is not None else cls.properties
        nodes[fx.id] = NodeState(fx.id, fx.class_name, cls.category, props, _with_defaults(fx.states, props), kind="fixture")
        edges.add(Edge(fx.id, Relation.INSIDE, fx.room_id))
        if fx.mounted_on is not None:
            edges.add(Edge(fx.id, Relation.ON, fx.mounted_on))
    for p in scene.props:
        cls = prop_class(p.class_name)
        props = frozenset(p.properties) if p.properties is not None else cls.properties
        nodes[p.id] = NodeState(p.id, p.class_name, cls.category, props, frozenset(p.states), kind="prop")
        edges.add(Edge(p.id, p.relation, p.host_id))
        edges.add(Edge(p.id, Relation.INSIDE, p.room_id))
    if close_distance is not None:
        for node, box in bounding_boxes(scene).items():
            if nodes[node].kind == "room":
                continue
            (cx, cy, _), (sx, sy, _) = box["center"], box["size"]
            dx, dy = max(abs(r.x - cx) - sx / 2, 0.0), max(abs(r.y - cy) - sy / 2, 0.0)
            if math.hypot(dx, dy) <= close_distance:
                edges.add(Edge(r.id, Relation.CLOSE, node))
    return SymbolicState(nodes, frozenset(edges), r.id)


def bounding_boxes(scene: SceneSpec) -> dict[int, dict[str, list[float]]]:
    """Axis-aligned boxes {'center': [x, y, z], 'size': [sx, sy, sz]} (world, z up, metres) per node.

    Fixtures and props are given with their articulations closed; rooms span the wall height.
    """
    from embodied.scene.regions import fixture_footprint, fixture_size, fixture_world_z

    out: dict[int, dict[str, list[float]]] = {}
    height = max((w.height for w in scene.walls), default=2.4)
    for room in scene.rooms:
        r = room.rect
        out[room.id] = {"center": [*r.center, height / 2], "size": [r.width, r.depth, height]}
    for fx in scene.fixtures:
        x0, y0, x1, y1 = fixture_footprint(fx).bounds
        z0, h = fixture_world_z(scene, fx), fixture_size(fx)[2]
        out[fx.id] = {"center": [(x0 + x1) / 2, (y0 + y1) / 2, z0 + h / 2], "size": [x1 - x0, y1 - y0, h]}
    for p in scene.props:
        cls = prop_class(p.class_name)
        hx, hy = cls.half_xy
        c, s = abs(math.cos(p.yaw)), abs(math.sin(p.yaw))
        sx, sy = 2 * (c * hx + s * hy), 2 * (s * hx + c * hy)
        out[p.id] = {"center": [p.position[0], p.position[1], p.position[2] + cls.height / 2], "size": [sx, sy, cls.height]}
    return out


def scene_graph(scene: SceneSpec) -> dict:
    """The spec as a VirtualHome environment graph: nodes (with bounding boxes and prefab names)
    and the declared edges. Axes are the simulator's (z up); VirtualHome's own files use y up."""
    graph = declared_state(scene).to_graph()
    boxes = bounding_boxes(scene)
    prefabs = {f.id: f.prefab_name for f in scene.fixtures} | {p.id: p.prefab_name for p in scene.props}
    for node in graph["nodes"]:
        if node["id"] in boxes:
            node["bounding_box"] = boxes[node["id"]]
        if prefabs.get(node["id"]):
            node["prefab_name"] = prefabs[node["id"]]
    return graph
