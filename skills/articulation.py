"""OPEN / CLOSE: grasp the handle, follow the hinge arc or the slide axis with whole-body IK,
release and retreat. Success once the joint passes `open_success_fraction` of its range (OPEN)
or is back within the CLOSED threshold (CLOSE); BLOCKED when the joint stops following."""

from __future__ import annotations

import math
from dataclasses import dataclass

import mink
import numpy as np

from embodied.scene.bindings import ArticulationBinding
from embodied.scene.geometry import JointKind
from embodied.scene.spec import Relation
from skills.context import SkillContext
from skills.grips import EDGE, EDGE_MIN_FRACTION, grip_frame, handle_frame
from skills.ik import se3
from skills.locomotion import walk_to_object
from skills.motion import ReachRequest, back_off, fold_arm, position_for, reach, transfer
from skills.results import FailureKind, SkillFailure

HANDLE_SPEED = 0.15  # m/s of the handle along its path
CLOSED_FRACTION = 0.1  # at or below this a door or drawer reads CLOSED (see ReadoutConfig)
DETOUR_LIMIT = 3.0  # m of driving to a handle before the other handle is tried
LAG_LIMIT = 0.12  # rad (hinge) or m/4 (slide) the joint may trail its reference before it counts as BLOCKED
LEAF_BACK_OFF = 0.15  # m the base steps back from a hinged leaf it has let go of
LEAF_PULL_IN = 0.3  # m from the base's centre (its front edge): see fold_arm's pull_in_beyond
GRIP_ATTEMPTS = 2  # closings on a handle or edge; a finger that pushed the part first gets another, aimed where it stopped


def _handle_velocity(ctx: SkillContext, art: ArticulationBinding, site: int, sign: float) -> np.ndarray:
    """Direction the handle moves in when the joint turns in direction `sign`."""
    d = ctx.world.data
    if art.kind == JointKind.SLIDE:
        return sign * d.xaxis[art.joint_id]
    return sign * np.cross(d.xaxis[art.joint_id], d.site_xpos[site] - d.xanchor[art.joint_id])


def _joint_path(ctx: SkillContext, art: ArticulationBinding, q_from: float, q_to: float, pos0: np.ndarray, rot0: np.ndarray):
    """Handle poses for joint values from q_from to q_to, spaced for HANDLE_SPEED."""
    d = ctx.world.data
    anchor, axis = d.xanchor[art.joint_id].copy(), d.xaxis[art.joint_id].copy()
    radius = float(np.linalg.norm(np.cross(pos0 - anchor, axis))) if art.kind == JointKind.HINGE else 1.0
    length = abs(q_to - q_from) * radius
    n = max(2, int(math.ceil(length / (HANDLE_SPEED * ctx.controller.config.control_dt))))
    for k in range(1, n + 1):
        q = q_from + (q_to - q_from) * k / n
        if art.kind == JointKind.HINGE:
            rot = mink.SO3.exp(axis * (q - q_from)).as_matrix()
            yield q, anchor + rot @ (pos0 - anchor), rot @ rot0
        else:
            yield q, pos0 + axis * (q - q_from), rot0


CLOSE_STROKES = 3  # a hinged door that got stuck part-way shut is taken again from where it stopped
OPEN_STROKES = 2  # a door left short of `open_success_fraction` (stuck, or swung back) is taken again
STROKE_PROGRESS = 0.1  # fraction of the range a stroke must gain for another one to be worth it
OPEN_SHORTFALL = 0.1  # a door opened to less than its target by this fraction of its range gets another stroke


