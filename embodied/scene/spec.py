"""Scene specification: plain dataclasses that describe a household, independent of MuJoCo.

Frame: world, metres, z up, yaw in radians about +z. Every object is a node with an integer id, a
VirtualHome class name, properties and states, so a spec can carry a VirtualHome environment graph
(`to_graph()` writes one). Fixture and prop geometry comes from the catalog (`catalog.py`); the spec
only says which class goes where, in which state, and which relation each prop was placed in.

Data flows one way: `SceneSpec` -> `builder.build_scene` (MuJoCo model) -> physics -> symbolic state.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Literal

ROOM_CLASSES: tuple[str, ...] = ("kitchen", "livingroom", "bedroom", "bathroom")


class Relation(StrEnum):
    """The edges of the symbolic state (VirtualHome's `relation_type`s); a node state such as ON is a plain string."""

    ON = "ON"  # a rests on b: a surface, a plate, a room's floor
    INSIDE = "INSIDE"  # a is in b: a container, or a room
    HOLDS = "HOLDS"  # the robot holds a
    CLOSE = "CLOSE"  # the robot is near a (`embodied.state.symbolic.CLOSE_DISTANCE`)


PLACEMENTS: tuple[Relation, ...] = (Relation.ON, Relation.INSIDE)  # how a prop rests on or in a host


class SceneKind(StrEnum):
    """Where a scene comes from."""

    PROCEDURAL = "procedural"  # the house generator, from a seed (`embodied.scene.generator`)
    VIRTUALHOME = "virtualhome"  # a VirtualHome apartment, imported (`embodied.virtualhome`)
    MANUAL = "manual"  # written by hand (`embodied.scene.draft`)


@dataclass(frozen=True)
class Rect:
    """Axis-aligned rectangle in the world xy plane (metres)."""

    xmin: float
    ymin: float
    xmax: float
    ymax: float

    @property
    def center(self) -> tuple[float, float]:
        return (0.5 * (self.xmin + self.xmax), 0.5 * (self.ymin + self.ymax))

    @property
    def width(self) -> float:
        return self.xmax - self.xmin

    @property
    def depth(self) -> float:
        return self.ymax - self.ymin

    def contains(self, x: float, y: float, margin: float = 0.0) -> bool:
        """True when (x, y) lies inside the rectangle shrunk by `margin`."""
        return self.xmin + margin <= x <= self.xmax - margin and self.ymin + margin <= y <= self.ymax - margin

    def contains_rect(self, other: Rect, margin: float = 0.0) -> bool:
        return (
            other.xmin >= self.xmin + margin
            and other.ymin >= self.ymin + margin
            and other.xmax <= self.xmax - margin
            and other.ymax <= self.ymax - margin
        )

    def intersects(self, other: Rect, margin: float = 0.0) -> bool:
        """True when the two rectangles overlap by more than `-margin` (margin > 0 adds clearance)."""
        return not (
            other.xmin >= self.xmax + margin
            or other.xmax <= self.xmin - margin
            or other.ymin >= self.ymax + margin
            or other.ymax <= self.ymin - margin
        )

    def expanded(self, d: float) -> Rect:
        return Rect(self.xmin - d, self.ymin - d, self.xmax + d, self.ymax + d)


@dataclass
class RoomSpec:
    """A room: its free floor area (inside the walls) and the node id of its floor."""

    id: int
    class_name: str
    rect: Rect
    floor_id: int


@dataclass
class WallSpec:
    """An axis-aligned wall centred on the segment start -> end; doorways are cut by the builder."""

    start: tuple[float, float]
    end: tuple[float, float]
    thickness: float = 0.1
    height: float = 2.4

    @property
    def axis(self) -> Literal["x", "y"]:
        """Axis the wall runs along."""
        return "x" if abs(self.end[0] - self.start[0]) >= abs(self.end[1] - self.start[1]) else "y"


@dataclass
class DoorwaySpec:
    """An opening in a wall between two rooms, optionally closed by a hinged door node."""

    rooms: tuple[int, int]
    center: tuple[float, float]
    width: float
    axis: Literal["x", "y"]
    door_id: int | None = None
    door_states: set[str] = field(default_factory=lambda: {"OPEN"})
    opens_into: int | None = None  # room the leaf swings into when open (None: rooms[0])
    hinge_side: Literal["left", "right"] = "right"  # the hinged edge, seen from the room it opens into


@dataclass
class FixtureSpec:
    """Static furniture or an appliance; articulations and switches come from its class.

    `x, y` is the centre of its footprint and `yaw` turns its front (local +y) into the room. A
    mounted fixture (a microwave on a counter) stands on the host's surface named `surface`.
    """

    id: int
    class_name: str
    room_id: int
    x: float
    y: float
    yaw: float = 0.0
    size: tuple[float, float, float] | None = None
    mounted_on: int | None = None
    surface: str = "top"
    states: set[str] = field(default_factory=set)
    properties: tuple[str, ...] | None = None
    prefab_name: str | None = None
    mirrored: bool = False  # the class's geometry mirrored left to right: doors hinged on the other edge


@dataclass
class PropSpec:
    """A free body placed ON a surface or INSIDE a container region of a host node.

    `position` is the prop's body origin (the centre of its bottom face) in the world frame.
    """

    id: int
    class_name: str
    room_id: int
    relation: Relation
    host_id: int
    region: str
    position: tuple[float, float, float]
    yaw: float = 0.0
    states: set[str] = field(default_factory=set)
    properties: tuple[str, ...] | None = None
    prefab_name: str | None = None


@dataclass
class RobotSpec:
    """Where the mobile manipulator starts. Joint values in metres / radians."""

    id: int
    room_id: int
    x: float
    y: float
    yaw: float = 0.0
    torso_lift: float = 0.65


@dataclass
class SceneSpec:
    """A whole household, and where it comes from (`source`)."""

    name: str
    rooms: list[RoomSpec]
    walls: list[WallSpec]
    doorways: list[DoorwaySpec]
    fixtures: list[FixtureSpec]
    props: list[PropSpec]
    robot: RobotSpec
    seed: int | None = None
    source: SceneKind = SceneKind.MANUAL
    metadata: dict = field(default_factory=dict)

    # ---- lookups -------------------------------------------------------------------------------
    def room(self, room_id: int) -> RoomSpec:
        for r in self.rooms:
            if r.id == room_id:
                return r
        raise KeyError(f"no room with id {room_id}; rooms are {[r.id for r in self.rooms]}")

    def fixture(self, node_id: int) -> FixtureSpec:
        for f in self.fixtures:
            if f.id == node_id:
                return f
        raise KeyError(f"no fixture with id {node_id}")

    def prop(self, node_id: int) -> PropSpec:
        for p in self.props:
            if p.id == node_id:
                return p
        raise KeyError(f"no prop with id {node_id}")

    def node_ids(self) -> list[int]:
        """Every node id in the scene (robot, rooms, floors, doors, fixtures, props)."""
        ids = [self.robot.id]
        for r in self.rooms:
            ids += [r.id, r.floor_id]
        ids += [d.door_id for d in self.doorways if d.door_id is not None]
        ids += [f.id for f in self.fixtures] + [p.id for p in self.props]
        return ids

    def next_id(self) -> int:
        return max(self.node_ids()) + 1

    def room_at(self, x: float, y: float) -> RoomSpec | None:
        """The room whose floor contains (x, y), or None (inside a wall or outside)."""
        for r in self.rooms:
            if r.rect.contains(x, y):
                return r
        return None

    def extent(self) -> Rect:
        """Bounding rectangle of all rooms, walls included."""
        xs = [v for w in self.walls for v in (w.start[0], w.end[0])]
        ys = [v for w in self.walls for v in (w.start[1], w.end[1])]
        xs += [v for r in self.rooms for v in (r.rect.xmin, r.rect.xmax)]
        ys += [v for r in self.rooms for v in (r.rect.ymin, r.rect.ymax)]
        return Rect(min(xs), min(ys), max(xs), max(ys))


def yaw_to_quat(yaw: float) -> tuple[float, float, float, float]:
    """MuJoCo (w, x, y, z) quaternion of a rotation by `yaw` radians about +z."""
    return (math.cos(0.5 * yaw), 0.0, 0.0, math.sin(0.5 * yaw))


def rotate_xy(x: float, y: float, yaw: float) -> tuple[float, float]:
    """Rotate the planar vector (x, y) by `yaw` radians."""
    c, s = math.cos(yaw), math.sin(yaw)
    return (c * x - s * y, s * x + c * y)
