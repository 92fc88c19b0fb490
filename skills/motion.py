"""Motion primitives every skill is built from: joint moves, base driving, Cartesian reaching,
and choosing a base pose from which IK can reach a set of gripper poses."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import mink
import numpy as np

from embodied.scene.builder import STOW_LIFT, STOW_POSTURE
from skills.context import SkillContext
from skills.control import ROBOT_JOINTS
from skills.ik import free_run, interpolator, pose_error
from skills.navigation import (
    BasePose,
    approach_poses,
    can_dock_from,
    leg_fits,
    plan_path,
    reachable_region,
    staging_point,
    time_parameterize,
    turn_is_free,
    wrap,
)
from skills.results import FailureKind, SkillFailure

# Arm folded with the gripper pointing down just ahead of the base: a held object stays above
# the base's front edge and inside its footprint while driving.
CARRY_POSTURE: dict[str, float] = {
    "torso_lift": 0.8, "shoulder_pan": 0.0, "shoulder_lift": -1.75, "elbow": 2.5, "forearm_roll": 0.0,
    "wrist_pitch": 0.82, "wrist_roll": 0.0,
}  # fmt: skip
STOW_ARM = {"torso_lift": STOW_LIFT, **{k: v for k, v in STOW_POSTURE.items() if not k.endswith("finger")}}
JOINT_SPEED = {"torso_lift": 0.3, "default": 1.2}  # m/s, rad/s for joint-space moves


BACK_OFF_STEP = 0.02  # m between footprint checks along a back-off
IK_EVERY = 2  # control steps per IK update while following a straight gripper path
COMFORT_REACH = (0.3, 0.75)  # m, horizontal base-centre-to-target distances the arm works well at


def _settle_base(ctx: SkillContext, solutions: list[np.ndarray]) -> list[np.ndarray]:
    """Put base and lift where the plan has them for the first target, arm still folded, so the
    arm's approach starts from the right place instead of dragging the base along near furniture."""
    q = solutions[0]
    if not ctx.grid().footprint_free(float(q[0]), float(q[1]), float(q[2]), ctx.config.grid.base_half):
        return solutions  # the plan tucks the base under furniture: leave that to the whole-body motion
    fold_arm(ctx)
    c = ctx.controller
    c.monitor_collisions = True
    try:
        move_joints(ctx, {"base_x": float(q[0]), "base_y": float(q[1]), "base_yaw": float(q[2]), "torso_lift": float(q[3])},
                    "position", settle=0.1)  # fmt: skip
    finally:
        c.monitor_collisions = False
    return solutions


def front_of(ctx: SkillContext, node: int | None) -> np.ndarray | None:
    """World xy direction a fixture's front faces (None for other nodes)."""
    if node is None or ctx.world.scene.index.nodes[node].kind != "fixture":
        return None
    body = ctx.world.scene.index.nodes[node].body_id
    return ctx.world.data.xmat[body].reshape(3, 3)[:2, 1].copy()


def _comfortable(base_xy: np.ndarray, target: np.ndarray) -> bool:
    dist = float(np.linalg.norm(np.asarray(target[:2]) - base_xy))
    return COMFORT_REACH[0] <= dist <= COMFORT_REACH[1]


def move_joints(ctx: SkillContext, targets: dict[str, float], phase: str, settle: float = 0.2) -> None:
    """Interpolate the named joint targets linearly at bounded speed, then hold `settle` s."""
    c = ctx.controller
    q0 = c.targets()
    q1 = q0.copy()
    for name, value in targets.items():
        i = ROBOT_JOINTS.index(name)
        q1[i] = q0[i] + wrap(value - q0[i]) if name == "base_yaw" else value
    speeds = np.array([JOINT_SPEED.get(j, JOINT_SPEED["default"]) if not j.startswith("base") else 0.5 for j in ROBOT_JOINTS])
    duration = float(np.max(np.abs(q1 - q0) / speeds))
    n = max(1, int(math.ceil(duration / c.config.control_dt)))
    for k in range(1, n + 1):
        c.command(q0 + (q1 - q0) * (k / n))
        c.step(phase)
    c.hold(settle, phase)