def articulate(ctx: SkillContext, node: int, target_fraction: float, verb: str) -> None:
    """Move the door or drawer of `node` to `target_fraction` of its range by its handle.

    A door that ends a stroke part-way open, short of the success fraction (stuck, or swung back
    on release), gets a second stroke from where it stands. Closing a hinged door may take several
    strokes, the way people do it: a door swung open against a wall can only be pulled from its
    exposed face, which pins the robot between leaf and wall part-way; by then the other face has
    room, and the next stroke pushes it shut from there."""
    art = ctx.world.scene.index.articulations[node][0]
    d = ctx.world.data
    near_before = _close_to(ctx, node)
    if target_fraction > art.open_fraction(d.qpos):
        stuck: SkillFailure | None = None
        for stroke in range(OPEN_STROKES):
            before = art.open_fraction(d.qpos)
            try:
                _articulate_once(ctx, node, target_fraction, verb)
                break
            except SkillFailure as failure:  # stuck, or swung back on release, short of the success fraction
                if stuck is not None and failure.kind is not FailureKind.BLOCKED:
                    raise stuck from failure  # the door being stuck is what explains it
                gained = art.open_fraction(d.qpos) - before
                if failure.kind is not FailureKind.BLOCKED or stroke == OPEN_STROKES - 1 or gained < STROKE_PROGRESS:
                    raise
                stuck = failure
        _finish_opening(ctx, node, art, target_fraction, verb)
        return _stay_close(ctx, node, near_before)
    strokes = CLOSE_STROKES if art.kind == JointKind.HINGE else 1
    for stroke in range(strokes):
        before = art.open_fraction(d.qpos)
        try:
            _articulate_once(ctx, node, target_fraction, verb)
            return _stay_close(ctx, node, near_before)
        except SkillFailure as failure:
            gained = before - art.open_fraction(d.qpos)
            if failure.kind is not FailureKind.BLOCKED or stroke == strokes - 1 or gained < STROKE_PROGRESS:
                raise


def _close_to(ctx: SkillContext, node: int) -> list[int]:
    """What the robot is CLOSE to now among `node` and what lies inside it."""
    state = ctx.state()
    inside = {n for n in state.nodes if state.has(n, Relation.INSIDE, node)}
    return [n for n in state.targets(state.robot_id, Relation.CLOSE) if n == node or n in inside]


def _stay_close(ctx: SkillContext, node: int, near_before: list[int]) -> None:
    """OPEN and CLOSE leave CLOSE as it was (as the symbolic executor has it): a door's arc can
    take the base half a metre back and aside, out of reach of what lies at the far side of the
    shelf, and a GRAB straight after the OPEN would be refused as not close. Step back in then."""
    near_now = set(_close_to(ctx, node))
    lost = [n for n in near_before if n not in near_now]
    if lost:
        try:
            walk_to_object(ctx, node if node in lost else lost[0])
        except SkillFailure as failure:
            if failure.kind is not FailureKind.PATH_BLOCKED:
                raise


RETREATS = ((0.15, True), (0.08, False), (0.05, False))  # (m back along the approach axis, keep orientation)


def _let_go(ctx: SkillContext, pos: np.ndarray, rot: np.ndarray, touch: frozenset[int]) -> None:
    """Back the open gripper off the handle along its approach axis, so that folding the arm does
    not drag the leaf by the bar. A stretched arm may not make the full distance with the hand
    held level: shorter, looser retreats follow. Where none is possible the arm folds from there."""
    for distance, orientation in RETREATS:
        try:
            reach(ctx, se3(pos - rot[:, 0] * distance, rot), "retreat", near=pos, avoid=touch, orientation=orientation, tolerance=0.03)
            return
        except SkillFailure as failure:
            if failure.kind is not FailureKind.UNREACHABLE:
                raise


# What may stop the extra stroke without failing the OPEN: the door stuck, no way to its handle
# (nor a path to one: a drive to another base pose that bumps a room door is stopped), no grip.
OPTIONAL_STROKE_FAILURES = frozenset({FailureKind.BLOCKED, FailureKind.UNREACHABLE, FailureKind.GRASP_FAILED, FailureKind.COLLISION,
                                      FailureKind.PATH_BLOCKED})  # fmt: skip


