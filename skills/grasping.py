"""GRAB: approach, close the fingers physically, assist with a weld only once both fingers touch
the object and it lies between them, lift, and verify the hold.

Three grasp modes. `top`: the gripper points down and closes across the prop's narrow horizontal
axis (props on surfaces and in drawers). `tilted`: the same, with the gripper leaning
`TILTED_GRASP` away from the robot, for props at the edge of the arm's reach; the object is held,
carried and placed as in a top grasp, leaning the same way. `front`: the gripper points
horizontally into a cabinet, fridge or microwave and closes across the prop from the side.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mink
import numpy as np

from embodied.scene.catalog import prop_class
from embodied.scene.validate import MAX_GRASP_WIDTH
from embodied.state.readout import world_aabb
from skills.context import HeldObject, SkillContext
from skills.control import FINGER_OPEN
from skills.ik import se3
from skills.motion import ReachRequest, back_out, fold_arm, position_for, reach, transfer
from skills.results import FailureKind, SkillFailure

TIP_BEYOND_SITE = 0.039  # m from the grasp site to the fingertips, along the gripper's x axis
FINGER_HALF_HEIGHT = 0.014  # m, finger thickness / 2 across the gripper's z axis
PALM_BEHIND_SITE = 0.065  # m from the grasp site back to the palm's face
TOP_GRASP_HEADROOM = 0.28  # m above a prop needed to grasp it from above (gripper and wrist)
FLAT_PROP_HEIGHT = 0.04  # m; flatter props are grasped from above wherever there is headroom
FINGER_SPAN = (0.001, 0.018)  # m from a finger's opening to its inner and outer faces, along the closing axis
TILTED_GRASP = 0.5  # rad from vertical: a `tilted` top grasp leans the gripper away from the robot,
# which brings the wrist 8 cm nearer and lower (props at the back of a deep counter or a low seat)


@dataclass(frozen=True)
class GraspPlan:
    mode: str  # 'top' or 'front' (a tilted grasp is a top grasp with `tilt` > 0)
    entry: mink.SE3  # outside the furniture, level with `pre`
    pre: mink.SE3
    pinch: mink.SE3
    lift: mink.SE3
    exit: mink.SE3  # back outside the furniture after the lift
    opening: float  # per finger, m
    closing_axis: np.ndarray  # (3,) world direction the fingers close along
    avoid: frozenset[int]  # scene geoms excluded from IK collision avoidance (the support)
    tilt: float = 0.0  # rad the gripper leans from vertical in a top grasp


def top_rotation(closing_axis: np.ndarray, tilt: float = 0.0, away: np.ndarray | None = None) -> np.ndarray:
    """Gripper frame pointing down (x = -z) with the fingers closing along `closing_axis`; with
    `tilt` (rad), leaning about the closing axis so that it points down and towards `away` (xy)."""
    y = np.array([closing_axis[0], closing_axis[1], 0.0])
    y /= np.linalg.norm(y)
    w = np.array([-y[1], y[0], 0.0])  # horizontal, across the closing axis
    if away is not None and float(np.dot(w[:2], away[:2])) < 0:
        w = -w
    x = np.array([0.0, 0.0, -math.cos(tilt)]) + math.sin(tilt) * w
    z = np.array([x[1] * y[2] - x[2] * y[1], x[2] * y[0] - x[0] * y[2], x[0] * y[1] - x[1] * y[0]])  # x cross y
    return np.column_stack([x, y, z])  # (written out: np.cross costs 10x more, and this runs for every spot weighed)


def front_rotation(direction: np.ndarray) -> np.ndarray:
    """Gripper frame pointing horizontally along `direction`, fingers closing horizontally."""
    x = np.array([direction[0], direction[1], 0.0])
    x /= np.linalg.norm(x)
    y = np.array([-x[1], x[0], 0.0])
    return np.column_stack([x, y, [0.0, 0.0, 1.0]])  # z = x cross y


def support_geoms(ctx: SkillContext, host: int | None, height: float, tol: float = 0.03) -> frozenset[int]:
    """Geoms of `host` whose top face is at `height` (the shelf or table top under a prop)."""
    if host is None:
        return frozenset()
    m, d = ctx.world.model, ctx.world.data
    owner = ctx.world.scene.index.body_owner
    out = set()
    for g in range(m.ngeom):
        if owner.get(int(m.geom_bodyid[g])) == host and m.geom_contype[g]:
            lo, hi = world_aabb(m, d, [g])
            if abs(hi[2] - height) < tol:
                out.add(g)
    return frozenset(out)


def outside(point: np.ndarray, toward: np.ndarray, lo: np.ndarray, hi: np.ndarray, margin: float = 0.12) -> np.ndarray:
    """`point` moved horizontally towards `toward` until it leaves the xy box lo..hi (plus margin)."""
    d = np.asarray(toward[:2], float) - point[:2]
    n = float(np.linalg.norm(d))
    if n < 1e-9:
        return point.copy()
    d /= n
    out = point.copy()
    for _ in range(60):
        if not (lo[0] - margin < out[0] < hi[0] + margin and lo[1] - margin < out[1] < hi[1] + margin):
            break
        out[:2] += d * 0.02
    return out


def host_bounds(ctx: SkillContext, host: int | None, fallback: list[int], part: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """World bounding box of a fixture's static geoms plus those of body `part` (an open drawer);
    other articulated parts (swung-open doors) are left out."""
    m, idx = ctx.world.model, ctx.world.scene.index
    geoms = fallback
    if host is not None and idx.nodes[host].kind == "fixture":
        geoms = [g for g in idx.solid_geoms(m, host) if m.body_weldid[m.geom_bodyid[g]] == 0 or int(m.geom_bodyid[g]) == part]
    return world_aabb(m, ctx.world.data, geoms)


def host_top_near(ctx: SkillContext, host: int | None, xy: np.ndarray, radius: float = 0.25) -> float:
    """Highest point of the host's geometry within `radius` (m, horizontally) of `xy`; -inf if none."""
    if host is None:
        return -float("inf")
    m, d, idx = ctx.world.model, ctx.world.data, ctx.world.scene.index
    top = -float("inf")
    for g in idx.solid_geoms(m, host):
        lo, hi = world_aabb(m, d, [g])
        if float(np.linalg.norm(np.clip(xy, lo[:2], hi[:2]) - xy)) < radius:
            top = max(top, float(hi[2]))
    return top