def transfer(
    ctx: SkillContext,
    target: mink.SE3,
    phase: str,
    near: np.ndarray,
    avoid: frozenset[int] = frozenset(),
    fingers: float | None = None,
    orientation: bool = True,
) -> None:
    """Free-space move of the gripper to `target`: straight up (or down) to the target's height
    where the gripper is, then straight across, so the arm never sweeps through furniture below."""
    here = ctx.world.data.site_xpos[ctx.world.scene.index.robot.grasp_site_id].copy()
    goal = target.translation()
    via = np.array([here[0], here[1], max(goal[2], here[2]) + 0.03])
    if fingers is not None:
        ctx.controller.command_fingers(fingers)
    reach(ctx, mink.SE3.from_rotation_and_translation(target.rotation(), via), phase, near=near, avoid=avoid, orientation=orientation)
    reach(ctx, target, phase, near=near, avoid=avoid, orientation=orientation)


def back_out(ctx: SkillContext, poses: list[mink.SE3], phase: str, near: np.ndarray, avoid: frozenset[int] = frozenset()) -> None:
    """Retrace `poses` (the approach so far, last first) loosely, then fold the arm: the way out
    of furniture after an approach was stopped part-way."""
    for pose in poses:
        try:
            reach(ctx, pose, phase, near=near, avoid=avoid, orientation=False, tolerance=0.05, track_tolerance=0.08)
        except SkillFailure as failure:
            if failure.kind is not FailureKind.UNREACHABLE:
                raise
    fold_arm(ctx, phase)


def arm_folded(ctx: SkillContext, posture: dict[str, float], tol: float = 0.05) -> bool:
    q = ctx.controller.q()
    return all(abs(q[ROBOT_JOINTS.index(j)] - v) < tol for j, v in posture.items())


PULL_IN_BEYOND = 0.45  # m from the base's centre: a gripper further out is pulled in before the fold


def fold_arm(ctx: SkillContext, phase: str = "stow", pull_in_beyond: float = PULL_IN_BEYOND) -> None:
    """Stow the arm, or take the carry posture when holding something.

    A gripper more than `pull_in_beyond` (m) from the base's centre is first pulled back in a
    straight line above the base's front edge (with collision avoidance), so the joint-space fold
    does not sweep through furniture."""
    posture = CARRY_POSTURE if ctx.held else STOW_ARM
    if arm_folded(ctx, posture):
        return
    d = ctx.world.data
    site = d.site_xpos[ctx.world.scene.index.robot.grasp_site_id].copy()
    base = ctx.base_pose()
    heading = np.array([math.cos(base.yaw), math.sin(base.yaw)])
    if float(np.linalg.norm(site[:2] - base.xy)) > pull_in_beyond:
        rot = d.site_xmat[ctx.world.scene.index.robot.grasp_site_id].reshape(3, 3).copy()
        home = np.array([*(base.xy + heading * 0.3), float(np.clip(site[2] + 0.05, 0.7, 1.3))])
        try:
            reach(ctx, mink.SE3.from_rotation_and_translation(mink.SO3.from_matrix(rot), home), phase, near=site,
                  orientation=False, tolerance=0.05, track_tolerance=0.08)  # fmt: skip
        except SkillFailure as failure:
            if failure.kind is not FailureKind.UNREACHABLE:
                raise
    move_joints(ctx, posture, phase, settle=0.1)


def back_off(ctx: SkillContext, distance: float, phase: str, leaving: frozenset[int] = frozenset()) -> float:
    """Slide the base straight back (against its heading, yaw held) by up to `distance` (m), as far
    as its footprint stays clear of all but the bodies it is `leaving` (the base moves away from
    them); returns how far it went. The arm keeps its posture: the hand comes away with the base."""
    c = ctx.controller
    here = ctx.base_pose()
    back = -np.array([math.cos(here.yaw), math.sin(here.yaw)])
    steps = np.arange(BACK_OFF_STEP, distance + 1e-9, BACK_OFF_STEP)
    poses = np.column_stack([here.x + back[0] * steps, here.y + back[1] * steps, np.full(len(steps), here.yaw)])
    run = free_run(steps, ctx.base_free_without(leaving)(poses)) if len(steps) else 0.0
    if run <= 0.0:
        return 0.0
    start = c.targets()[:2].copy()
    n = max(1, int(math.ceil(run / (ctx.config.nav.dock_speed * c.config.control_dt))))
    for k in range(1, n + 1):
        q = c.targets()
        q[0:2] = start + back * run * (k / n)
        c.command(q)
        c.step(phase)
    return run