def _finish_opening(ctx: SkillContext, node: int, art: ArticulationBinding, target_fraction: float, verb: str) -> None:
    """A door that stopped well short of `target_fraction` (though past the success fraction) is
    taken again from where it stands: a leaf left half-way across the front of a cabinet blocks
    the floor the robot needs to reach inside. A failed extra stroke leaves the door as it was."""
    d, c = ctx.world.data, ctx.controller
    if art.kind != JointKind.HINGE or art.open_fraction(d.qpos) >= target_fraction - OPEN_SHORTFALL or c.deadline - ctx.world.time < 20.0:
        return
    try:
        _articulate_once(ctx, node, target_fraction, verb, detours=False)  # not worth a walk round the house
    except SkillFailure as failure:
        if failure.kind not in OPTIONAL_STROKE_FAILURES or art.open_fraction(d.qpos) < ctx.config.open_success_fraction:
            raise
        fold_arm(ctx)


@dataclass(frozen=True)
class _Grip:
    """Where the hand takes a part: the site (a handle, or EDGE), its grip frame, the pre-grasp point
    (world, m) and the geoms the fingers may touch."""

    site: int
    pos: np.ndarray  # (3,)
    rot: np.ndarray  # (3, 3)
    pre: np.ndarray  # (3,)
    touch: frozenset[int]


def _articulate_once(ctx: SkillContext, node: int, target_fraction: float, verb: str, detours: bool = True) -> None:
    """One stroke: grasp a handle, move it along the joint's path towards `target_fraction`, let go.
    Without `detours` the handle is only driven to from base poses within DETOUR_LIMIT. Five
    phases: choose the handle, reach it, close on it, drive the joint, let go and check."""
    art = ctx.world.scene.index.articulations[node][0]
    d = ctx.world.data
    base = ctx.base_pose()
    sites = [art.handle_site_id] + ([art.back_handle_site_id] if art.back_handle_site_id >= 0 else [])
    closing = target_fraction < art.open_fraction(d.qpos)
    if closing and art.kind == JointKind.SLIDE:
        return push_drawer(ctx, node, art)
    m = ctx.world.model
    part_geoms = frozenset(g for g in range(m.ngeom) if int(m.geom_bodyid[g]) == art.body_id)
    handle_geoms = frozenset(g for g in part_geoms if "handle" in (m.geom(g).name or ""))
    grip = _reach_handle(ctx, node, art, _grip_sites(ctx, art, sites, base, closing), part_geoms, handle_geoms, detours)
    grip = _close_on(ctx, art, grip)
    _drive_joint(ctx, art, grip, target_fraction, verb, not closing, part_geoms, handle_geoms)
    _let_go_and_check(ctx, art, grip, closing)


def _grip_sites(ctx: SkillContext, art: ArticulationBinding, sites: list[int], base, closing: bool) -> list[int]:
    """The sites to take the part by, best first: the handle whose face looks at the robot (a
    double-acting door being closed: the face that leads the motion), and a door's edge last."""
    d = ctx.world.data
    if closing and art.double_acting:  # push it shut from the face that leads the motion
        q0 = float(d.qpos[art.qpos_adr]) - art.closed_q
        sites.sort(key=lambda s: -float(np.dot(_handle_velocity(ctx, art, s, -np.sign(q0)), handle_frame(ctx, art, s)[1][:, 0])))
    else:  # the handle whose face looks at the robot
        sites.sort(key=lambda s: -float(np.dot(base.xy - d.site_xpos[s][:2], -handle_frame(ctx, art, s)[1][:2, 0])))
    vertical_hinge = art.kind == JointKind.HINGE and abs(float(d.xaxis[art.joint_id][2])) > 0.9
    if closing and vertical_hinge and not art.double_acting and art.open_fraction(d.qpos) > EDGE_MIN_FRACTION:
        sites.append(EDGE)  # no room in front of the handle: pull the door shut by its edge
    return sites


