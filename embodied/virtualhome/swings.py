"""Which way the imported apartment's doors hang: fixture doors on the edge whose swing is clear,
room doors into the room and on the edge where the open leaf meets the least furniture.

VirtualHome's boxes do not say how a door is hinged, so the importer picks, as the procedural
generator does for its houses, the hanging that keeps an opened leaf (opened as far as the OPEN
skill opens it) off the neighbouring furniture and out of the walls.
"""

from __future__ import annotations

from dataclasses import replace

from shapely.geometry import Polygon
from shapely.ops import unary_union

from embodied.scene.generator import GeneratorConfig
from embodied.scene.regions import fixture_footprint, open_leaves, room_door_leaf, room_polygon
from embodied.scene.spec import SceneSpec


def _blocked(scene: SceneSpec, room_id: int, skip: set[int]) -> Polygon:
    """Floor fixtures other than `skip`, and everything outside room `room_id`."""
    room = room_polygon(scene, room_id)
    outside = room.buffer(3.0).difference(room)
    return unary_union([outside, *(fixture_footprint(f) for f in scene.fixtures if f.mounted_on is None and f.id not in skip)])


def choose_hinge_sides(scene: SceneSpec, cfg: GeneratorConfig | None = None) -> None:
    """Mirror each floor fixture whose hinged door, opened, would hit less that way (in place)."""
    cfg = cfg or GeneratorConfig()
    for i, fx in enumerate(scene.fixtures):
        if fx.mounted_on is not None or not open_leaves(fx):
            continue
        blocked = _blocked(scene, fx.room_id, {fx.id})

        def hit(mirrored: bool, fx=fx, blocked=blocked) -> float:
            leaves = open_leaves(replace(fx, mirrored=mirrored), cfg.task_open_fraction)
            return sum(leaf.buffer(cfg.leaf_clearance).intersection(blocked).area for leaf in leaves)

        if hit(True) < hit(False) - 1e-6:
            scene.fixtures[i] = replace(fx, mirrored=True)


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
