"""World-frame geometry of a spec's fixtures and regions, before any physics is built.

The generator places props with these frames and the validator checks declared placements with
them. Articulated regions (drawer interiors) are given at the joint value the spec's initial state
implies, the same value the builder writes into the initial keyframe.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from shapely.geometry import LineString, Polygon
from shapely.geometry import box as shapely_box

from embodied.scene.catalog import DOOR_CLASS, fixture_class, prop_class
from embodied.scene.geometry import Articulation, FixtureGeometry, JointKind, mirror_geometry
from embodied.scene.spec import DoorwaySpec, FixtureSpec, SceneSpec, rotate_xy

OPEN_FRACTION_INITIAL = 0.9  # joint travel of an initially OPEN fixture door or drawer: where the OPEN skill leaves one
ROOM_DOOR_OPEN_FRACTION = 0.8  # joint travel of an open room door


@dataclass(frozen=True)
class RegionFrame:
    """A surface or interior in the world: centre (3,), half extents (3,) along its own axes."""

    node_id: int
    name: str
    kind: Literal["surface", "interior"]
    center: np.ndarray
    half: np.ndarray
    yaw: float

    @property
    def support_z(self) -> float:
        """Height at which a prop resting in this region has its bottom (m)."""
        return float(self.center[2] - self.half[2]) if self.kind == "interior" else float(self.center[2])

    def to_local(self, x: float, y: float) -> tuple[float, float]:
        return rotate_xy(x - self.center[0], y - self.center[1], -self.yaw)

    def to_world(self, u: float, v: float) -> tuple[float, float]:
        dx, dy = rotate_xy(u, v, self.yaw)
        return (self.center[0] + dx, self.center[1] + dy)

    def footprint_inside(self, x: float, y: float, half_xy: tuple[float, float], yaw: float, margin: float = 0.0) -> bool:
        """True when a rectangle (half extents `half_xy`, rotated by `yaw`) at (x, y) fits inside."""
        for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
            cx, cy = rotate_xy(sx * half_xy[0], sy * half_xy[1], yaw)
            u, v = self.to_local(x + cx, y + cy)
            if abs(u) > self.half[0] - margin + 1e-6 or abs(v) > self.half[1] - margin + 1e-6:
                return False
        return True


def fixture_geometry(fx: FixtureSpec) -> FixtureGeometry:
    """The fixture's geometry in its local frame: its class's template at its size, mirrored
    left to right when `fx.mirrored` (doors hinged on the other edge)."""
    g = fixture_class(fx.class_name).geometry(fx.size)
    return mirror_geometry(g) if fx.mirrored else g


def fixture_size(fx: FixtureSpec) -> tuple[float, float, float]:
    return fx.size or fixture_class(fx.class_name).size


def fixture_world_z(scene: SceneSpec, fx: FixtureSpec) -> float:
    """Height of the fixture frame: 0 on the floor, or the host surface height when mounted."""
    if fx.mounted_on is None:
        return 0.0
    return region_frame(scene, fx.mounted_on, fx.surface).support_z


def fixture_footprint(fx: FixtureSpec) -> Polygon:
    """The fixture's footprint in the world xy plane (articulations closed)."""
    w, d, _ = fixture_size(fx)
    corners = [rotate_xy(sx * 0.5 * w, sy * 0.5 * d, fx.yaw) for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
    return Polygon([(fx.x + cx, fx.y + cy) for cx, cy in corners])


def open_leaves(fx: FixtureSpec, fraction: float = OPEN_FRACTION_INITIAL) -> list[LineString]:
    """World-xy segments, hinge to free edge, of the fixture's hinged doors opened by `fraction`
    of their travel (the floor a swung-open leaf stands over)."""
    return [
        _leaf_segment(art, (fx.x, fx.y), fx.yaw, art.closed + fraction * (art.open - art.closed))
        for art in fixture_geometry(fx).articulations
        if art.joint == JointKind.HINGE
    ]


def room_door_frame(doorway: DoorwaySpec, into: tuple[float, float]) -> tuple[float, float]:
    """(yaw, sign) of a room door: the yaw (rad) of its body at the doorway's centre, and the sign
    of the joint angle that swings the leaf into the room whose centre is `into`, hinged on
    `doorway.hinge_side` as seen from that room. The builder and the generator both use it."""
    cx, cy = doorway.center
    if doorway.axis == "x":
        yaw = math.pi if into[1] < cy else 0.0
    else:
        yaw = -math.pi / 2 if into[0] > cx else math.pi / 2
    if doorway.hinge_side == "left":  # the door turned round, opened the other way
        return yaw + (math.pi if yaw <= 0.0 else -math.pi), -1.0
    return yaw, 1.0


def room_door_leaf(doorway: DoorwaySpec, into: tuple[float, float], fraction: float = ROOM_DOOR_OPEN_FRACTION) -> LineString:
    """World-xy segment, hinge to free edge, of a room door opened by `fraction` into the room
    whose centre is `into`."""
    art = DOOR_CLASS.geometry((doorway.width, 0.0, 2.05)).articulations[0]
    yaw, sign = room_door_frame(doorway, into)
    return _leaf_segment(art, doorway.center, yaw, art.closed + sign * fraction * (art.open - art.closed))


def _leaf_segment(art: Articulation, origin: tuple[float, float], yaw: float, q: float) -> LineString:
    """Hinge-to-free-edge segment of a hinged leaf at joint angle `q` (rad) on a body at `origin`, `yaw`."""
    angle = q * math.copysign(1.0, art.axis[2])
    panel = art.boxes[0]
    ex, ey = rotate_xy(2 * panel.center[0], 2 * panel.center[1], angle)  # the free edge, from the hinge
    ends = [rotate_xy(art.anchor[0] + u, art.anchor[1] + v, yaw) for u, v in ((0.0, 0.0), (ex, ey))]
    return LineString([(origin[0] + cx, origin[1] + cy) for cx, cy in ends])


def front_zone(fx: FixtureSpec, depth: float) -> Polygon:
    """Rectangle of `depth` metres in front of the fixture (where the robot stands to use it)."""
    w, d, _ = fixture_size(fx)
    corners = [
        rotate_xy(u, v, fx.yaw)
        for u, v in ((-0.5 * w, 0.5 * d), (0.5 * w, 0.5 * d), (0.5 * w, 0.5 * d + depth), (-0.5 * w, 0.5 * d + depth))
    ]
    return Polygon([(fx.x + cx, fx.y + cy) for cx, cy in corners])


def region_names(scene: SceneSpec, node_id: int) -> list[tuple[str, str]]:
    """(name, kind) of every region a node offers; empty for nodes without regions."""
    fx = next((f for f in scene.fixtures if f.id == node_id), None)
    if fx is not None:
        g = fixture_geometry(fx)
        out = [(s.name, "surface") for s in g.surfaces] + [(i.name, "interior") for i in g.interiors]
        for art in g.articulations:
            out += [(i.name, "interior") for i in art.interiors]
        return out
    p = next((p for p in scene.props if p.id == node_id), None)
    if p is not None and "SURFACES" in prop_class(p.class_name).properties:
        return [("top", "surface")]
    return []


def region_frame(scene: SceneSpec, node_id: int, name: str) -> RegionFrame:
    """World frame of region `name` of node `node_id`. Raises KeyError naming the valid regions."""
    fx = next((f for f in scene.fixtures if f.id == node_id), None)
    if fx is not None:
        g = fixture_geometry(fx)
        base = np.array([fx.x, fx.y, fixture_world_z(scene, fx)])
        for s in g.surfaces:
            if s.name == name:
                return _frame(node_id, name, "surface", base, fx.yaw, np.array(s.center), np.array([*s.half, 0.0]))
        for i in g.interiors:
            if i.name == name:
                return _frame(node_id, name, "interior", base, fx.yaw, np.array(i.center), np.array(i.half))
        for art in g.articulations:
            for i in art.interiors:
                if i.name != name:
                    continue
                q = art.closed + OPEN_FRACTION_INITIAL * (art.open - art.closed) if "OPEN" in fx.states else art.closed
                offset = np.array(art.anchor) + (np.array(art.axis) * q if art.joint == JointKind.SLIDE else 0.0)
                return _frame(node_id, name, "interior", base, fx.yaw, offset + np.array(i.center), np.array(i.half))
    p = next((p for p in scene.props if p.id == node_id), None)
    if p is not None and "SURFACES" in prop_class(p.class_name).properties and name == "top":
        cls = prop_class(p.class_name)
        hx, hy = cls.half_xy
        center = np.array([p.position[0], p.position[1], p.position[2] + cls.height])
        return RegionFrame(node_id, "top", "surface", center, np.array([0.8 * hx, 0.8 * hy, 0.0]), p.yaw)
    valid = [n for n, _ in region_names(scene, node_id)]
    raise KeyError(f"node {node_id} has no region '{name}'; valid regions: {valid or 'none'}")


def _frame(node_id, name, kind, base, yaw, local_center, half) -> RegionFrame:
    dx, dy = rotate_xy(local_center[0], local_center[1], yaw)
    center = np.array([base[0] + dx, base[1] + dy, base[2] + local_center[2]])
    return RegionFrame(node_id, name, kind, center, half, yaw)


def room_polygon(scene: SceneSpec, room_id: int) -> Polygon:
    r = scene.room(room_id).rect
    return shapely_box(r.xmin, r.ymin, r.xmax, r.ymax)


def yaw_facing(dx: float, dy: float) -> float:
    """Yaw that turns local +y towards the planar direction (dx, dy)."""
    return math.atan2(dy, dx) - math.pi / 2
