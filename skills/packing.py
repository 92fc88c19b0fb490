"""How much room a placement leaves on a surface: the side of the largest free square after it.

A spot chosen only for reach (the middle of the front) can leave a small surface with no room for
the next object a task brings there: a remote control in the middle of a nightstand, and the book
after it fits on neither side. Spots that leave less than the room wanted (`wanted_room`: the
largest object the catalog puts on that furniture, with its clearance) are ranked down by how much
less, so the first object goes aside where the surface is small, and nothing changes where it is
large. The raster is in the region's own frame, at ROOM_CELL, from the obstacles' world boxes.
"""

from __future__ import annotations

import functools

import numpy as np
from scipy import ndimage

from embodied.scene.catalog import PROP_CLASSES

ROOM_CELL = 0.01  # m per raster cell
ROOM_WANTED = 0.25  # m: the most room a placement is asked to leave (a book with its clearance)
ROOM_SLACK = 0.07  # m added to the longest side of the largest object a host receives: its clearance either side, and some
ROOM_WEIGHT = 10.0  # spot score per metre of room short of ROOM_WANTED
ROOM_CANDIDATES = 20  # best-ranked spots of a large region whose room is worked out (a raster each)
ROOM_ALL_CELLS = 4000  # cells (0.4 m^2) up to which every spot's room is worked out (nightstands, shelves)


def local_boxes(lo: np.ndarray, hi: np.ndarray, center: np.ndarray, rot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World boxes (n, 2) `lo`, `hi` (xy) as (lo, hi) boxes in the region's (u, v) frame: centre
    `center` (2,) and rotation `rot` (3, 3); the bounding box of each box's turned corners."""
    corners = np.stack([np.column_stack([x, y]) for x in (lo[:, 0], hi[:, 0]) for y in (lo[:, 1], hi[:, 1])], axis=1)  # (n, 4, 2)
    uv = (corners - center[:2]) @ rot[:2, :2]
    return uv.min(axis=1), uv.max(axis=1)


def free_raster(half: np.ndarray, lo_uv: np.ndarray, hi_uv: np.ndarray) -> np.ndarray:
    """(nu, nv) bool raster of the region (half extents `half` (2,), m) with the boxes taken."""
    shape = np.maximum(1, np.floor(2 * np.asarray(half[:2], float) / ROOM_CELL).astype(int))
    free = np.ones(tuple(shape), dtype=bool)
    for a, b in zip(lo_uv, hi_uv, strict=True):
        _take(free, half, a, b)
    return free


def _take(free: np.ndarray, half: np.ndarray, lo_uv: np.ndarray, hi_uv: np.ndarray) -> None:
    """Mark the cells the box (lo_uv, hi_uv) (2,) each touches as taken, in place."""
    i0, j0 = np.floor((lo_uv + half[:2]) / ROOM_CELL).astype(int)
    i1, j1 = np.ceil((hi_uv + half[:2]) / ROOM_CELL).astype(int)
    free[max(i0, 0) : max(i1, 0), max(j0, 0) : max(j1, 0)] = False


def largest_square(free: np.ndarray) -> float:
    """Side (m) of the largest square of free cells in the raster."""
    if not free.any():
        return 0.0
    padded = np.pad(free, 1, constant_values=False)  # the region's edges bound the square too
    depth = ndimage.distance_transform_cdt(padded, metric="chessboard")
    return float(2 * int(depth.max()) - 1) * ROOM_CELL


@functools.cache
def wanted_room(host_class: str) -> float:
    """Side (m) of the free square worth leaving on furniture of class `host_class`: room for the
    largest prop class placed there (its longest side, plus ROOM_SLACK), at most ROOM_WANTED. A
    sink, which takes dishes, need not keep a book's room: asked to, it sent the last cup to the back."""
    hosted = [c for c in PROP_CLASSES.values() if host_class in c.hosts]
    longest = [2 * c.size[0] if c.shape == "cylinder" else 2 * max(c.size[0], c.size[1]) for c in hosted]
    return min(ROOM_WANTED, max(longest, default=ROOM_WANTED) + ROOM_SLACK)


def shortfall(free: np.ndarray, half: np.ndarray, lo_uv: np.ndarray, hi_uv: np.ndarray, wanted: float = ROOM_WANTED) -> float:
    """Score to add for a footprint (lo_uv, hi_uv) (2,) each placed on the raster `free`: ROOM_WEIGHT
    per metre by which the largest square left falls short of `wanted` (m)."""
    after = free.copy()
    _take(after, half, lo_uv, hi_uv)
    return ROOM_WEIGHT * max(0.0, wanted - largest_square(after))