def gripper_sweep(center: np.ndarray, closing_axis: np.ndarray, opening: float, entry: np.ndarray, step: float = 0.01) -> np.ndarray:
    """World xy points (N, 2) under a top-down gripper as it crosses at one height from `entry`
    to above `center`: its footprint (open fingers along `closing_axis`, the palm's thickness
    across it) swept along the way."""
    u = np.asarray(closing_axis[:2], float) / max(float(np.linalg.norm(closing_axis[:2])), 1e-9)
    v = np.array([-u[1], u[0]])
    a, b = np.meshgrid(np.arange(-opening - 0.012, opening + 0.012 + 1e-9, step), np.arange(-0.035, 0.035 + 1e-9, step))
    footprint = a.reshape(-1, 1) * u + b.reshape(-1, 1) * v
    span = np.asarray(entry[:2], float) - center[:2]
    length = float(np.linalg.norm(span))
    shifts = [center[:2] + span * (t / length) for t in np.arange(0.0, length, 2 * step)] if length > 1e-6 else []
    return np.concatenate([footprint + c for c in [center[:2], *shifts]])


def fit_fingers(
    ctx: SkillContext, prop: int, center: np.ndarray, closing_axis: np.ndarray, width: float, tip_z: float
) -> tuple[float, float]:
    """(shift along `closing_axis`, opening per finger), both m, for a top grasp whose fingers come
    down to `tip_z` beside `prop` without landing on a neighbouring prop: the widest opening
    that keeps both fingers off the props around it, then, if none does, the grasp centre moved
    up to 2 cm away from them. The default (0, widest opening) when nothing fits either."""
    m, d, idx = ctx.world.model, ctx.world.data, ctx.world.scene.index
    u = np.asarray(closing_axis[:2], float) / max(float(np.linalg.norm(closing_axis[:2])), 1e-9)
    v = np.array([-u[1], u[0]])
    others = []
    for pid, binding in idx.props.items():
        if pid == prop or (ctx.held is not None and pid == ctx.held.node_id):
            continue
        lo, hi = world_aabb(m, d, binding.geom_ids)
        near = float(np.linalg.norm(np.clip(center[:2], lo[:2], hi[:2]) - center[:2])) < 0.15
        if near and hi[2] > tip_z + 0.005 and lo[2] < tip_z + 0.15:  # its top is above where the fingertips go
            others.append((lo[:2], hi[:2]))
    widest = min(FINGER_OPEN, 0.5 * width + 0.025)
    openings = np.arange(widest, 0.5 * width + 0.008 - 1e-9, -0.004)
    if not others or len(openings) == 0:  # nothing in the way, or no room to narrow (the prop is as wide as the gripper opens)
        return 0.0, widest

    def clear(shift: float, opening: float) -> bool:
        across = np.linspace(opening + FINGER_SPAN[0], opening + FINGER_SPAN[1], 5)
        a, b = np.meshgrid(across, np.linspace(-FINGER_HALF_HEIGHT, FINGER_HALF_HEIGHT, 5))
        pts = np.concatenate([center[:2] + (side * a.reshape(-1, 1) + shift) * u + b.reshape(-1, 1) * v for side in (-1.0, 1.0)])
        return not any(np.any(np.all((pts >= lo - 0.003) & (pts <= hi + 0.003), axis=1)) for lo, hi in others)

    for opening in openings:
        if clear(0.0, float(opening)):
            return 0.0, float(opening)
    narrow = float(openings[-1])
    for shift in np.arange(0.004, min(0.02, narrow - 0.5 * width - 0.003) + 1e-9, 0.004):
        for signed in (shift, -shift):
            if clear(float(signed), narrow):
                return float(signed), narrow
    return 0.0, widest