def _reach_handle(ctx: SkillContext, node: int, art: ArticulationBinding, sites: list[int], part_geoms: frozenset[int],
                  handle_geoms: frozenset[int], detours: bool) -> _Grip:  # fmt: skip
    """Drive to a base pose from which the arm reaches the first site it can, and bring the hand to
    its pre-grasp point. UNREACHABLE when no site can be reached."""
    # The handle on the other face when there is no room at the first (the grasp holds either way);
    # first without long detours (the other face of a room door may be a walk round the house away).
    attempts = [(site, limit) for limit in ((DETOUR_LIMIT, math.inf) if detours else (DETOUR_LIMIT,)) for site in sites]
    for k, (site, limit) in enumerate(attempts):
        pos, rot = grip_frame(ctx, art, site)
        touch = part_geoms if site == EDGE else handle_geoms  # what the fingers may touch
        # Base poses are sampled around the handle, and to either side of it along its face (the
        # floor straight in front may be taken by another open door).
        half = 0.15 + 0.3 * np.abs(rot[[1, 0], 0])
        lo, hi = pos[:2] - half, pos[:2] + half

        def handle_poses(_xy, site=site) -> list[mink.SE3]:  # read afresh: a free leaf may drift while the base moves
            p, r = grip_frame(ctx, art, site)
            return [se3(p - r[:, 0] * ctx.config.pregrasp_offset, r), se3(p, r)]

        try:
            position_for(ctx, ReachRequest(handle_poses, lo, hi, near=pos, avoid=touch,
                         what="the handle of {0}", host=node, facing=-rot[:, 0], max_path=limit))  # fmt: skip
            _wait_at_rest(ctx, art)
            pos, rot = grip_frame(ctx, art, site)
            pre = pos - rot[:, 0] * ctx.config.pregrasp_offset
            transfer(ctx, se3(pre, rot), "approach", near=pos, avoid=touch, fingers=0.04)
            return _Grip(site, pos, rot, pre, touch)
        except SkillFailure as failure:  # no base pose, or the arm got stuck on its way: the next site
            if failure.kind is not FailureKind.UNREACHABLE or k == len(attempts) - 1:
                raise
            fold_arm(ctx)
    raise AssertionError("a part always has a handle to try")


def _close_on(ctx: SkillContext, art: ArticulationBinding, grip: _Grip) -> _Grip:
    """Close the fingers on the site from its pre-grasp point, aiming again where the part came to
    rest after a finger pushed it; GRASP_FAILED after GRIP_ATTEMPTS. The grip as finally taken."""
    c = ctx.controller
    site, touch, pre = grip.site, grip.touch, grip.pre
    _wait_at_rest(ctx, art)
    pos, rot = grip_frame(ctx, art, site)  # the leaf may have been nudged on the way
    if float(np.linalg.norm(pos - rot[:, 0] * ctx.config.pregrasp_offset - pre)) > 0.01:
        pre = pos - rot[:, 0] * ctx.config.pregrasp_offset
        reach(ctx, se3(pre, rot), "approach", near=pos, avoid=touch)
    for attempt in range(GRIP_ATTEMPTS):
        reach(ctx, se3(pos, rot), "approach", speed=ctx.config.fine_speed, near=pos, avoid=touch, tolerance=0.015)
        c.command_fingers(0.0)
        c.hold(0.4, "grasp")
        left, right = ctx.finger_contacts(art.body_id)
        if left and right:
            break
        c.command_fingers(0.04)
        reach(ctx, se3(pre, rot), "retreat", near=pos, avoid=touch)
        if attempt == GRIP_ATTEMPTS - 1:
            part = "edge" if site == EDGE else "handle"
            raise SkillFailure(FailureKind.GRASP_FAILED, "grasp", f"the gripper could not close on the {part} of {{0}}")
        # One finger met the part first and pushed it (a free leaf swings on): aim again where it came to rest.
        _wait_at_rest(ctx, art)
        pos, rot = grip_frame(ctx, art, site)
        pre = pos - rot[:, 0] * ctx.config.pregrasp_offset
        reach(ctx, se3(pre, rot), "approach", near=pos, avoid=touch)
    return _Grip(site, pos, rot, pre, touch)