def drive_base(ctx: SkillContext, goal: BasePose, phase: str = "navigate", face_goal: bool = True) -> None:
    """Plan a base path to `goal` and track it; COLLISION on hard contact, PATH_BLOCKED if none."""
    c, cfg = ctx.controller, ctx.config
    fold_arm(ctx)
    start = ctx.base_pose()
    grid = ctx.grid()
    dock = None
    if not grid.is_free(goal.xy):  # close to furniture: drive to a staging point, then dock straight in
        dock = staging_point(grid, goal)
        if dock is None:
            raise SkillFailure(FailureKind.PATH_BLOCKED, phase, "there is no room for the robot's base there")
    waypoints = plan_path(grid, start.xy, goal.xy if dock is None else dock, cfg.nav, start.yaw)
    c.monitor_collisions = True
    try:
        if len(waypoints) > 2 and not grid.is_free(start.xy):  # boxed in: slide out to free floor without turning first
            slow = dataclasses.replace(cfg.nav, speed=cfg.nav.dock_speed)
            for x, y, _ in time_parameterize([waypoints[0], waypoints[1]], start.yaw, None, slow, c.config.control_dt):
                q = c.targets()
                q[0:2] = (x, y)
                c.command(q)
                c.step(phase)
            waypoints = waypoints[1:]
        can_turn = lambda xy, a, b: turn_is_free(grid, xy, a, b)  # noqa: E731
        fits = lambda a, b, yaw: leg_fits(grid, a, b, yaw)  # noqa: E731
        goal_yaw = goal.yaw if face_goal else None
        for x, y, yaw in time_parameterize(waypoints, start.yaw, goal_yaw, cfg.nav, c.config.control_dt, can_turn, fits):
            q = c.targets()
            q[0:3] = (x, y, yaw)
            c.command(q)
            c.step(phase)
        if dock is not None:  # turn to the final heading in free space, then slide straight in
            slow = dataclasses.replace(cfg.nav, speed=cfg.nav.dock_speed)
            for x, y, yaw in time_parameterize([dock, dock], c.targets()[2], goal.yaw, slow, c.config.control_dt):
                q = c.targets()
                q[0:3] = (x, y, yaw)
                c.command(q)
                c.step(phase)
            for x, y, yaw in time_parameterize([dock, goal.xy], c.targets()[2], None, slow, c.config.control_dt):
                q = c.targets()
                q[0:3] = (x, y, yaw)
                c.command(q)
                c.step(phase)
        for _ in range(100):  # let the base settle on the goal
            here = ctx.base_pose()
            target = c.targets()
            if np.linalg.norm(here.xy - target[:2]) < cfg.nav.goal_tolerance and abs(wrap(here.yaw - target[2])) < cfg.nav.yaw_tolerance:
                break
            c.step(phase)
        else:
            raise SkillFailure(FailureKind.COLLISION, phase, "the base was pushed off its path and could not reach the goal")
    finally:
        c.monitor_collisions = False


