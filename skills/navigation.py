"""Base navigation: goal poses, grid path planning (scikit-image MCP) and trajectory tracking.

The path planner is scikit-image's minimum-cost-path search over the inflated occupancy grid;
the grid path is shortened by line-of-sight checks and tracked with the base's position
actuators at a bounded speed while the controller watches for hard contacts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage
from skimage.graph import route_through_array

from skills.occupancy import OccupancyGrid
from skills.results import FailureKind, SkillFailure


@dataclass(frozen=True)
class NavConfig:
    speed: float = 0.7  # m/s along the path
    yaw_rate: float = 1.5  # rad/s
    goal_tolerance: float = 0.05  # m, base position error accepted at the goal
    yaw_tolerance: float = 0.08  # rad
    escape_radius: float = 0.4  # m searched for a free start cell when the robot stands close to furniture
    approach_radii: tuple[float, ...] = (0.3, 0.4, 0.55, 0.75)  # m, base centre to the furniture's nearest face
    dock_speed: float = 0.25  # m/s for the last straight move into a pose close to furniture
    lateral_step: float = 0.15  # m between candidate base poses along a face of the furniture


@dataclass(frozen=True)
class BasePose:
    x: float
    y: float
    yaw: float

    @property
    def xy(self) -> np.ndarray:
        return np.array([self.x, self.y])


def wrap(angle: float) -> float:
    return math.remainder(angle, 2 * math.pi)


def nearest_free(grid: OccupancyGrid, xy, radius: float) -> np.ndarray | None:
    """The free cell closest to `xy` within `radius` (m), or None."""
    ij = np.array(grid.to_cell(xy))
    r = int(np.ceil(radius / grid.config.resolution))
    lo = np.maximum(ij - r, 0)
    hi = np.minimum(ij + r + 1, grid.shape)
    window = grid.free[lo[0] : hi[0], lo[1] : hi[1]]
    cells = np.argwhere(window)
    if len(cells) == 0:
        return None
    cells = cells + lo
    best = cells[np.argmin(np.linalg.norm(cells - ij, axis=1))]
    if np.linalg.norm(best - ij) * grid.config.resolution > radius:
        return None
    return grid.to_world(best)


def escape_point(grid: OccupancyGrid, pose: BasePose, radius: float = 0.8, step: float = 0.03) -> np.ndarray | None:
    """The nearest free cell (within `radius`, m) that the base can slide to in a straight line
    without turning, its footprint clear of obstacles once it is 0.1 m under way (it may start
    pressed against furniture or a door leaf). None when there is no such cell."""
    ij = np.array(grid.to_cell(pose.xy))
    r = int(np.ceil(radius / grid.config.resolution))
    lo, hi = np.maximum(ij - r, 0), np.minimum(ij + r + 1, grid.shape)
    cells = np.argwhere(grid.free[lo[0] : hi[0], lo[1] : hi[1]]) + lo
    dist = np.linalg.norm(cells - ij, axis=1) * grid.config.resolution
    for k in np.argsort(dist):
        if dist[k] > radius:
            break
        goal = grid.to_world(cells[k])
        ahead = np.arange(0.1, dist[k] + 1e-9, step)
        direction = (goal - pose.xy) / max(dist[k], 1e-9)
        if all(grid.footprint_free(*(pose.xy + direction * d), pose.yaw, grid.config.base_half) for d in ahead):
            return goal
    return None


def plan_path(grid: OccupancyGrid, start, goal, config: NavConfig, start_yaw: float | None = None) -> list[np.ndarray]:
    """Waypoints (world xy) from start to goal; raises PATH_BLOCKED when the goal is unreachable.

    A start off the free floor (close to furniture) is left first by a straight slide to
    `escape_point` when `start_yaw` is known, else to the nearest free cell.
    When the grid inflated by the robot's full radius has no route, a second search uses the
    tighter `tight_radius` (the base then squeezes past open doors; contact is still monitored).
    When the robot stands in a pocket cut off from the rest of the house even at that radius
    (a door it has just pulled open walled it in), a last search at `pocket_radius` leads out of
    it, to a goal in the rest of the house only (`pocket_exit`)."""
    try:
        return _plan_path(grid, start, goal, config, start_yaw)
    except SkillFailure:
        out = pocket_exit(grid, start, config, start_yaw)
        if out is None or not out.house[grid.to_cell(goal)]:
            raise
        return _plan_path(out.grid, start, goal, config, start_yaw)


def _plan_path(grid: OccupancyGrid, start, goal, config: NavConfig, start_yaw: float | None = None) -> list[np.ndarray]:
    start, goal = np.asarray(start, float), np.asarray(goal, float)
    s = start if grid.is_free(start) else None
    if s is None and start_yaw is not None:
        s = escape_point(grid, BasePose(float(start[0]), float(start[1]), start_yaw))
    if s is None:
        s = nearest_free(grid, start, config.escape_radius)
    if s is None:
        raise SkillFailure(FailureKind.PATH_BLOCKED, "navigate", "the robot is boxed in and cannot move its base")
    if not grid.is_free(goal):
        if grid.config.robot_radius > grid.config.tight_radius and grid.relaxed(grid.config.tight_radius).is_free(goal):
            return _plan_path(grid.relaxed(grid.config.tight_radius), start, goal, config, start_yaw)  # into a narrow gap
        raise SkillFailure(FailureKind.PATH_BLOCKED, "navigate", "no free floor at the goal")
    if grid.segment_free(s, goal):
        pts = [s, goal]
    else:
        try:
            path, cost = route_through_array(grid.cost_map(), grid.to_cell(s), grid.to_cell(goal), fully_connected=True, geometric=True)
        except ValueError:  # scikit-image found no path at all
            path, cost = [], np.inf
        if not np.isfinite(cost):
            tight = grid.relaxed(grid.config.tight_radius)
            if grid.config.robot_radius > grid.config.tight_radius and tight.is_free(goal):  # squeeze through (open doors)
                return _plan_path(tight, start, goal, config, start_yaw)
            raise SkillFailure(FailureKind.PATH_BLOCKED, "navigate", "no collision-free path leads there")
        pts = _shortcut(grid, [s, *(grid.to_world(p) for p in path[1:-1]), goal])
    return pts if np.allclose(s, start) else [start, *pts]


def start_cell(grid: OccupancyGrid, start, config: NavConfig, start_yaw: float | None = None) -> np.ndarray | None:
    """Where `plan_path` sets out from (world xy): `start` itself when free, else the point the
    base slides or steps to first; None when the robot is boxed in."""
    start = np.asarray(start, float)
    if grid.is_free(start):
        return start
    s = escape_point(grid, BasePose(float(start[0]), float(start[1]), start_yaw)) if start_yaw is not None else None
    return s if s is not None else nearest_free(grid, start, config.escape_radius)


def tight_grid(grid: OccupancyGrid) -> OccupancyGrid:
    """`grid` with the clearance of the search through narrow gaps (`tight_radius`), where that is the smaller."""
    return grid.relaxed(grid.config.tight_radius) if grid.config.robot_radius > grid.config.tight_radius else grid


def _components(grid: OccupancyGrid) -> np.ndarray:
    """Labels (int array over the grid, 0 = occupied) of the 8-connected free floor, as the path search moves."""
    return ndimage.label(grid.free, structure=np.ones((3, 3), dtype=bool))[0]


def _start_labels(labels: np.ndarray, grids: list[OccupancyGrid], start, config: NavConfig, start_yaw: float | None) -> set[int]:
    starts = [(g, start_cell(g, start, config, start_yaw)) for g in grids]
    return {int(labels[g.to_cell(s)]) for g, s in starts if s is not None} - {0}


def _largest(labels: np.ndarray) -> int:
    """The label of the largest free region (0 when there is none)."""
    sizes = np.bincount(labels.ravel())
    sizes[0] = 0
    return int(np.argmax(sizes))


def house_floor(grid: OccupancyGrid) -> np.ndarray:
    """Bool mask over the grid of the rest of the house: the largest region of floor free at the
    grid's `tight_radius`, the one `pocket_exit` leads back to."""
    labels = _components(tight_grid(grid))
    house = _largest(labels)
    return labels == house if house else np.zeros(grid.shape, dtype=bool)