def _drive_joint(ctx: SkillContext, art: ArticulationBinding, grip: _Grip, target_fraction: float, verb: str, opening: bool,
                 part_geoms: frozenset[int], handle_geoms: frozenset[int]) -> None:  # fmt: skip
    """Move the gripped part along its joint's path towards `target_fraction`, the base following;
    BLOCKED when it lags its reference for 0.6 s short of open enough. The hand opens at the end."""
    c, d = ctx.controller, ctx.world.data
    pos, rot, site = grip.pos, grip.rot, grip.site
    weld = ctx.attach(art.body_id) if ctx.config.assisted_grasp else -1
    ctx.ik.base_free = ctx.static_base_free()  # the leaf moves: the base window keeps off walls and furniture only
    q_now = float(d.qpos[art.qpos_adr])
    direction = 1.0
    if art.double_acting:  # open towards the robot (pull); close from whichever side it is open
        direction = (
            float(np.sign(q_now - art.closed_q)) if abs(q_now - art.closed_q) > 0.05 else (1.0 if site == art.handle_site_id else -1.0)
        )
    q_goal = art.closed_q + direction * target_fraction * (art.open_q - art.closed_q)
    lag_limit = LAG_LIMIT if art.kind == JointKind.HINGE else LAG_LIMIT / 4
    blocked = 0
    try:
        leaf = part_geoms - handle_geoms
        c.timed_ik(ctx.ik.begin, c.q(), pos, part_geoms, leaf)
        for k, (q_ref, p, r) in enumerate(_joint_path(ctx, art, q_now, q_goal, pos, rot)):
            if k % 25 == 0:
                ctx.ik.recenter_base()
            ctx.ik.follow_parts()
            target = se3(p, r)
            c.timed_ik(ctx.ik.solve, target, c.config.control_dt, 2)
            q = c.targets()
            q[:10] = ctx.ik.q_robot()[:10]
            c.command(q)
            c.step(verb.lower())
            blocked = blocked + 1 if abs(float(d.qpos[art.qpos_adr]) - q_ref) > lag_limit else 0
            if blocked > int(0.6 / c.config.control_dt):
                if opening and art.open_fraction(d.qpos) >= ctx.config.open_success_fraction:
                    break  # stopped by something, but already open far enough
                raise SkillFailure(FailureKind.BLOCKED, verb.lower(), f"{{0}} is stuck at {100 * art.open_fraction(d.qpos):.0f}% open")
        c.hold(0.3, verb.lower())
    finally:
        ctx.forget_grid()
        ctx.ik.base_free = ctx._base_free
        if weld >= 0:
            ctx.detach(weld)
        c.command_fingers(0.04)
        c.hold(0.25, "release")


def _let_go_and_check(ctx: SkillContext, art: ArticulationBinding, grip: _Grip, closing: bool) -> None:
    """Take the hand off the part and fold the arm; BLOCKED when the part did not end where it should."""
    idx, d = ctx.world.scene.index, ctx.world.data
    opening, touch = not closing, grip.touch
    pos_after, rot_after = d.site_xpos[idx.robot.grasp_site_id].copy(), d.site_xmat[idx.robot.grasp_site_id].reshape(3, 3).copy()
    _let_go(ctx, pos_after, rot_after, touch)
    # A free leaf stands just beside the hand that let it go, and the base that followed its arc
    # may be pressed up to it: the joint-space fold's fingers would swing it back part-way. The
    # base steps back from it first, and a hand still ahead of the base's front edge comes in straight.
    if art.kind == JointKind.HINGE:
        back_off(ctx, LEAF_BACK_OFF, "retreat", leaving=frozenset({art.body_id}))
    fold_arm(ctx, pull_in_beyond=LEAF_PULL_IN)
    fraction = art.open_fraction(d.qpos)
    if opening and fraction < ctx.config.open_success_fraction:
        raise SkillFailure(FailureKind.BLOCKED, "verify", f"{{0}} swung back to {100 * fraction:.0f}% open")
    if closing and fraction > CLOSED_FRACTION:
        raise SkillFailure(FailureKind.BLOCKED, "verify", f"{{0}} is still {100 * fraction:.0f}% open")


