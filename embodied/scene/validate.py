"""Checks that a `SceneSpec` is physically and semantically well formed.

`validate_scene` raises `SceneSpecError` listing every problem found, each saying what is wrong and
what would be valid, so a malformed spec is rejected before anything is built.
"""

from __future__ import annotations

import functools

from embodied.scene.catalog import FIXTURE_CLASSES, UnknownClassError, fixture_class, prop_class
from embodied.scene.regions import (
    fixture_footprint,
    fixture_size,
    region_frame,
    region_names,
    room_polygon,
)
from embodied.scene.spec import PLACEMENTS, ROOM_CLASSES, Relation, SceneSpec

MIN_DOORWAY_WIDTH = 0.8  # m; the robot's footprint is 0.45 m wide
MAX_GRASP_WIDTH = 0.13  # m; the gripper opens to 0.142 m
PLACEMENT_TOLERANCE = 0.01  # m between a prop's bottom and its declared support
OVERLAP_TOLERANCE = 1e-4  # m^2 of footprint overlap that counts as touching, not overlapping


class SceneSpecError(ValueError):
    """A malformed scene spec. `problems` holds one sentence per problem."""

    def __init__(self, problems: list[str]):
        self.problems = problems
        super().__init__("invalid scene spec:\n  - " + "\n  - ".join(problems))


def validate_scene(scene: SceneSpec) -> None:
    problems: list[str] = []
    _check_ids(scene, problems)
    room_ids = {r.id for r in scene.rooms}
    for r in scene.rooms:
        if r.class_name not in ROOM_CLASSES:
            problems.append(f"room {r.id} has unknown class '{r.class_name}'; valid room classes: {', '.join(ROOM_CLASSES)}")
        if r.rect.width <= 0 or r.rect.depth <= 0:
            problems.append(f"room {r.id} has an empty rectangle {r.rect}")
    for d in scene.doorways:
        if d.width < MIN_DOORWAY_WIDTH:
            problems.append(f"doorway between rooms {d.rooms} is {d.width:.2f} m wide; the robot needs at least {MIN_DOORWAY_WIDTH} m")
        for rid in d.rooms:
            if rid not in room_ids:
                problems.append(f"doorway names unknown room {rid}; rooms are {sorted(room_ids)}")
    known = _check_fixtures(scene, room_ids, problems)
    _check_props(scene, room_ids, known, problems)
    if scene.robot.room_id not in room_ids:
        problems.append(f"robot starts in unknown room {scene.robot.room_id}; rooms are {sorted(room_ids)}")
    elif not scene.room(scene.robot.room_id).rect.contains(scene.robot.x, scene.robot.y):
        problems.append(f"robot start ({scene.robot.x:.2f}, {scene.robot.y:.2f}) is outside room {scene.robot.room_id}")
    if problems:
        raise SceneSpecError(problems)


def _check_ids(scene: SceneSpec, problems: list[str]) -> None:
    seen: set[int] = set()
    for node_id in scene.node_ids():
        if node_id in seen:
            problems.append(f"node id {node_id} is used twice; every node needs a unique id")
        seen.add(node_id)


def _check_fixtures(scene: SceneSpec, room_ids: set[int], problems: list[str]) -> set[int]:
    known: set[int] = set()
    for fx in scene.fixtures:
        try:
            cls = fixture_class(fx.class_name)
        except UnknownClassError as e:
            problems.append(f"fixture {fx.id}: {e}")
            continue
        known.add(fx.id)
        bad_states = [s for s in fx.states if s not in cls.states]
        if bad_states:
            problems.append(
                f"{fx.class_name} {fx.id} cannot be {bad_states}; valid states for {fx.class_name}: {list(cls.states) or 'none'}"
            )
        if fx.room_id not in room_ids:
            problems.append(f"{fx.class_name} {fx.id} is in unknown room {fx.room_id}; rooms are {sorted(room_ids)}")
            continue
        if fx.mounted_on is None and not room_polygon(scene, fx.room_id).buffer(0.01).contains(fixture_footprint(fx)):
            problems.append(f"{fx.class_name} {fx.id} at ({fx.x:.2f}, {fx.y:.2f}) does not fit inside room {fx.room_id}")
    floor = [f for f in scene.fixtures if f.id in known and f.mounted_on is None]
    for i, a in enumerate(floor):
        pa = fixture_footprint(a)
        for b in floor[i + 1 :]:
            if pa.intersection(fixture_footprint(b)).area > OVERLAP_TOLERANCE:
                problems.append(
                    f"furniture overlaps: {a.class_name} {a.id} and {b.class_name} {b.id} share floor space;"
                    f" move one so their footprints are disjoint"
                )
    for fx in scene.fixtures:
        if fx.id not in known or fx.mounted_on is None:
            continue
        host = next((h for h in scene.fixtures if h.id == fx.mounted_on), None)
        if host is None:
            problems.append(f"{fx.class_name} {fx.id} is mounted on unknown fixture {fx.mounted_on}")
            continue
        surfaces = [n for n, k in region_names(scene, host.id) if k == "surface"]
        if fx.surface not in surfaces:
            problems.append(
                f"{fx.class_name} {fx.id} is mounted on '{fx.surface}' of {host.class_name} {host.id}, which is not a surface;"
                f" valid surfaces: {surfaces or 'none'}"
            )
            continue
        frame = region_frame(scene, host.id, fx.surface)
        w, d, _ = fixture_size(fx)
        if not frame.footprint_inside(fx.x, fx.y, (0.5 * w, 0.5 * d), fx.yaw):
            problems.append(f"{fx.class_name} {fx.id} overhangs the {fx.surface} of {host.class_name} {host.id}")
    return known


