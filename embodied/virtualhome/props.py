"""VirtualHome props as catalog props resting ON or INSIDE the fixtures their edges name.

A prop keeps its class, its edge and, as far as the placement rules allow (reach from the front,
clearance between props), its position; its shape is the catalog's, which the gripper can hold.
A prop ON another prop goes where that one's host is. Deterministic: the fallback spot is drawn
from a generator seeded by the node id.
"""

from __future__ import annotations

import numpy as np

from embodied.scene.catalog import PROP_CLASSES, canonical_class, prop_class
from embodied.scene.placement import spot_near
from embodied.scene.regions import region_frame, region_names
from embodied.scene.spec import PlacementRelation, PropSpec, SceneSpec
from embodied.virtualhome.graph import VHGraph, VHNode
from embodied.virtualhome.left_out import LeftOut, Reason

PROP_STATES = ("OPEN", "CLOSED", "ON", "OFF")


def prop_class_of(node: VHNode) -> str | None:
    name = canonical_class(node.class_name)
    return name if name in PROP_CLASSES else None


def placements(
    graph: VHGraph, node: VHNode, centres: dict[int, tuple[float, float]], pieces: dict[int, list[int]]
) -> list[tuple[PlacementRelation, int]]:
    """(relation, fixture id) candidates for `node`, nearest first: a prop host stands for its own
    host, and a counter run split by a sink for its pieces (`pieces`); `centres` are the fixtures'."""
    fixture_ids = set(centres)
    out: list[tuple[PlacementRelation, int]] = []
    for relation in ("INSIDE", "ON"):
        for dst in graph.targets(node.id, relation):
            if prop_class_of(graph.nodes[dst]) is not None:  # on a plate: where the plate is
                out += [(r, h) for r in ("INSIDE", "ON") for h in graph.targets(dst, r)]
            else:
                out.append((relation, dst))
    near = sorted(((r, p) for r, h in out for p in pieces.get(h, [h])), key=lambda c: _distance(c[1], node, centres))
    return [c for c in dict.fromkeys(near) if c[1] in fixture_ids]


def _distance(fixture_id: int, node: VHNode, centres: dict[int, tuple[float, float]]) -> float:
    x, y = centres.get(fixture_id, (float("inf"), 0.0))
    return abs(x - node.center[0]) + abs(y - node.center[1])


def _regions(scene: SceneSpec, host_id: int, relation: PlacementRelation, z: float) -> tuple[PlacementRelation, list[str]]:
    """(relation, regions): the host's regions of the relation's kind, the one nearest the node's
    height first. VirtualHome says INSIDE for things on counters and ON for things on shelves, so
    a host without a region of that kind offers its regions of the other kind."""
    kinds = {"ON": "surface", "INSIDE": "interior"}
    names = [n for n, k in region_names(scene, host_id) if k == kinds[relation]]
    if not names:
        relation = "INSIDE" if relation == "ON" else "ON"
        names = [n for n, k in region_names(scene, host_id) if k == kinds[relation]]
    return relation, sorted(names, key=lambda n: abs(region_frame(scene, host_id, n).support_z - z))


def place_prop(scene: SceneSpec, graph: VHGraph, node: VHNode, class_name: str) -> PropSpec | LeftOut:
    """The prop for `node` on or in the first of its hosts with a free spot (added to nothing: the caller appends)."""
    fixtures = {f.id: f for f in scene.fixtures}
    centres = {f.id: (f.x, f.y) for f in scene.fixtures}
    candidates = placements(graph, node, centres, scene.metadata.get("pieces", {}))
    if not candidates:
        return LeftOut(node.id, node.class_name, Reason.NO_HOST, "nothing it is on or in is in the scene")
    cls = prop_class(class_name)
    rng = np.random.default_rng(node.id)
    for wanted, host_id in candidates:
        relation, regions = _regions(scene, host_id, wanted, node.bottom)
        for region in regions:
            frame = region_frame(scene, host_id, region)
            spot = spot_near(scene, frame, cls, node.center[0], node.center[1], rng)
            if spot is None:
                continue
            x, y, yaw = spot
            states = {s for s in node.states if s in PROP_STATES}
            if cls.dirtiable:
                states.add("CLEAN")
            host = fixtures[host_id]
            return PropSpec(node.id, class_name, host.room_id, relation, host_id, region, (x, y, frame.support_z), yaw, states,
                            prefab_name=node.prefab_name)  # fmt: skip
    return LeftOut(node.id, node.class_name, Reason.NO_FIT, f"no free spot on or in {[h for _, h in candidates]}")