def reach(
    ctx: SkillContext,
    target: mink.SE3,
    phase: str,
    speed: float | None = None,
    orientation: bool = True,
    near: np.ndarray | None = None,
    avoid: frozenset[int] = frozenset(),
    track_tolerance: float = 0.025,
    fingers: float | None = None,
    tolerance: float | None = None,
) -> None:
    """Move the grasp site along a straight line to `target` with whole-body IK under physics.

    Raises UNREACHABLE when IK cannot converge within tolerance or the arm cannot follow it.
    """
    c, ik, cfg = ctx.controller, ctx.ik, ctx.config
    speed = speed or cfg.reach_speed
    dt = c.config.control_dt
    c.timed_ik(ik.begin, c.q(), near, avoid)
    start = ik.site_pose()
    dist, rot = pose_error(start, target)
    n = max(1, int(math.ceil(max(dist / speed, rot / 1.2) / dt)))
    if fingers is not None:
        c.command_fingers(fingers)
    along = interpolator(start, target)
    for k in range(1, n + 1):
        if k % IK_EVERY == 0 or k == n:  # IK at half the control rate; the joint servos interpolate
            waypoint = along(k / n)
            c.timed_ik(ik.solve, waypoint, IK_EVERY * dt, 1, orientation)
            _command_arm(ctx)
        c.step(phase)
    for _ in range(int(1.5 / dt)):  # converge and let the arm catch up
        c.timed_ik(ik.solve, target, dt, 1, orientation)
        _command_arm(ctx)
        c.step(phase)
        if ik.converged(target, orientation, tolerance) and site_error(ctx, target) < track_tolerance:
            return
    if not ik.converged(target, orientation, tolerance) and not _solve_offline(ctx, target, phase, orientation, near, avoid, tolerance):
        pos, ang = pose_error(ik.site_pose(), target)
        raise SkillFailure(FailureKind.UNREACHABLE, phase, "the arm cannot reach the required pose", ik_error_m=pos, ik_error_rad=ang)
    if site_error(ctx, target) < track_tolerance:
        return
    held = frozenset({ctx.held.node_id}) if ctx.held else frozenset()
    blockers = c.touched_nodes(held)
    by = f" by {{node:{blockers[0]}}}" if blockers else ""
    raise SkillFailure(
        FailureKind.UNREACHABLE, phase, f"the arm was stopped{by} before it reached the required pose",
        tracking_error_m=site_error(ctx, target), touching=blockers,
    )  # fmt: skip


def _solve_offline(ctx: SkillContext, target: mink.SE3, phase: str, orientation: bool, near, avoid, tolerance) -> bool:
    """The online IK (one iteration per step) got stuck: solve from the current state with many
    iterations, then move the joints there in joint space. True when the arm got there."""
    c, ik = ctx.controller, ctx.ik
    c.timed_ik(ik.begin, c.q(), near, avoid)
    for _ in range(40):
        c.timed_ik(ik.solve, target, 0.05, 10, orientation)
        if ik.converged(target, orientation, tolerance):
            break
    else:
        return False
    goal = ik.q_robot()[:10]
    start = c.targets()[:10].copy()
    n = max(1, int(math.ceil(float(np.abs(goal - start).max()) / (0.6 * c.config.control_dt))))
    for k in range(1, n + 1):
        q = c.targets()
        q[:10] = start + (goal - start) * (k / n)
        c.command(q)
        c.step(phase)
    c.hold(0.5, phase)
    return True


def _command_arm(ctx: SkillContext) -> None:
    q = ctx.controller.targets()
    q[:10] = ctx.ik.q_robot()[:10]
    ctx.controller.command(q)


def site_error(ctx: SkillContext, target: mink.SE3) -> float:
    site = ctx.world.data.site_xpos[ctx.world.scene.index.robot.grasp_site_id]
    return float(np.linalg.norm(site - target.translation()))


@dataclasses.dataclass(frozen=True)
class ReachRequest:
    """What `position_for` must make reachable, and where the robot may stand for it.

    `lo`, `hi` bound (world xy) the furniture the robot works at; candidate base poses face it.
    `targets` is a list of gripper poses, or a function of the base's xy position returning one
    (approach poses that depend on where the robot stands). `facing` (world direction) keeps the
    base at least `facing_margin` (m) on that side of `near` (in front of a handle's face).
    Base positions within 0.2 m of one in `exclude` (where an earlier attempt failed) are skipped,
    and so are those more than `max_path` (m) of driving away.
    """

    targets: list | Callable[[np.ndarray], list]  # gripper poses, or a function of the base's (2,) xy giving them
    lo: np.ndarray  # (2,) world xy, m
    hi: np.ndarray  # (2,) world xy, m
    near: np.ndarray  # (3,) the point worked at, world, m
    avoid: frozenset[int] = frozenset()  # geoms the arm may touch
    orientation: bool = True  # IK matches the gripper's orientation too
    what: str = "{0}"  # how the failure sentence names what was out of reach
    host: int | None = None  # the furniture worked at (its front is preferred; the sentence names it)
    max_candidates: int = 12  # base poses tried
    facing: np.ndarray | None = None
    facing_margin: float = 0.15  # m
    exclude: tuple[np.ndarray, ...] = ()
    max_path: float = math.inf  # m


