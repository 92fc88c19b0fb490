"""Rooms, walls and doorways of a VirtualHome apartment, rebuilt from its floor tiles and doorjambs.

VirtualHome's room boxes include their walls and overlap their neighbours, and its wall pieces
include 2.5 m corner cubes, so neither is used as geometry. A room is the rectangle its floor tiles
cover; every side of it is a wall, one wall where two rooms meet; a doorjamb on a shared wall cuts
a doorway there, closed by the door node beside it when there is one.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from embodied.scene.spec import DoorwaySpec, Rect, RoomSpec, WallSpec
from embodied.virtualhome.graph import VHGraph, VHNode

WALL_THICKNESS = 0.1  # m
WALL_HEIGHT = 2.5  # m, VirtualHome's
SHARED_WALL_GAP = 0.2  # m: two rooms' sides closer than this are one wall between them
MIN_SHARED_LENGTH = 0.3  # m of common side that makes two rooms neighbours
DOOR_SEARCH = 0.4  # m from a doorjamb's centre to its wall, and to the door node it frames
FLOOR_CLASSES = ("floor",)


@dataclass(frozen=True)
class Side:
    """One side of a room: a wall running along `axis` at `fixed`, from `lo` to `hi` (m)."""

    room: int
    axis: Literal["x", "y"]
    fixed: float
    lo: float
    hi: float


@dataclass
class Layout:
    rooms: list[RoomSpec]
    walls: list[WallSpec]
    doorways: list[DoorwaySpec]
    outside_doorjambs: list[int]  # doorjambs on an outside wall (the front door): left out


def room_tiles(graph: VHGraph, room: VHNode) -> list[VHNode]:
    return [n for n in graph.nodes.values() if n.class_name in FLOOR_CLASSES and graph.room_of(n.id) == room.id]


def tile_bounds(tiles: list[VHNode]) -> Rect:
    boxes = [t.xy_bounds() for t in tiles]
    return Rect(min(b[0] for b in boxes), min(b[1] for b in boxes), max(b[2] for b in boxes), max(b[3] for b in boxes))


def _sides(room: int, r: Rect) -> list[Side]:
    return [
        Side(room, "x", r.ymin, r.xmin, r.xmax),
        Side(room, "x", r.ymax, r.xmin, r.xmax),
        Side(room, "y", r.xmin, r.ymin, r.ymax),
        Side(room, "y", r.xmax, r.ymin, r.ymax),
    ]


def _shared(a: Side, b: Side) -> tuple[float, float, float] | None:
    """(fixed, lo, hi) of the wall two rooms' sides share, or None."""
    if a.room == b.room or a.axis != b.axis or abs(a.fixed - b.fixed) > SHARED_WALL_GAP:
        return None
    lo, hi = max(a.lo, b.lo), min(a.hi, b.hi)
    return (0.5 * (a.fixed + b.fixed), lo, hi) if hi - lo >= MIN_SHARED_LENGTH else None


def _subtract(lo: float, hi: float, cuts: list[tuple[float, float]]) -> list[tuple[float, float]]:
    pieces, cur = [], lo
    for a, b in sorted(cuts):
        if a > cur + 1e-6:
            pieces.append((cur, a))
        cur = max(cur, b)
    if hi > cur + 1e-6:
        pieces.append((cur, hi))
    return pieces


def _wall(axis: str, fixed: float, lo: float, hi: float) -> WallSpec:
    if axis == "x":
        return WallSpec((lo, fixed), (hi, fixed), WALL_THICKNESS, WALL_HEIGHT)
    return WallSpec((fixed, lo), (fixed, hi), WALL_THICKNESS, WALL_HEIGHT)


def build_layout(graph: VHGraph) -> Layout:
    """Rooms (free floor inside the walls), walls and doorways of `graph`."""
    bounds = {r.id: tile_bounds(room_tiles(graph, r)) for r in graph.rooms()}
    sides = [s for rid, b in bounds.items() for s in _sides(rid, b)]
    shared: list[tuple[Side, Side, tuple[float, float, float]]] = []
    for i, a in enumerate(sides):
        for b in sides[i + 1 :]:
            common = _shared(a, b)
            if common is not None:
                shared.append((a, b, common))
    walls = [_wall(a.axis, *common) for a, _, common in shared]
    inner: dict[tuple[int, str], float] = {}  # (room, side key) -> wall line bounding its free floor
    for s in sides:
        cuts = [(c[1], c[2]) for a, b, c in shared if s in (a, b)]
        walls += [_wall(s.axis, s.fixed, lo, hi) for lo, hi in _subtract(s.lo, s.hi, cuts)]
        lines = [s.fixed] + [c[0] for a, b, c in shared if s in (a, b)]
        key = (s.room, f"{s.axis}{'lo' if s.fixed < _mid(bounds[s.room], s.axis) else 'hi'}")
        inner[key] = max(lines) if key[1].endswith("lo") else min(lines)
    half = 0.5 * WALL_THICKNESS
    rooms = []
    for r in graph.rooms():
        tiles = room_tiles(graph, r)
        rect = Rect(inner[(r.id, "ylo")] + half, inner[(r.id, "xlo")] + half, inner[(r.id, "yhi")] - half, inner[(r.id, "xhi")] - half)
        rooms.append(RoomSpec(r.id, r.class_name, rect, min(t.id for t in tiles)))
    doorways, outside = _doorways(graph, shared)
    return Layout(rooms, walls, doorways, outside)


def _mid(r: Rect, axis: str) -> float:
    """The room's centre coordinate across sides that run along `axis`."""
    return r.center[1] if axis == "x" else r.center[0]


def _doorways(graph: VHGraph, shared: list[tuple[Side, Side, tuple[float, float, float]]]) -> tuple[list[DoorwaySpec], list[int]]:
    doors = graph.of_class("door")
    out, outside = [], []
    for jamb in graph.of_class("doorjamb"):
        cx, cy, _ = jamb.center
        axis = "x" if jamb.size[0] >= jamb.size[1] else "y"
        along, across = (cx, cy) if axis == "x" else (cy, cx)
        wall = next(((a, b, c) for a, b, c in shared if a.axis == axis and abs(c[0] - across) < DOOR_SEARCH and c[1] < along < c[2]), None)
        if wall is None:
            outside.append(jamb.id)
            continue
        a, b, (fixed, _, _) = wall
        center = (along, fixed) if axis == "x" else (fixed, along)
        door = min(doors, key=lambda d: _dist(d, jamb), default=None)
        door_id = door.id if door is not None and _dist(door, jamb) < DOOR_SEARCH else None
        states = {"CLOSED"} if door_id is not None and "CLOSED" in graph.nodes[door_id].states else {"OPEN"}
        out.append(DoorwaySpec((a.room, b.room), center, max(jamb.size[0], jamb.size[1]), axis, door_id, states))
    return out, outside


def _dist(a: VHNode, b: VHNode) -> float:
    return ((a.center[0] - b.center[0]) ** 2 + (a.center[1] - b.center[1]) ** 2) ** 0.5