def fingers_land_on_host(
    ctx: SkillContext, host: int | None, part: int | None, center: np.ndarray, closing_axis: np.ndarray, opening: float, tip_z: float
) -> bool:
    """True when a top grasp's fingers, opened `opening` (m) each side of `center` along
    `closing_axis`, would come down to `tip_z` on the host's own geometry (a drawer's side wall
    a few cm from the prop) instead of beside the prop."""
    if host is None or ctx.world.scene.index.nodes[host].kind != "fixture":
        return False
    m, d, idx = ctx.world.model, ctx.world.data, ctx.world.scene.index
    u = np.asarray(closing_axis[:2], float) / max(float(np.linalg.norm(closing_axis[:2])), 1e-9)
    v = np.array([-u[1], u[0]])
    a, b = np.meshgrid(
        np.linspace(opening + FINGER_SPAN[0], opening + FINGER_SPAN[1], 5), np.linspace(-FINGER_HALF_HEIGHT, FINGER_HALF_HEIGHT, 5)
    )
    pts = np.concatenate([center[:2] + side * a.reshape(-1, 1) * u + b.reshape(-1, 1) * v for side in (-1.0, 1.0)])  # (50, 2)
    for g in idx.solid_geoms(m, host):
        body = int(m.geom_bodyid[g])
        if m.body_weldid[body] != 0 and body != part:
            continue
        lo, hi = world_aabb(m, d, [g])
        if hi[2] > tip_z + 0.005 and np.any(np.all((pts >= lo[:2] - 0.003) & (pts <= hi[:2] + 0.003), axis=1)):
            return True
    return False


def props_top_under(ctx: SkillContext, points: np.ndarray, skip: int) -> float:
    """Highest top (m) of the props other than `skip` and the held one above any of the world xy
    `points` (N, 2), within 1 cm; -inf if none. A tall box between the robot and a small prop
    would otherwise be knocked over by the fingers crossing to it."""
    m, d, idx = ctx.world.model, ctx.world.data, ctx.world.scene.index
    held = ctx.held.node_id if ctx.held is not None else None
    top = -float("inf")
    for pid, binding in idx.props.items():
        if pid in (skip, held):
            continue
        lo, hi = world_aabb(m, d, binding.geom_ids)
        if hi[2] > top and np.any(np.all((points >= lo[:2] - 0.01) & (points <= hi[:2] + 0.01), axis=1)):
            top = float(hi[2])
    return top


def host_top_under(ctx: SkillContext, host: int | None, points: np.ndarray) -> float:
    """Highest point (m) of the host's geometry above any of the world xy `points` (N, 2); -inf if none."""
    if host is None:
        return -float("inf")
    m, d, idx = ctx.world.model, ctx.world.data, ctx.world.scene.index
    top = -float("inf")
    for g in idx.solid_geoms(m, host):
        lo, hi = world_aabb(m, d, [g])
        if hi[2] > top and np.any(np.all((points >= lo[:2]) & (points <= hi[:2]), axis=1)):
            top = float(hi[2])
    return top