def position_for(ctx: SkillContext, request: ReachRequest) -> list[np.ndarray]:
    """Make sure IK can reach every target of `request`: from here, or after driving to a better
    base pose. Returns the IK joint solutions for the targets from the final base pose."""
    r = request
    targets, lo, hi, near, avoid, orientation, host = r.targets, r.lo, r.hi, r.near, r.avoid, r.orientation, r.host
    facing, facing_margin, exclude, max_path = r.facing, r.facing_margin, r.exclude, r.max_path
    c, ik = ctx.controller, ctx.ik
    q = c.q()

    def allowed(xy: np.ndarray) -> bool:
        side = facing is None or float(np.dot(xy - near[:2], np.asarray(facing[:2]))) > facing_margin
        return side and all(float(np.linalg.norm(xy - e[:2])) > 0.2 for e in exclude)

    def good(xy: np.ndarray) -> bool:
        return allowed(xy) and _comfortable(xy, near)

    targets_at = targets if callable(targets) else (lambda _xy: targets)
    here = ctx.base_pose()
    ahead = float(
        np.dot([math.cos(here.yaw), math.sin(here.yaw)], (near[:2] - here.xy) / max(float(np.linalg.norm(near[:2] - here.xy)), 1e-9))
    )
    if good(here.xy) and ahead > math.cos(math.radians(60)):  # work from here only if the target is ahead
        solutions = c.timed_ik(ik.plan, q, targets_at(ctx.base_pose().xy), near, avoid, orientation=orientation)
        if solutions:
            return _settle_base(ctx, solutions)
    grid = ctx.grid()
    posture = CARRY_POSTURE if ctx.held else STOW_ARM
    region = reachable_region(grid, here.xy, ctx.config.nav, here.yaw)  # poses in pockets cut off from the robot are dropped
    poses = [p for p in approach_poses(grid, lo, hi, ctx.config.nav, here, target=near) if allowed(p.xy) and can_dock_from(region, grid, p)]
    front = front_of(ctx, host)
    center, half = 0.5 * (lo + hi), 0.5 * float(np.abs(hi - lo) @ np.abs(front)) if front is not None else 0.0
    # Comfortable reach first, then (furniture is used from its front) poses in front; a pose at the
    # edge of the arm's reach is still tried when nothing nearer is free: IK decides.
    poses.sort(key=lambda p: (not _comfortable(p.xy, near), front is not None and float(np.dot(p.xy - center, front)) <= half))
    for pose in poses[: r.max_candidates]:
        trial = q.copy()
        trial[0:3] = (pose.x, pose.y, q[2] + wrap(pose.yaw - q[2]))
        for j, v in posture.items():
            trial[ROBOT_JOINTS.index(j)] = v
        if c.timed_ik(ik.plan, trial, targets_at(pose.xy), near, avoid, orientation=orientation):
            try:
                path = plan_path(grid, ctx.base_pose().xy, staging_point(grid, pose), ctx.config.nav, ctx.base_pose().yaw)
            except SkillFailure:
                continue
            if sum(float(np.linalg.norm(b - a)) for a, b in zip(path, path[1:], strict=False)) > max_path:
                continue
            drive_base(ctx, pose, phase="reposition")
            solutions = c.timed_ik(ik.plan, c.q(), targets_at(ctx.base_pose().xy), near, avoid, orientation=orientation)
            if solutions:
                return _settle_base(ctx, solutions)
    where = f" from any base pose near {{node:{host}}}" if host is not None else ""
    raise SkillFailure(FailureKind.UNREACHABLE, "plan", f"the arm cannot reach {r.what}{where}")
