"""VirtualHome props as catalog props resting ON or INSIDE the fixtures their edges name.

A prop keeps its class, its edge and, as far as the placement rules allow (reach from the front,
clearance between props), its position; its shape is the catalog's, which the gripper can hold.
A prop ON another prop goes where that one's host is. Deterministic: the fallback spot is drawn
from a generator seeded by the node id.
"""

from __future__ import annotations

import numpy as np
from shapely.geometry import Point, Polygon, box
from shapely.geometry.base import BaseGeometry
from shapely.ops import unary_union

from embodied.errors import UsageError
from embodied.scene.catalog import PROP_CLASSES, canonical_class, prop_class
from embodied.scene.placement import free_spot, spot_near
from embodied.scene.regions import fixture_footprint, region_frame, region_names, room_polygon
from embodied.scene.spec import DoorwaySpec, PropSpec, Relation, SceneSpec
from embodied.virtualhome.graph import VHGraph, VHNode
from embodied.virtualhome.left_out import LeftOut, Reason
from embodied.virtualhome.rooms import WALL_THICKNESS
from skills.occupancy import GridConfig
from skills.placing import COMFORT_HEIGHT

PROP_STATES = ("OPEN", "CLOSED", "ON", "OFF")
# Where the arm reaches, as the procedural houses and the skill benchmarks use it: supports up to the fridge's top shelf
# (1.18 m), and props within this distance of floor the base can stand on (the navigation's approach radii plus the
# depth the arm reaches over a surface).
MAX_SUPPORT_Z = COMFORT_HEIGHT[1]  # m: the highest support the placing skill ranks as reliable
REACH_RADIUS = 0.6  # m, horizontal, from the base centre (the oracle's grasps fail from 0.6 m on in these apartments)
RETRIES = 8  # free spots drawn when the wanted one is out of reach


def standing_floor(scene: SceneSpec) -> BaseGeometry:
    """Floor the base centre can stand on and reach from the rest of the apartment: the rooms less
    the floor fixtures, by the clearance the navigation squeezes through, joined through the
    doorways; the largest connected part (pockets walled in by furniture are not)."""
    r = GridConfig().tight_radius
    blocked = unary_union([fixture_footprint(f) for f in scene.fixtures if f.mounted_on is None]).buffer(r)
    rooms = unary_union([room_polygon(scene, room.id).buffer(-r) for room in scene.rooms] + [_passage(d, r) for d in scene.doorways])
    free = rooms.difference(blocked)
    parts = [p for p in getattr(free, "geoms", [free]) if not p.is_empty]
    if not parts:
        raise UsageError(f"{scene.name}: no floor is left for the robot to stand on")
    return max(parts, key=lambda p: p.area)


def _passage(d: DoorwaySpec, r: float) -> Polygon:
    """Where the base centre passes through a doorway, bridging the wall and the clearance on either side."""
    half_w, half_t = 0.5 * d.width - r, 0.5 * WALL_THICKNESS + r + 0.05
    cx, cy = d.center
    return (
        box(cx - half_w, cy - half_t, cx + half_w, cy + half_t)
        if d.axis == "x"
        else box(cx - half_t, cy - half_w, cx + half_t, cy + half_w)
    )


def within_reach(floor: BaseGeometry, x: float, y: float) -> bool:
    """Whether world point (x, y) (m) lies within REACH_RADIUS of `floor`."""
    return floor.distance(Point(x, y)) <= REACH_RADIUS


def prop_class_of(node: VHNode) -> str | None:
    name = canonical_class(node.class_name)
    return name if name in PROP_CLASSES else None