@dataclass(frozen=True)
class PocketExit:
    grid: OccupancyGrid  # the grid at `pocket_radius`, to plan the way out on
    house: np.ndarray  # bool mask: the floor, free at `tight_radius`, of the rest of the house


def pocket_exit(grid: OccupancyGrid, start, config: NavConfig, start_yaw: float | None = None) -> PocketExit | None:
    """The way out of a pocket: when the robot stands on floor cut off, at `tight_radius`, from
    the largest free region of the house (the rest of the house), but joined to it at the grid's
    `pocket_radius` (a gap the base passes lengthwise). None when it stands in the house already,
    or no such gap leads out."""
    tight = tight_grid(grid)
    labels = _components(tight)
    house = _largest(labels)
    if house == 0 or house in _start_labels(labels, [grid, tight], start, config, start_yaw):
        return None
    narrow = grid.relaxed(min(grid.config.pocket_radius, tight.config.robot_radius))
    wide = _components(narrow)
    joined = set(np.unique(wide[labels == house])) - {0}
    if not joined & _start_labels(wide, [narrow], start, config, start_yaw):
        return None
    return PocketExit(narrow, labels == house)


def reachable_region(grid: OccupancyGrid, start, config: NavConfig, start_yaw: float | None = None) -> np.ndarray | None:
    """Boolean mask over the grid of the cells joined to where the robot sets out, through floor
    free at the grid's `tight_radius` (and the rest of the house, when `pocket_exit` leads there):
    every goal `plan_path` can reach lies in it, so poses in a pocket cut off from the robot
    (behind an open door, say) can be dropped before any is tried. None when the robot is boxed
    in (then nothing is dropped)."""
    tight = tight_grid(grid)
    labels = _components(tight)
    seeds = _start_labels(labels, [grid, tight], start, config, start_yaw)
    if not seeds:
        return None
    region = np.isin(labels, list(seeds))
    out = pocket_exit(grid, start, config, start_yaw)
    return region | out.house if out is not None else region