def plan_grasp(
    ctx: SkillContext, prop: int, host: int | None, mode: str, part: int | None = None, region=None, base_xy: np.ndarray | None = None
) -> GraspPlan:
    """Gripper poses for grasping `prop` in `mode`, for a robot standing at `base_xy` (default: now)."""
    m, d, idx = ctx.world.model, ctx.world.data, ctx.world.scene.index
    binding = idx.props[prop]
    cls = prop_class(idx.nodes[prop].class_name)
    lo, hi = world_aabb(m, d, binding.geom_ids)
    center = 0.5 * (lo + hi)
    bottom, height = float(lo[2]), float(hi[2] - lo[2])
    rot = d.xmat[binding.body_id].reshape(3, 3)
    hx, hy = cls.half_xy
    narrow = rot[:, 0] if hx <= hy else rot[:, 1]
    robot_xy = ctx.base_pose().xy if base_xy is None else np.asarray(base_xy, float)
    to_prop = center[:2] - robot_xy
    to_prop /= max(np.linalg.norm(to_prop), 1e-9)
    width = 2 * min(hx, hy)
    z = bottom + max(TIP_BEYOND_SITE + 0.004, 0.5 * height, height - PALM_BEHIND_SITE + 0.015)  # top grasp site height
    if cls.shape == "cylinder" or (cls.shape == "mesh" and abs(hx - hy) < 1e-3):  # round: close across the reach
        narrow = np.array([-to_prop[1], to_prop[0], 0.0])
        widest = min(FINGER_OPEN, 0.5 * width + 0.025)
        tip_z = z - TIP_BEYOND_SITE
        if mode == "top" and fingers_land_on_host(ctx, host, part, center, narrow, widest, tip_z):
            along = np.array([to_prop[0], to_prop[1], 0.0])  # a wall beside it: close along the reach instead, if that is clear
            if not fingers_land_on_host(ctx, host, part, center, along, widest, tip_z):
                narrow = along
    tilt = TILTED_GRASP if mode == "tilted" else 0.0
    hlo, hhi = host_bounds(ctx, host, list(binding.geom_ids), part)
    if mode in ("top", "tilted"):
        if float(np.dot(narrow[:2], [-to_prop[1], to_prop[0]])) < 0:
            narrow = -narrow
        rotation = top_rotation(narrow, tilt, to_prop)
        shift, opening = fit_fingers(ctx, prop, center, narrow, width, z - TIP_BEYOND_SITE)
        pinch = np.array([center[0], center[1], z]) + shift * np.array([narrow[0], narrow[1], 0.0]) / np.linalg.norm(narrow[:2])
        clear_top = float(hi[2]) - z + TIP_BEYOND_SITE + 0.03  # fingertips above the prop's top
        if headroom(ctx, region, float(hi[2])) == float("inf"):  # open above: also clear the rim and the props the gripper crosses
            sweep = gripper_sweep(pinch, narrow, opening, outside(pinch, robot_xy, hlo, hhi))
            crossed = max(host_top_under(ctx, host, sweep), props_top_under(ctx, sweep, prop))
            clear_top = max(clear_top, crossed - z + TIP_BEYOND_SITE + 0.02)
        rise = max(ctx.config.pregrasp_offset, clear_top)
        pre = pinch + [0, 0, rise]
        lift = pinch + [0, 0, max(ctx.config.lift_height, rise)]  # back out over the rim it came in over
    else:
        direction = to_prop
        if cls.shape != "cylinder":  # approach along the prop axis whose perpendicular extent fits
            axes = [rot[:2, 0], -rot[:2, 0], rot[:2, 1], -rot[:2, 1]]
            widths = [2 * hy, 2 * hy, 2 * hx, 2 * hx]
            ok = [(float(np.dot(a, to_prop)), a) for a, w in zip(axes, widths, strict=True) if w <= MAX_GRASP_WIDTH]
            direction = max(ok or [(float(np.dot(a, to_prop)), a) for a in axes], key=lambda t: t[0])[1]  # too wide: try anyway
            width = 2 * hy if abs(np.dot(direction, rot[:2, 0])) > 0.7 else 2 * hx
        rotation = front_rotation(direction)
        x = rotation[:, 0]
        depth = float(np.abs(hi[:2] - lo[:2]) @ np.abs(x[:2]))  # extent along the approach
        z = bottom + max(FINGER_HALF_HEIGHT + 0.004, min(0.5 * height, 0.06))
        pinch = np.array([center[0], center[1], z]) - x * max(0.0, 0.5 * depth - PALM_BEHIND_SITE + 0.015)
        pre = pinch - x * ctx.config.pregrasp_offset
        lift = pinch + [0, 0, 0.03]
        opening = min(FINGER_OPEN, 0.5 * width + 0.025)
    avoid = support_geoms(ctx, host, bottom)
    entry = outside(pre, robot_xy, hlo, hhi)
    exit_ = outside(lift, robot_xy, hlo, hhi)
    pose = lambda p: se3(p, rotation)  # noqa: E731
    mode = "front" if mode == "front" else "top"
    return GraspPlan(mode, pose(entry), pose(pre), pose(pinch), pose(lift), pose(exit_), opening, rotation[:, 1], avoid, tilt)


