"""Fingertip contact skills: SWITCHON / SWITCHOFF press the real rocker switch; TOUCH, PUSH and
PULL touch or shove an object with the closed fingers."""

from __future__ import annotations

import numpy as np

from embodied.state.readout import world_aabb
from skills.context import SkillContext
from skills.grasping import TIP_BEYOND_SITE, front_rotation, grasp_mode, host_bounds, outside, support_geoms, top_rotation
from skills.ik import se3
from skills.motion import ReachRequest, fold_arm, position_for, reach, transfer
from skills.postconditions import robot_touches
from skills.results import FailureKind, SkillFailure

PRESS_DEPTHS = (0.012, 0.022)  # m the fingertips go past the paddle's face: first press, and a second if it did not flip
PRESS_OFFSET = 0.018  # m above / below the rocker axis where the paddle is pressed
FINGER_CLEARANCE = 0.03  # m between a prop's face and the fingers' centre line before a shove


def press_switch(ctx: SkillContext, node: int, on: bool) -> None:
    """Press the upper (ON) or lower (OFF) half of the rocker; verify the joint changed sign."""
    idx, d, c = ctx.world.scene.index, ctx.world.data, ctx.controller
    sw = idx.switches[node]
    body_rot = d.xmat[ctx.world.model.body_parentid[sw.body_id]].reshape(3, 3)  # the face the rocker sits on (not the tilted paddle)
    anchor = d.xpos[sw.body_id].copy()
    normal = body_rot[:, 1]  # out of the face the rocker sits on
    face = anchor + normal * 0.014
    point = face + body_rot[:, 2] * (PRESS_OFFSET if on else -PRESS_OFFSET)
    rot = front_rotation(-normal[:2])
    x = rot[:, 0]
    pre = point - x * (TIP_BEYOND_SITE + 0.06)
    pressed = [point + x * (depth - TIP_BEYOND_SITE) for depth in PRESS_DEPTHS]
    geoms = frozenset({sw.geom_id})
    c.command_fingers(0.0)
    half = 0.1 + 0.3 * np.abs(normal[[1, 0]])  # base poses around the switch, and to either side of it along its face
    position_for(ctx, ReachRequest([se3(pre, rot), se3(pressed[0], rot)], point[:2] - half, point[:2] + half, near=point, avoid=geoms,
                 what="the switch of {0}", host=node, facing=normal, facing_margin=-0.05))  # beside the face will do  # fmt: skip
    transfer(ctx, se3(pre, rot), "approach", near=point, avoid=geoms, fingers=0.0)
    for target in pressed:  # press again, deeper, if the rocker did not flip (pressed at an angle from beside the face)
        reach(ctx, se3(target, rot), "press", speed=ctx.config.fine_speed, near=point, avoid=geoms, tolerance=0.02, track_tolerance=0.03)
        c.hold(0.2, "press")
        reach(ctx, se3(pre, rot), "retreat", near=point, avoid=geoms, tolerance=0.03)
        if (d.qpos[sw.qpos_adr] > 0.0) == on:
            break
    fold_arm(ctx)
    if (d.qpos[sw.qpos_adr] > 0.0) != on:
        raise SkillFailure(FailureKind.BLOCKED, "verify", f"the switch of {{0}} did not turn {'on' if on else 'off'}")