def can_dock_from(region: np.ndarray | None, grid: OccupancyGrid, pose: BasePose) -> bool:
    """Whether `pose` has a staging point (`staging_point`) inside `region` (any, when None)."""
    stage = staging_point(grid, pose)
    return stage is not None and (region is None or bool(region[grid.to_cell(stage)]))


def _shortcut(grid: OccupancyGrid, pts: list[np.ndarray]) -> list[np.ndarray]:
    """Greedy line-of-sight shortening of a grid path."""
    out = [pts[0]]
    i = 0
    while i < len(pts) - 1:
        j = len(pts) - 1
        while j > i + 1 and not grid.segment_free(pts[i], pts[j]):
            j -= 1
        out.append(pts[j])
        i = j
    return out


def approach_poses(
    grid: OccupancyGrid, lo: np.ndarray, hi: np.ndarray, config: NavConfig, current: BasePose, target: np.ndarray | None = None
) -> list[BasePose]:
    """Base poses facing each side of a box (world xy bounds lo..hi), at several distances and
    lateral offsets, whose footprint is clear and which can be docked into from free space.

    Sorted so those nearest to `target` (default: the robot) come first; poses that can only be
    docked into through a narrow gap come after all the others."""
    poses, squeezed = [], []
    for axis in (0, 1):
        other = 1 - axis
        span = (
            np.arange(lo[other], hi[other] + 1e-9, config.lateral_step)
            if hi[other] - lo[other] > config.lateral_step
            else [0.5 * (lo[other] + hi[other])]
        )
        for sign in (-1.0, 1.0):
            face = hi[axis] if sign > 0 else lo[axis]
            normal = np.zeros(2)
            normal[axis] = sign
            yaw = math.atan2(-normal[1], -normal[0])
            for r in config.approach_radii:
                for t in span:
                    p = np.zeros(2)
                    p[axis] = face + sign * r
                    p[other] = t
                    pose = BasePose(float(p[0]), float(p[1]), yaw)
                    if not grid.footprint_free(p[0], p[1], yaw, grid.config.base_half):
                        continue
                    if staging_point(grid, pose, squeeze=False) is not None:
                        poses.append(pose)
                    elif staging_point(grid, pose) is not None:
                        squeezed.append(pose)
    ref = current.xy if target is None else np.asarray(target[:2], float)
    key = lambda q: float(np.linalg.norm(q.xy - ref)) + 0.3 * float(np.linalg.norm(q.xy - current.xy))  # noqa: E731
    return sorted(poses, key=key) + sorted(squeezed, key=key)  # poses reached only through a narrow gap last


def staging_point(grid: OccupancyGrid, pose: BasePose, max_back: float = 0.6, squeeze: bool = True) -> np.ndarray | None:
    """A free point behind `pose` (opposite its heading) from which it can be docked in a straight
    line. With `squeeze`, where there is none, a point free at the grid's `tight_radius` (a narrow
    gap, such as between an open door and a wall, entered lengthwise) will do."""
    back = -np.array([math.cos(pose.yaw), math.sin(pose.yaw)])
    for d in np.arange(0.0, max_back + 1e-9, grid.config.resolution):
        p = pose.xy + back * d
        if grid.is_free(p):
            return p
        if not grid.footprint_free(p[0], p[1], pose.yaw, grid.config.base_half):
            break
    if squeeze and grid.config.robot_radius > grid.config.tight_radius:
        return staging_point(grid.relaxed(grid.config.tight_radius), pose, max_back, squeeze=False)
    return None