def placements(
    graph: VHGraph, node: VHNode, centres: dict[int, tuple[float, float]], pieces: dict[int, list[int]]
) -> list[tuple[Relation, int]]:
    """(relation, fixture id) candidates for `node`, nearest first: a prop host stands for its own
    host, and a counter run split by a sink for its pieces (`pieces`); `centres` are the fixtures'."""
    fixture_ids = set(centres)
    out: list[tuple[Relation, int]] = []
    for relation in (Relation.INSIDE, Relation.ON):
        for dst in graph.targets(node.id, relation):
            if prop_class_of(graph.nodes[dst]) is not None:  # on a plate: where the plate is
                out += [(r, h) for r in (Relation.INSIDE, Relation.ON) for h in graph.targets(dst, r)]
            else:
                out.append((relation, dst))
    near = sorted(((r, p) for r, h in out for p in pieces.get(h, [h])), key=lambda c: _distance(c[1], node, centres))
    return [c for c in dict.fromkeys(near) if c[1] in fixture_ids]


def _distance(fixture_id: int, node: VHNode, centres: dict[int, tuple[float, float]]) -> float:
    x, y = centres.get(fixture_id, (float("inf"), 0.0))
    return abs(x - node.center[0]) + abs(y - node.center[1])


def _regions(scene: SceneSpec, host_id: int, relation: Relation, z: float) -> tuple[Relation, list[str]]:
    """(relation, regions): the host's regions of the relation's kind, the one nearest the node's
    height first. VirtualHome says INSIDE for things on counters and ON for things on shelves, so
    a host without a region of that kind offers its regions of the other kind."""
    kinds = {Relation.ON: "surface", Relation.INSIDE: "interior"}
    names = [n for n, k in region_names(scene, host_id) if k == kinds[relation]]
    if not names:
        relation = Relation.INSIDE if relation == Relation.ON else Relation.ON
        names = [n for n, k in region_names(scene, host_id) if k == kinds[relation]]
    return relation, sorted(names, key=lambda n: abs(region_frame(scene, host_id, n).support_z - z))


def place_prop(scene: SceneSpec, graph: VHGraph, node: VHNode, class_name: str, floor: BaseGeometry) -> PropSpec | LeftOut:
    """The prop for `node` on or in the first of its hosts with a free spot within the arm's reach
    (`floor`: `standing_floor(scene)`); the caller appends it."""
    fixtures = {f.id: f for f in scene.fixtures}
    centres = {f.id: (f.x, f.y) for f in scene.fixtures}
    candidates = placements(graph, node, centres, scene.metadata.get("pieces", {}))
    if not candidates:
        return LeftOut(node.id, node.class_name, Reason.NO_HOST, "nothing it is on or in is in the scene")
    cls = prop_class(class_name)
    rng = np.random.default_rng(node.id)
    too_high = unreachable = False
    for wanted, host_id in candidates:
        relation, regions = _regions(scene, host_id, wanted, node.bottom)
        for region in regions:
            frame = region_frame(scene, host_id, region)
            if frame.support_z > MAX_SUPPORT_Z:
                too_high = True
                continue
            spot = spot_near(scene, frame, cls, node.center[0], node.center[1], rng)
            for _ in range(RETRIES):
                if spot is None or within_reach(floor, spot[0], spot[1]):
                    break
                unreachable, spot = True, free_spot(scene, frame, cls, rng)
            if spot is None or not within_reach(floor, spot[0], spot[1]):
                continue
            x, y, yaw = spot
            states = {s for s in node.states if s in PROP_STATES}
            if cls.dirtiable:
                states.add("CLEAN")
            host = fixtures[host_id]
            return PropSpec(node.id, class_name, host.room_id, relation, host_id, region, (x, y, frame.support_z), yaw, states,
                            prefab_name=node.prefab_name)  # fmt: skip
    hosts = [h for _, h in candidates]
    if too_high or unreachable:
        where = f"above {MAX_SUPPORT_Z} m" if too_high else f"farther than {REACH_RADIUS} m from floor the robot can stand on"
        return LeftOut(node.id, node.class_name, Reason.OUT_OF_REACH, f"every free spot on or in {hosts} is {where}")
    return LeftOut(node.id, node.class_name, Reason.NO_FIT, f"no free spot on or in {hosts}")