def close_on(ctx: SkillContext, prop: int, plan: GraspPlan) -> None:
    """Close both fingers; require both to touch the prop with the prop between them."""
    c = ctx.controller
    body = ctx.world.scene.index.props[prop].body_id
    c.command_fingers(0.0)
    for _ in range(int(1.2 / c.config.control_dt)):
        c.step("grasp")
        left, right = ctx.finger_contacts(body)
        if left and right and np.abs(ctx.world.data.qvel[_finger_dofs(ctx)]).max() < 0.01:
            break
    left, right = ctx.finger_contacts(body)
    site = ctx.world.data.site_xpos[ctx.world.scene.index.robot.grasp_site_id]
    offset = abs(float(np.dot(ctx.world.data.xpos[body] - site, plan.closing_axis)))
    if not (left and right) or offset > 0.5 * prop_class(ctx.world.scene.index.nodes[prop].class_name).grasp_width + 0.02:
        in_the_way = [n for n in ctx.finger_props() if n != prop]  # a neighbour between a finger and the prop
        c.command_fingers(plan.opening)
        c.hold(0.3, "grasp")
        if in_the_way:
            reason = f"the gripper closed on {{node:{in_the_way[0]}}}, which is in the way of {{0}}"
            raise SkillFailure(FailureKind.GRASP_FAILED, "grasp", reason, touching=in_the_way)
        touched = "one finger" if left != right else "neither finger"
        raise SkillFailure(FailureKind.GRASP_FAILED, "grasp", f"the gripper closed but {touched} touched {{0}}")


def _finger_dofs(ctx: SkillContext) -> list[int]:
    m = ctx.world.model
    return [int(m.jnt_dofadr[m.joint(f"robot/{f}_finger").id]) for f in ("left", "right")]


def ceiling_of(ctx: SkillContext, region) -> float | None:
    """Height of the panel closing an interior from above, or None when it is open above
    (surfaces, drawers, sink basins)."""
    if region is None or region.kind != "interior":
        return None
    m, d, idx = ctx.world.model, ctx.world.data, ctx.world.scene.index
    rot = d.xmat[region.body_id].reshape(3, 3)
    center = d.xpos[region.body_id] + rot @ region.center
    ceiling = float(center[2] + region.half[2])
    probe = np.array([center[0], center[1], ceiling + 0.015])
    for g in idx.solid_geoms(m, region.node_id):
        lo, hi = world_aabb(m, d, [g])
        if np.all(lo <= probe) and np.all(probe <= hi):
            return ceiling
    return None


def headroom(ctx: SkillContext, region, top_z: float) -> float:
    """Free height (m) between `top_z` and the ceiling of an interior (inf when open above)."""
    ceiling = ceiling_of(ctx, region)
    return float("inf") if ceiling is None else ceiling - top_z


def grasp_modes(ctx: SkillContext, prop: int, region) -> list[str]:
    """Grasp modes to try, best first: 'top', then 'tilted', for props open above; inside furniture
    closed above, 'front' first (the forearm stays level), then 'top' when there is headroom for it."""
    lo, hi = world_aabb(ctx.world.model, ctx.world.data, ctx.world.scene.index.props[prop].geom_ids)
    room = headroom(ctx, region, float(hi[2]))
    if room == float("inf"):
        return ["top", "tilted"]
    if room < TOP_GRASP_HEADROOM:
        return ["front"]
    flat = float(hi[2] - lo[2]) < FLAT_PROP_HEIGHT  # a plate: fingers level with it would scrape the floor of the interior
    return ["top", "front"] if flat else ["front", "top"]


def grasp_mode(ctx: SkillContext, prop: int, region) -> str:
    """The preferred grasp mode (see `grasp_modes`)."""
    return grasp_modes(ctx, prop, region)[0]


