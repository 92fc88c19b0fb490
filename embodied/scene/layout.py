"""House layouts: rooms on a two-row grid, walls, and doorways along a random spanning tree.

Deterministic for a given `numpy.random.Generator` state. Rows run along +x; row 0 spans
y in [0, depth0], row 1 spans [depth0, depth0 + depth1]. Room rectangles are the free floor
inside the walls (the cell shrunk by half a wall thickness).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from shapely.geometry import Polygon
from shapely.geometry import box as shapely_box

from embodied.scene.spec import DoorwaySpec, Rect, RoomSpec, WallSpec


@dataclass(frozen=True)
class LayoutConfig:
    room_width: tuple[float, float] = (3.8, 5.0)  # m, sampled per room in the longer row
    room_depth: tuple[float, float] = (3.8, 4.6)  # m, sampled per row
    wall_thickness: float = 0.1
    wall_height: float = 2.4
    doorway_width: float = 1.0
    corner_clearance: float = 0.5  # m between a doorway and the corner of its wall
    extra_doorway_probability: float = 0.3  # a doorway on an adjacency outside the spanning tree


@dataclass
class Layout:
    rooms: list[RoomSpec]
    walls: list[WallSpec]
    doorways: list[DoorwaySpec]

    def passages(self, extra: float = 0.1) -> list[Polygon]:
        """Floor rectangles through each doorway, bridging the wall between its rooms."""
        out = []
        for d in self.doorways:
            half_w, half_t = 0.5 * d.width, 0.5 * self.walls[0].thickness + extra
            cx, cy = d.center
            if d.axis == "x":
                out.append(shapely_box(cx - half_w, cy - half_t, cx + half_w, cy + half_t))
            else:
                out.append(shapely_box(cx - half_t, cy - half_w, cx + half_t, cy + half_w))
        return out

    def doorway_clearances(self, reach: float = 1.0) -> list[Polygon]:
        """Zones on both sides of each doorway that furniture must leave free (door swing, passage)."""
        out = []
        for d in self.doorways:
            half_w = 0.5 * d.width + 0.1
            cx, cy = d.center
            if d.axis == "x":
                out.append(shapely_box(cx - half_w, cy - reach, cx + half_w, cy + reach))
            else:
                out.append(shapely_box(cx - reach, cy - half_w, cx + reach, cy + half_w))
        return out


def make_layout(rng: np.random.Generator, categories: list[str], ids: callable, config: LayoutConfig) -> Layout:
    """Rooms for `categories` (in any order) with walls and doorways. `ids()` yields fresh node ids."""
    n = len(categories)
    t = config.wall_thickness
    counts = [math.ceil(n / 2), n // 2]
    widths0 = rng.uniform(*config.room_width, counts[0])
    total_w = float(widths0.sum())
    rows_w = [list(widths0)]
    if counts[1]:
        share = rng.uniform(0.8, 1.2, counts[1])
        rows_w.append(list(share / share.sum() * total_w))
    depths = [float(rng.uniform(*config.room_depth)) for _ in rows_w]

    cells: list[tuple[int, float, float, float, float]] = []  # (row, x0, y0, x1, y1)
    y = 0.0
    for row, (ws, dep) in enumerate(zip(rows_w, depths, strict=True)):
        x = 0.0
        for w in ws:
            cells.append((row, x, y, x + w, y + dep))
            x += w
        y += dep
    total_d = y

    # The living room takes the largest cell; the rest are shuffled.
    order = sorted(range(n), key=lambda i: -(cells[i][3] - cells[i][1]) * (cells[i][4] - cells[i][2]))
    cats = list(categories)
    rng.shuffle(cats)
    if "livingroom" in cats:
        cats.remove("livingroom")
        cats.insert(0, "livingroom")
    assignment = dict(zip(order, cats, strict=True))
    rooms = []
    for i, (_, x0, y0, x1, y1) in enumerate(cells):
        rid = ids()
        rooms.append(RoomSpec(rid, assignment[i], Rect(x0 + t / 2, y0 + t / 2, x1 - t / 2, y1 - t / 2), ids()))

    walls = [
        WallSpec((0.0, 0.0), (total_w, 0.0), t, config.wall_height),
        WallSpec((0.0, total_d), (total_w, total_d), t, config.wall_height),
        WallSpec((0.0, 0.0), (0.0, total_d), t, config.wall_height),
        WallSpec((total_w, 0.0), (total_w, total_d), t, config.wall_height),
    ]
    if counts[1]:
        walls.append(WallSpec((0.0, depths[0]), (total_w, depths[0]), t, config.wall_height))
    for _row, x0, y0, _x1, y1 in cells:
        if x0 > 1e-9:
            walls.append(WallSpec((x0, y0), (x0, y1), t, config.wall_height))

    # Adjacencies: (i, j, axis, fixed coordinate, lo, hi) along the shared wall.
    adjacent = []
    for i, a in enumerate(cells):
        for j, b in enumerate(cells[i + 1 :], start=i + 1):
            if a[0] == b[0] and abs(a[3] - b[1]) < 1e-9:
                adjacent.append((i, j, "y", a[3], a[2], a[4]))
            elif a[0] != b[0] and abs(a[4] - b[2]) < 1e-9:
                lo, hi = max(a[1], b[1]), min(a[3], b[3])
                if hi - lo >= config.doorway_width + 2 * config.corner_clearance:
                    adjacent.append((i, j, "x", a[4], lo, hi))
    chosen = _random_spanning_tree(rng, n, adjacent, config.extra_doorway_probability)
    doorways = []
    for i, j, axis, fixed, lo, hi in chosen:
        margin = config.corner_clearance + 0.5 * config.doorway_width
        s = float(rng.uniform(lo + margin, hi - margin))
        center = (s, fixed) if axis == "x" else (fixed, s)
        doorways.append(DoorwaySpec((rooms[i].id, rooms[j].id), center, config.doorway_width, axis))
    return Layout(rooms, walls, doorways)


def _random_spanning_tree(rng: np.random.Generator, n: int, edges: list, extra_p: float) -> list:
    """Kruskal over randomly ordered edges; unused edges join with probability `extra_p`."""
    parent = list(range(n))

    def find(a: int) -> int:
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    chosen = []
    for k in rng.permutation(len(edges)):
        e = edges[k]
        ra, rb = find(e[0]), find(e[1])
        if ra != rb:
            parent[ra] = rb
            chosen.append(e)
        elif rng.random() < extra_p:
            chosen.append(e)
    if len({find(i) for i in range(n)}) != 1:
        raise RuntimeError("room adjacency graph is disconnected; widen the room size ranges")
    return chosen