def _wait_at_rest(ctx: SkillContext, art: ArticulationBinding, speed: float = 0.02, seconds: float = 2.0) -> None:
    """Let a swinging leaf or a sliding drawer come to rest (joint speed below `speed`, rad/s or m/s)."""
    c, d = ctx.controller, ctx.world.data
    for _ in range(int(seconds / c.config.control_dt)):
        if abs(float(d.qvel[art.dof_adr])) < speed:
            return
        c.step("approach")


def push_drawer(ctx: SkillContext, node: int, art: ArticulationBinding) -> None:
    """Close a drawer the way people do: fingertips on its front, push it home along its slide.

    (Closing by the handle jams the palm against the carcass for the last few centimetres.)"""
    c, d, m = ctx.controller, ctx.world.data, ctx.world.model
    axis = d.xaxis[art.joint_id].copy()  # opening direction
    handle = d.site_xpos[art.handle_site_id].copy()
    # The drawer front lies HANDLE_STANDOFF + 0.02 behind the handle bar; press just below the bar.
    contact = handle - axis * 0.055 - np.array([0.0, 0.0, 0.035])
    x = -axis / np.linalg.norm(axis)
    rot = np.column_stack([x, np.cross([0.0, 0.0, 1.0], x), np.cross(x, np.cross([0.0, 0.0, 1.0], x))])
    site = contact - x * 0.035  # fingertips 4 mm into the front
    pre = site - x * 0.1
    front = frozenset(g for g in range(m.ngeom) if int(m.geom_bodyid[g]) == art.body_id)
    c.command_fingers(0.0)
    position_for(ctx, ReachRequest([se3(pre, rot), se3(site, rot)], contact[:2] - 0.15, contact[:2] + 0.15, near=contact, avoid=front,
                 what="the front of {0}", host=node, facing=axis))  # fmt: skip
    transfer(ctx, se3(pre, rot), "approach", near=contact, avoid=front, fingers=0.0)
    reach(ctx, se3(site, rot), "push", speed=ctx.config.fine_speed, near=contact, avoid=front, tolerance=0.02, track_tolerance=0.04)
    travel = float(d.qpos[art.qpos_adr] - art.closed_q) + 0.01  # a centimetre past shut: the stop holds it
    ctx.ik.base_free = None
    try:  # in short strokes, so the base window follows the arm in
        for k in range(1, int(np.ceil(travel / 0.08)) + 1):
            step = min(travel, 0.08 * k)
            try:
                reach(ctx, se3(site - axis * step, rot), "push", speed=0.1, near=contact, avoid=front, tolerance=0.03, track_tolerance=0.05)
            except SkillFailure as failure:
                if failure.kind is not FailureKind.UNREACHABLE:  # stopped by the drawer's end stop: expected
                    raise
                break
    finally:
        ctx.forget_grid()
        ctx.ik.base_free = ctx._base_free
    here = d.site_xpos[ctx.world.scene.index.robot.grasp_site_id].copy()
    try:
        reach(ctx, se3(here + axis * 0.12, rot), "retreat", near=here, avoid=front, tolerance=0.03, track_tolerance=0.06)
    except SkillFailure as failure:
        if failure.kind is not FailureKind.UNREACHABLE:
            raise
    fold_arm(ctx)
    fraction = art.open_fraction(d.qpos)
    if fraction > CLOSED_FRACTION:
        raise SkillFailure(FailureKind.BLOCKED, "verify", f"{{0}} is still {100 * fraction:.0f}% open")