def touch(ctx: SkillContext, node: int, shove: float = 0.0) -> None:
    """Touch `node` with the closed fingertips; `shove` > 0 pushes it that far (m) away from the
    robot, `shove` < 0 drags it that far towards the robot by pressing on its top face.

    Props open above are touched and dragged from above; props inside cabinets, fixtures and
    pushes are approached from the side facing the robot."""
    idx, d, m, c = ctx.world.scene.index, ctx.world.data, ctx.world.model, ctx.controller
    info = idx.nodes[node]
    geoms = frozenset(idx.solid_geoms(m, node))
    lo, hi = world_aabb(m, d, list(geoms))
    center = 0.5 * (lo + hi)
    from_above = False
    host_lo, host_hi, host, avoid = lo, hi, node if info.kind == "fixture" else None, geoms
    if info.kind == "prop":
        region = ctx.world.reader.placement_of(d, node)
        from_above = grasp_mode(ctx, node, region) == "top"
        if region is not None:
            host = region.node_id
            host_lo, host_hi = host_bounds(ctx, host, list(geoms), region.body_id if m.body_weldid[region.body_id] else None)
            avoid = geoms | support_geoms(ctx, host, float(lo[2]))
        if shove < 0.0 and not from_above:
            raise SkillFailure(FailureKind.UNREACHABLE, "plan", "the fingers cannot get behind {0} to pull it")
    c.command_fingers(0.0)

    def poses(xy: np.ndarray):
        toward = center[:2] - xy
        toward /= max(float(np.linalg.norm(toward)), 1e-9)
        if from_above:  # fingertips down: onto the top face, or beside the prop to shove it with the fingers
            rot = top_rotation(np.array([-toward[1], toward[0], 0.0]))
            if shove == 0.0:
                point = np.array([center[0], center[1], hi[2]])
            else:
                half = float(np.abs(hi[:2] - lo[:2]) @ np.abs(toward)) / 2 + FINGER_CLEARANCE
                side = center[:2] - toward * half if shove > 0 else center[:2] + toward * half
                point = np.array([side[0], side[1], lo[2] + float(np.clip(0.6 * (hi[2] - lo[2]), 0.005, 0.015))])
            contact = point + [0, 0, TIP_BEYOND_SITE - (0.003 if shove == 0.0 else 0.0)]
            pre = contact + [0, 0, max(0.08, float(hi[2] - point[2]) + 0.04)]
        else:
            rot = front_rotation(toward)
            x = rot[:, 0]
            z = float(np.clip(center[2], lo[2] + 0.025, hi[2] - 0.005))
            if info.kind != "prop":
                z = float(np.clip(z, 0.3, 1.4))
            half = float(np.abs(hi[:2] - lo[:2]) @ np.abs(toward)) / 2
            face = center[:2] - toward * half
            point = np.array([face[0], face[1], z])
            pre = point - x * (TIP_BEYOND_SITE + 0.08)
            contact = point + x * (0.004 - TIP_BEYOND_SITE)
        entry = outside(pre, xy, host_lo, host_hi) if host is not None and host != node else pre
        return toward, rot, point, se3(entry, rot), se3(pre, rot), se3(contact, rot)

    position_for(
        ctx, ReachRequest(lambda xy: list(poses(xy)[3:]), host_lo[:2], host_hi[:2], near=center, avoid=avoid, what="{0}", host=host)
    )
    toward, rot, plan_near, entry, pre, contact_pose = poses(ctx.base_pose().xy)
    contact = contact_pose.translation()
    transfer(ctx, entry, "approach", near=plan_near, avoid=avoid, fingers=0.0)
    reach(ctx, pre, "approach", near=plan_near, avoid=avoid, tolerance=0.02)
    reach(ctx, contact_pose, "touch", speed=ctx.config.fine_speed, near=plan_near, avoid=avoid, tolerance=0.02, track_tolerance=0.04)
    touched = False
    for _ in range(5):
        c.step("touch")
        touched |= robot_touches(ctx.world, node)
    start = d.xpos[idx.props[node].body_id].copy() if info.kind == "prop" else None
    if shove != 0.0:
        end = contact + np.array([toward[0], toward[1], 0.0]) * (shove + (0.02 if shove > 0 else -0.02))
        reach(ctx, se3(end, rot), "push" if shove > 0 else "pull", speed=0.08, near=plan_near, avoid=avoid, tolerance=0.03,
              track_tolerance=0.05)  # fmt: skip
        here = d.site_xpos[idx.robot.grasp_site_id].copy()
        back = here + [0, 0, 0.08] if from_above else here - rot[:, 0] * 0.1
        reach(ctx, se3(back, rot), "retreat", near=plan_near, avoid=avoid, tolerance=0.03, track_tolerance=0.06)
    else:
        reach(ctx, pre, "retreat", near=plan_near, avoid=avoid, tolerance=0.03, track_tolerance=0.06)
    fold_arm(ctx)
    if shove != 0.0 and start is not None:
        moved = float(np.linalg.norm(d.xpos[idx.props[node].body_id][:2] - start[:2]))
        if moved < 0.5 * abs(shove):
            raise SkillFailure(FailureKind.BLOCKED, "verify", f"{{0}} moved only {100 * moved:.0f} cm")
    elif not touched:
        raise SkillFailure(FailureKind.UNREACHABLE, "touch", "the fingers did not reach {0}")