def time_parameterize(
    waypoints: list[np.ndarray], yaw0: float, yaw_goal: float | None, config: NavConfig, dt: float, can_turn=None, fits=None
):
    """Yield (x, y, yaw) references every `dt` s: turn towards each leg, drive it, turn to the goal yaw.

    `can_turn(xy, yaw_from, yaw_to)` says whether the base may turn in place there (its corners
    sweep a circle). Where it may not, beside a wall in a narrow passage, the leg is driven
    sideways without turning (the base is holonomic); and when it may not turn to `yaw_goal` at
    the goal, it turns at the last waypoint from which `fits(a, b, yaw)` says the rest of the way
    can be driven at the goal's heading."""
    pts = [np.asarray(p, float) for p in waypoints]
    headings = _leg_headings(pts, yaw0, can_turn, fits)
    early = None  # index of the waypoint where the base turns to the goal heading, when not at the goal
    if yaw_goal is not None and can_turn is not None and fits is not None and not can_turn(pts[-1], headings[-1], yaw_goal):
        for k in range(len(pts) - 2, -1, -1):
            if can_turn(pts[k], headings[k], yaw_goal) and all(fits(a, b, yaw_goal) for a, b in zip(pts[k:], pts[k + 1 :], strict=False)):
                early = k
                break
    yaw = yaw0
    for k, (pos, nxt) in enumerate(zip(pts, pts[1:], strict=False)):
        if k == early:
            yield from _turn(pos, yaw, yaw_goal, config, dt)
            yaw = yaw + wrap(yaw_goal - yaw)
        elif (early is None or k < early) and abs(wrap(headings[k + 1] - yaw)) > 1e-9:
            yield from _turn(pos, yaw, headings[k + 1], config, dt)
            yaw = yaw + wrap(headings[k + 1] - yaw)
        leg = nxt - pos
        n = max(1, int(math.ceil(float(np.linalg.norm(leg)) / (config.speed * dt))))
        for i in range(1, n + 1):
            p = pos + leg * (i / n)
            yield (float(p[0]), float(p[1]), yaw)
    if yaw_goal is not None:
        yield from _turn(pts[-1], yaw, yaw_goal, config, dt)


def _leg_headings(pts: list[np.ndarray], yaw0: float, can_turn, fits=None) -> list[float]:
    """The base's heading on arriving at each waypoint: it turns to face legs longer than 0.6 m
    where it can turn, and strafes the others. Where `fits(a, b, yaw)` says the base would not
    fit along a leg at that heading (a leg through a gap, strafed diagonally, sweeps the base's
    corners wider), it turns to the nearest of the leg's four axis headings at which it fits."""
    out, yaw = [yaw0], yaw0
    for pos, nxt in zip(pts, pts[1:], strict=False):
        leg = nxt - pos
        dist = float(np.linalg.norm(leg))
        heading = math.atan2(leg[1], leg[0])
        if dist > 0.6 and (can_turn is None or can_turn(pos, yaw, heading)):
            yaw = yaw + wrap(heading - yaw)
        if fits is not None and can_turn is not None and dist > 1e-6 and not fits(pos, nxt, yaw):
            axes = sorted((yaw + wrap(heading + k * math.pi / 2 - yaw) for k in range(4)), key=lambda a: abs(a - yaw))
            yaw = next((a for a in axes if can_turn(pos, yaw, a) and fits(pos, nxt, a)), yaw)
        out.append(yaw)
    return out


def leg_fits(grid: OccupancyGrid, a, b, yaw: float, step: float = 0.05) -> bool:
    """Whether the bare base (`base_half_tight`), held at `yaw`, stays clear along the straight leg a -> b."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    n = max(1, int(math.ceil(float(np.linalg.norm(b - a)) / step)))
    points = a + (b - a) * (np.arange(n + 1) / n)[:, None]
    return bool(grid.footprints_free(np.column_stack([points, np.full(n + 1, yaw)]), grid.config.base_half_tight).all())


def turn_is_free(grid: OccupancyGrid, xy, yaw_from: float, yaw_to: float, step: float = 0.15) -> bool:
    """Whether the base's footprint stays clear of obstacles while it turns in place at `xy`."""
    delta = wrap(yaw_to - yaw_from)
    n = max(1, int(math.ceil(abs(delta) / step)))
    yaws = yaw_from + delta * np.arange(1, n + 1) / n
    poses = np.column_stack([np.full(n, float(xy[0])), np.full(n, float(xy[1])), yaws])
    return bool(grid.footprints_free(poses, grid.config.base_half).all())


def _turn(pos, yaw: float, target: float, config: NavConfig, dt: float):
    delta = wrap(target - yaw)
    n = max(1, int(math.ceil(abs(delta) / (config.yaw_rate * dt))))
    for k in range(1, n + 1):
        yield (float(pos[0]), float(pos[1]), yaw + delta * k / n)