def _check_props(scene: SceneSpec, room_ids: set[int], known_fixtures: set[int], problems: list[str]) -> None:
    prop_ids = {p.id for p in scene.props}
    for p in scene.props:
        try:
            cls = prop_class(p.class_name)
        except UnknownClassError as e:
            problems.append(f"prop {p.id}: {e}")
            continue
        if p.room_id not in room_ids:
            problems.append(f"{p.class_name} {p.id} is in unknown room {p.room_id}; rooms are {sorted(room_ids)}")
        if cls.grasp_width > MAX_GRASP_WIDTH:
            problems.append(f"{p.class_name} {p.id} is {cls.grasp_width:.3f} m wide; the gripper grasps at most {MAX_GRASP_WIDTH} m")
        if p.host_id not in known_fixtures and p.host_id not in prop_ids:
            problems.append(f"{p.class_name} {p.id} is {p.relation} unknown node {p.host_id}")
            continue
        host_class = _class_of(scene, p.host_id)
        regions = region_names(scene, p.host_id)
        wanted = "surface" if p.relation == Relation.ON else "interior"
        valid = [n for n, k in regions if k == wanted]
        if p.relation not in PLACEMENTS:
            problems.append(f"{p.class_name} {p.id} has relation '{p.relation}'; valid relations: ON, INSIDE")
            continue
        if not valid:
            kind = "surface" if p.relation == Relation.ON else "container"
            classes = _classes_with(wanted)
            problems.append(
                f"{p.class_name} {p.id} is {p.relation} {host_class} {p.host_id}, which is not a {kind};"
                f" valid {kind} classes: {', '.join(classes)}"
            )
            continue
        if p.region not in valid:
            problems.append(f"{p.class_name} {p.id} names region '{p.region}' of {host_class} {p.host_id}; valid {wanted} regions: {valid}")
            continue
        frame = region_frame(scene, p.host_id, p.region)
        if not frame.footprint_inside(p.position[0], p.position[1], cls.half_xy, p.yaw):
            problems.append(
                f"{p.class_name} {p.id} at ({p.position[0]:.2f}, "
                f"{p.position[1]:.2f}) lies outside the {p.region} of {host_class} {p.host_id}"
            )
        if abs(p.position[2] - frame.support_z) > PLACEMENT_TOLERANCE:
            problems.append(
                f"{p.class_name} {p.id} bottom is at z={p.position[2]:.3f} m "
                f"but the {p.region} of {host_class} {p.host_id} supports it at z={frame.support_z:.3f} m"
            )
        if frame.kind == "interior" and cls.height > 2 * frame.half[2]:
            problems.append(
                f"{p.class_name} {p.id} is {cls.height:.2f} m tall;"
                f" the {p.region} of {host_class} {p.host_id} is {2 * frame.half[2]:.2f} m high"
            )


def _class_of(scene: SceneSpec, node_id: int) -> str:
    for f in scene.fixtures:
        if f.id == node_id:
            return f.class_name
    for p in scene.props:
        if p.id == node_id:
            return p.class_name
    return "node"


@functools.cache
def _classes_with(kind: str) -> tuple[str, ...]:
    """Fixture classes that offer a region of `kind` ('surface' or 'interior')."""
    out = []
    for name, cls in FIXTURE_CLASSES.items():
        g = cls.geometry()
        has = bool(g.surfaces) if kind == "surface" else bool(g.interiors or any(a.interiors for a in g.articulations))
        if has:
            out.append(name)
    return tuple(sorted(out))
