"""Which way the imported apartment's doors hang: fixture doors on the edge whose swing is clear,
room doors into the room and on the edge where the open leaf meets the least furniture.

VirtualHome's boxes do not say how a door is hinged, so the importer picks, as the procedural
generator does for its houses, the hanging that keeps an opened leaf (opened as far as the OPEN
skill opens it) off the neighbouring furniture and out of the walls.
"""

from __future__ import annotations

from dataclasses import replace

from shapely.geometry import Point, Polygon
from shapely.ops import unary_union

from embodied.scene.generator import GeneratorConfig
from embodied.scene.geometry import JointKind
from embodied.scene.regions import fixture_footprint, fixture_geometry, open_leaves, room_door_leaf, room_polygon
from embodied.scene.spec import FixtureSpec, SceneSpec, rotate_xy

HANDLE_WALL_CLEARANCE = 0.15  # m from a door handle to the wall beside it: closer, the hand cannot close round it


def _blocked(scene: SceneSpec, room_id: int, skip: set[int]) -> Polygon:
    """Floor fixtures other than `skip`, and everything outside room `room_id`."""
    room = room_polygon(scene, room_id)
    outside = room.buffer(3.0).difference(room)
    return unary_union([outside, *(fixture_footprint(f) for f in scene.fixtures if f.mounted_on is None and f.id not in skip)])


def choose_hinge_sides(scene: SceneSpec, cfg: GeneratorConfig | None = None) -> None:
    """Mirror each floor fixture whose hinged door, opened, hits furniture or a wall as drawn and is clear mirrored (in place)."""
    cfg = cfg or GeneratorConfig()
    for i, fx in enumerate(scene.fixtures):
        if fx.mounted_on is not None or not open_leaves(fx):
            continue
        mirrored = replace(fx, mirrored=True)
        if not handles_clear_of_walls(scene, fx) and handles_clear_of_walls(scene, mirrored):
            scene.fixtures[i] = mirrored  # the handle against a wall: the hand cannot close round it
        # Else the generator's rule: hinged the other way only where that clears a door that stands in the way as drawn.
        elif leaf_overlap(scene, fx, False, cfg) > cfg.hinge_conflict_area and leaf_overlap(scene, fx, True, cfg) <= cfg.hinge_clear_area:
            scene.fixtures[i] = mirrored


def leaf_overlap(scene: SceneSpec, fx: FixtureSpec, mirrored: bool, cfg: GeneratorConfig, clearance: float | None = None) -> float:
    """m^2 of other floor furniture and of what lies outside the room that the fixture's doors,
    hung `mirrored` and opened as far as the OPEN skill opens them, cover, each leaf grown by
    `clearance` (m; default the generator's `leaf_clearance`, kept for the robot's work elsewhere)."""
    blocked = _blocked(scene, fx.room_id, {fx.id})
    leaves = open_leaves(replace(fx, mirrored=mirrored), cfg.task_open_fraction)
    grow = cfg.leaf_clearance if clearance is None else clearance
    return sum(leaf.buffer(grow).intersection(blocked).area for leaf in leaves)


def handles_clear_of_walls(scene: SceneSpec, fx: FixtureSpec) -> bool:
    """Whether every hinged-door handle of `fx` (as hung) is HANDLE_WALL_CLEARANCE or more from its room's walls."""
    walls = room_polygon(scene, fx.room_id).exterior
    return all(walls.distance(h) >= HANDLE_WALL_CLEARANCE for h in handles(fx))


def handles(fx: FixtureSpec) -> list[Point]:
    """World-xy centres of the handles of the fixture's hinged doors, closed."""
    out = []
    for art in fixture_geometry(fx).articulations:
        if art.joint == JointKind.HINGE:
            dx, dy = rotate_xy(art.anchor[0] + art.handle.center[0], art.anchor[1] + art.handle.center[1], fx.yaw)
            out.append(Point(fx.x + dx, fx.y + dy))
    return out


def choose_door_swings(scene: SceneSpec, cfg: GeneratorConfig | None = None) -> None:
    """Hang each room door into the room and on the edge where its open leaf meets the least furniture (in place)."""
    cfg = cfg or GeneratorConfig()
    centres = {r.id: r.rect.center for r in scene.rooms}
    for d in scene.doorways:
        if d.door_id is None:
            continue
        best = None
        for into in d.rooms:
            blocked = _blocked(scene, into, set())
            for side in ("right", "left"):
                d.opens_into, d.hinge_side = into, side
                cost = room_door_leaf(d, centres[into]).buffer(cfg.leaf_clearance).intersection(blocked).area
                if best is None or cost < best[0] - 1e-6:
                    best = (cost, into, side)
        _, d.opens_into, d.hinge_side = best
