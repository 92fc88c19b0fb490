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
        blocked = _blocked(scene, fx.room_id, {fx.id})

        def hit(mirrored: bool, fx=fx, blocked=blocked) -> float:
            leaves = open_leaves(replace(fx, mirrored=mirrored), cfg.task_open_fraction)
            return sum(leaf.buffer(cfg.leaf_clearance).intersection(blocked).area for leaf in leaves)

        mirrored = replace(fx, mirrored=True)
        walls = room_polygon(scene, fx.room_id).exterior
        if min(walls.distance(h) for h in handles(fx)) < HANDLE_WALL_CLEARANCE <= min(walls.distance(h) for h in handles(mirrored)):
            scene.fixtures[i] = mirrored  # the handle against a wall: the hand cannot close round it
        # Else the generator's rule: hinged the other way only where that clears a door that stands in the way as drawn.
        elif hit(False) > cfg.hinge_conflict_area and hit(True) <= cfg.hinge_clear_area:
            scene.fixtures[i] = mirrored


def handles(fx: FixtureSpec) -> list[Point]:
    """World-xy centres of the handles of the fixture's hinged doors, closed."""
    out = []
    for art in fixture_geometry(fx).articulations:
        if art.joint == "hinge":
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
