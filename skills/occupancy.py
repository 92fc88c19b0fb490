"""A 2-D occupancy grid from the compiled model's geometry, inflated by the robot's footprint.

Every collision geom that the base could hit (walls, fixtures, door leaves and drawers at their
current joint values, props lying on the floor) is rasterised by its world bounding box, or, for
a box turned away from the world axes (a door leaf part-way open), by its own outline. The grid
is inflated with a Euclidean distance transform: a cell is free when the robot's circumscribed
circle centred there touches nothing. Path costs grow near obstacles so paths keep clear.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import mujoco
import numpy as np
from scipy import ndimage
from scipy.spatial import ConvexHull, QhullError
from skimage.draw import line, polygon

from embodied.physics.world import World
from embodied.state.readout import geom_aabbs


@dataclass(frozen=True)
class GridConfig:
    resolution: float = 0.05  # m per cell
    robot_radius: float = 0.34  # m: the base's circumscribed radius (0.30) plus grid-rounding margin
    base_half: tuple[float, float] = (0.25, 0.22)  # m, base half extents plus a margin, for docking
    base_half_tight: tuple[float, float] = (0.235, 0.205)  # m, the bare base plus 1 cm: legs driven at one heading through a gap
    clearance_weight: float = 4.0  # extra cost near obstacles
    clearance_scale: float = 0.25  # m, decay length of that extra cost
    max_height: float = 1.9  # m, geoms entirely above this do not block the base
    prop_height: float = 0.3  # m, props lower than this (on the floor) block the base
    tight_radius: float = 0.27  # m, the clearance of a second path search through gaps too narrow for `robot_radius`
    pocket_radius: float = 0.245  # m, the clearance of a last search that only leads out of a pocket the robot stands in


class OccupancyGrid:
    """Boolean obstacle grid over the house; index [i, j] is (x, y) = origin + (i, j) * resolution."""

    def __init__(self, world: World, config: GridConfig | None = None, ignore_bodies: frozenset[int] = frozenset()):
        self.config = cfg = config or GridConfig()
        self._rect_cache: dict[tuple[float, float], tuple[np.ndarray, np.ndarray]] = {}
        ext = world.scene.spec.extent()
        self.origin = np.array([ext.xmin - 0.2, ext.ymin - 0.2])
        self.shape = (int(np.ceil((ext.width + 0.4) / cfg.resolution)), int(np.ceil((ext.depth + 0.4) / cfg.resolution)))
        occupied = np.zeros(self.shape, dtype=bool)
        m, d, idx = world.model, world.data, world.scene.index
        skip = np.zeros(m.nbody, dtype=bool)
        skip[list(idx.robot.body_ids | ignore_bodies)] = True
        is_prop = np.zeros(m.nbody, dtype=bool)
        is_prop[[p.body_id for p in idx.props.values()]] = True
        body = m.geom_bodyid
        solid = ((m.geom_contype != 0) | (m.geom_conaffinity != 0)) & ~skip[body] & (m.geom_type != mujoco.mjtGeom.mjGEOM_PLANE)
        geoms = np.flatnonzero(solid)
        lo, hi = geom_aabbs(m, d, geoms)  # (n, 3) each, all geoms at once
        low = (lo[:, 2] <= cfg.max_height) & ~(is_prop[body[geoms]] & (lo[:, 2] > cfg.prop_height))
        outlines = footprint_outlines(m, d, geoms[low])
        cells_lo = np.round((lo[low, :2] - self.origin) / cfg.resolution).astype(int)  # every cell the box touches
        cells_hi = np.round((hi[low, :2] - self.origin) / cfg.resolution).astype(int)  # (cell i spans (i -+ 0.5) * resolution)
        for (i0, j0), (i1, j1), outline in zip(cells_lo.tolist(), cells_hi.tolist(), outlines, strict=True):
            if outline is None:
                occupied[max(i0, 0) : max(i1 + 1, 0), max(j0, 0) : max(j1 + 1, 0)] = True
            else:  # a turned box (a door leaf part-way open): its own outline, not its much larger bounding box
                cells = (outline - self.origin) / cfg.resolution
                for ii, jj in (polygon(cells[:, 0], cells[:, 1], shape=self.shape), _perimeter(cells, self.shape)):
                    occupied[ii, jj] = True
        # Outside the house counts as occupied.
        inside = np.zeros(self.shape, dtype=bool)
        for rect in idx.rooms.values():
            i0, j0 = self.to_cell((rect.xmin, rect.ymin), np.floor)
            i1, j1 = self.to_cell((rect.xmax, rect.ymax), np.ceil)
            inside[i0:i1, j0:j1] = True
        for door in world.scene.spec.doorways:
            half = 0.5 * door.width
            dx, dy = (half, 0.15) if door.axis == "x" else (0.15, half)
            i0, j0 = self.to_cell((door.center[0] - dx, door.center[1] - dy), np.floor)
            i1, j1 = self.to_cell((door.center[0] + dx, door.center[1] + dy), np.ceil)
            inside[i0:i1, j0:j1] = True
        self.occupied = occupied | ~inside
        self.clearance = ndimage.distance_transform_edt(~self.occupied) * cfg.resolution  # m to the nearest obstacle
        self.free = self.clearance > cfg.robot_radius

    def relaxed(self, radius: float) -> OccupancyGrid:
        """The same obstacles with free cells `radius` (m) from them: for squeezing past an open door."""
        import copy

        out = copy.copy(self)
        out.config = dataclasses.replace(self.config, robot_radius=radius)
        out.free = self.clearance > radius
        return out

    def to_cell(self, xy, rounding=np.round) -> tuple[int, int]:
        ij = rounding((np.asarray(xy, float) - self.origin) / self.config.resolution).astype(int)
        return int(ij[0]), int(ij[1])

    def to_world(self, ij) -> np.ndarray:
        return self.origin + np.asarray(ij, float) * self.config.resolution

    def _cells(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Cells (..., 2) of world points `xy` (..., 2), and whether each lies on the grid (...)."""
        ij = np.round((xy - self.origin) / self.config.resolution).astype(int)
        return ij, (ij >= 0).all(axis=-1) & (ij[..., 0] < self.shape[0]) & (ij[..., 1] < self.shape[1])

    def in_bounds(self, ij) -> bool:
        return 0 <= ij[0] < self.shape[0] and 0 <= ij[1] < self.shape[1]

    def is_free(self, xy) -> bool:
        ij = self.to_cell(xy)
        return self.in_bounds(ij) and bool(self.free[ij])

    def clearance_at(self, xy) -> float:
        ij = self.to_cell(xy)
        return float(self.clearance[ij]) if self.in_bounds(ij) else 0.0

    def cost_map(self) -> np.ndarray:
        """Per-cell traversal cost: infinite where blocked, higher near obstacles."""
        cfg = self.config
        margin = np.maximum(self.clearance - cfg.robot_radius, 0.0)
        cost = 1.0 + cfg.clearance_weight * np.exp(-margin / cfg.clearance_scale)
        cost[~self.free] = np.inf
        return cost

    def _rectangle(self, half: tuple[float, float]) -> tuple[np.ndarray, np.ndarray]:
        key = (round(half[0], 4), round(half[1], 4))
        if key not in self._rect_cache:
            step = 0.5 * self.config.resolution
            uu, vv = np.meshgrid(np.arange(-half[0], half[0] + 1e-9, step), np.arange(-half[1], half[1] + 1e-9, step))
            self._rect_cache[key] = (uu.ravel(), vv.ravel())
        return self._rect_cache[key]

    def footprint_free(self, x: float, y: float, yaw: float, half: tuple[float, float]) -> bool:
        """True when the base rectangle (half extents along its x, y) at (x, y, yaw) covers no obstacle."""
        return bool(self.footprints_free(np.array([[x, y, yaw]], float), half)[0])

    def footprints_free(self, poses: np.ndarray, half: tuple[float, float]) -> np.ndarray:
        """`footprint_free` for many base poses (n, 3) of (x, y, yaw) at once: (n,) bool."""
        poses = np.asarray(poses, float).reshape(-1, 3)
        # A pose whose centre cell is further from every obstacle cell than any footprint point's
        # cell can be (half-diagonal plus two cell roundings) is free without looking at the points.
        centre, known = self._cells(poses[:, :2])
        far = np.zeros(len(poses), dtype=bool)
        far[known] = self.clearance[centre[known, 0], centre[known, 1]] > float(np.hypot(*half)) + self.config.resolution * np.sqrt(2)
        if far.all():
            return far
        free = far.copy()
        free[~far] = self._footprints_free_exact(poses[~far], half)
        return free

    def _footprints_free_exact(self, poses: np.ndarray, half: tuple[float, float]) -> np.ndarray:
        c, s = np.cos(poses[:, 2:3]), np.sin(poses[:, 2:3])
        uu, vv = self._rectangle(half)
        pts = np.stack([poses[:, 0:1] + c * uu - s * vv, poses[:, 1:2] + s * uu + c * vv], axis=-1)  # (n, k, 2)
        ij, on_grid = self._cells(pts)
        inside = on_grid.all(axis=1)
        free = np.zeros(len(poses), dtype=bool)
        free[inside] = ~self.occupied[ij[inside, :, 0], ij[inside, :, 1]].any(axis=1)
        return free

    def segment_free(self, a, b) -> bool:
        """True when the straight segment a -> b (world xy) stays in free cells."""
        a, b = np.asarray(a, float), np.asarray(b, float)
        n = int(np.ceil(np.linalg.norm(b - a) / (0.5 * self.config.resolution))) + 1
        ij, on_grid = self._cells(a + (b - a) * np.linspace(0.0, 1.0, n)[:, None])
        return bool(on_grid.all() and self.free[ij[:, 0], ij[:, 1]].all())