def grab(ctx: SkillContext, prop: int) -> None:
    idx = ctx.world.scene.index
    d = ctx.world.data
    tried: list[tuple[str, np.ndarray]] = []  # (grasp mode, base position) of approaches that were stopped
    stopped: SkillFailure | None = None
    while True:
        placement = ctx.world.reader.placement_of(d, prop)
        host = placement.node_id if placement is not None else None
        part = placement.body_id if placement is not None else None
        try:
            mode, near = _position_to_grasp(ctx, prop, host, part, placement, tuple(tried))
        except SkillFailure as failure:
            if stopped is not None and failure.kind is FailureKind.UNREACHABLE:
                raise stopped from failure  # no other base pose: report why the first approach failed
            raise
        plan = plan_grasp(ctx, prop, host, mode, part, placement)  # the base may have moved: entry and exit face the robot
        try:
            transfer(ctx, plan.entry, "approach", near=near, avoid=plan.avoid, fingers=plan.opening)
            reach(ctx, plan.pre, "approach", near=near, avoid=plan.avoid)
            reach(ctx, plan.pinch, "approach", speed=ctx.config.fine_speed, near=near, avoid=plan.avoid)
            break
        except SkillFailure as failure:  # stopped on the way in: back out and try another base pose
            if failure.kind is not FailureKind.UNREACHABLE or len(tried) + 1 >= ctx.config.approach_attempts:
                raise
            tried.append((mode, ctx.base_pose().xy.copy()))
            stopped = failure
            back_out(ctx, [plan.pre, plan.entry], "approach", near=near, avoid=plan.avoid)
    close_on(ctx, prop, plan)
    body = idx.props[prop].body_id
    weld = ctx.attach(body) if ctx.config.assisted_grasp else -1
    ctx.track_held(prop)
    z0 = float(d.xpos[body][2])
    source = (host, placement.name) if placement is not None else None
    ctx.held = HeldObject(prop, weld, plan.mode, source, plan.tilt)
    reach(ctx, plan.lift, "lift", speed=ctx.config.fine_speed, near=near, avoid=plan.avoid)
    reach(ctx, plan.exit, "lift", speed=ctx.config.fine_speed, near=near, avoid=plan.avoid)
    left, right = ctx.finger_contacts(body)
    if float(d.xpos[body][2]) - z0 < 0.02 or not (left or right):
        drop_held(ctx)
        raise SkillFailure(FailureKind.GRASP_FAILED, "verify", "{0} slipped out of the gripper during the lift")
    fold_arm(ctx, "carry")
    if prop not in ctx.state().held():
        drop_held(ctx)
        raise SkillFailure(FailureKind.GRASP_FAILED, "verify", "{0} slipped out of the gripper")


def _position_to_grasp(
    ctx: SkillContext, prop: int, host, part, placement, tried: tuple[tuple[str, np.ndarray], ...]
) -> tuple[str, np.ndarray]:
    """Drive to a base pose from which IK reaches the grasp in some mode; returns the mode and the
    point the arm works near. Modes go best first, those of stopped attempts (`tried`) last, and a
    mode is not retried from a base position where it was stopped."""
    lo, hi = host_bounds(ctx, host, list(ctx.world.scene.index.props[prop].geom_ids), part)
    modes = sorted(grasp_modes(ctx, prop, placement), key=lambda m: sum(m == t for t, _ in tried))
    for k, mode in enumerate(modes):
        exclude = tuple(xy for t, xy in tried if t == mode)
        here = plan_grasp(ctx, prop, host, mode, part, placement)
        near = here.pinch.translation()

        def targets(xy: np.ndarray, mode: str = mode) -> list[mink.SE3]:
            p = plan_grasp(ctx, prop, host, mode, part, placement, base_xy=xy)
            return [p.entry, p.pre, p.pinch]

        try:
            position_for(ctx, ReachRequest(targets, lo[:2], hi[:2], near=near, avoid=here.avoid, host=host, exclude=exclude))
            return mode, near
        except SkillFailure as failure:
            if failure.kind is not FailureKind.UNREACHABLE or k == len(modes) - 1:
                raise
    raise AssertionError("grasp_modes returned no mode")


def drop_held(ctx: SkillContext, settle: float = 0.4) -> None:
    """Release the weld and open the fingers; the object falls where it is."""
    if ctx.held is None:
        return
    if ctx.held.weld_id >= 0:
        ctx.detach(ctx.held.weld_id)
    ctx.held = None
    ctx.ik.release()
    ctx.controller.command_fingers(FINGER_OPEN * 0.85)
    ctx.controller.hold(settle, "release")


def angle_between(a: np.ndarray, b: np.ndarray) -> float:
    return math.acos(float(np.clip(np.dot(a, b) / (np.linalg.norm(a) * np.linalg.norm(b)), -1.0, 1.0)))