def _perimeter(cells: np.ndarray, shape: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """Grid cells (rows, cols) on the edges of the closed polygon `cells` (k, 2), within `shape`:
    `skimage.draw.polygon_perimeter`'s cells, without its clipping through matplotlib (which
    took most of the grid's build time)."""
    ij = np.round(cells).astype(int)
    edges = [line(*ij[k], *ij[(k + 1) % len(ij)]) for k in range(len(ij))]
    rr, cc = np.concatenate([e[0] for e in edges]), np.concatenate([e[1] for e in edges])
    inside = (rr >= 0) & (rr < shape[0]) & (cc >= 0) & (cc < shape[1])
    return rr[inside], cc[inside]


AXIS_ALIGNED_FILL = 0.9  # outline area over bounding-box area above which the bounding box is rasterised


def footprint_outlines(model: mujoco.MjModel, data: mujoco.MjData, geoms: np.ndarray) -> list[np.ndarray | None]:
    """For each geom, the convex outline (k, 2) (world xy, counter-clockwise) of its bounding box
    (in its own frame) seen from above, or None where that outline is its world bounding box
    (furniture square to the walls) or nearly fills it (`AXIS_ALIGNED_FILL`)."""
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)  # (8, 3)
    rot = data.geom_xmat[geoms].reshape(-1, 3, 3)
    centre = data.geom_xpos[geoms] + np.einsum("nij,nj->ni", rot, model.geom_aabb[geoms, :3])
    corners = centre[:, None, :2] + np.einsum("nij,knj->nki", rot[:, :2, :], signs[:, None, :] * model.geom_aabb[geoms, 3:][None])
    square = np.all(np.abs(np.abs(rot) - np.round(np.abs(rot))) < 1e-3, axis=(1, 2))  # turned by quarter turns only
    out: list[np.ndarray | None] = []
    for pts, exact in zip(corners, square, strict=True):
        if exact:
            out.append(None)
            continue
        span = pts.max(axis=0) - pts.min(axis=0)
        try:
            hull = ConvexHull(pts)
        except QhullError:  # flat from above: the bounding box is exact enough
            out.append(None)
            continue
        out.append(None if hull.volume >= AXIS_ALIGNED_FILL * float(span[0] * span[1]) else pts[hull.vertices])
    return out
