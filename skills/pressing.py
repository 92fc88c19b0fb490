"""Fingertip contact skills: SWITCHON / SWITCHOFF press the real rocker switch; TOUCH, PUSH and
PULL touch or shove an object with the closed fingers."""

from __future__ import annotations

import numpy as np

from embodied.state.readout import world_aabb
from skills.context import SkillContext
from skills.grasping import TIP_BEYOND_SITE, front_rotation, top_rotation
from skills.ik import se3
from skills.motion import fold_arm, position_for, reach, transfer
from skills.results import FailureKind, SkillFailure

PRESS_DEPTH = 0.012  # m the fingertips go past the paddle's face
PRESS_OFFSET = 0.022  # m above / below the rocker axis where the paddle is pressed


def press_switch(ctx: SkillContext, node: int, on: bool) -> None:
    """Press the upper (ON) or lower (OFF) half of the rocker; verify the joint changed sign."""
    idx, d, c = ctx.world.scene.index, ctx.world.data, ctx.controller
    sw = idx.switches[node]
    body_rot = d.xmat[sw.body_id].reshape(3, 3)
    anchor = d.xpos[sw.body_id].copy()
    normal = body_rot[:, 1]  # out of the face the rocker sits on
    face = anchor + normal * 0.014
    point = face + body_rot[:, 2] * (PRESS_OFFSET if on else -PRESS_OFFSET)
    rot = front_rotation(-normal[:2])
    x = rot[:, 0]
    pre = point - x * (TIP_BEYOND_SITE + 0.06)
    pressed = point + x * (PRESS_DEPTH - TIP_BEYOND_SITE)
    geoms = frozenset({sw.geom_id})
    c.command_fingers(0.0)
    position_for(ctx, [se3(pre, rot), se3(pressed, rot)], point[:2] - 0.1, point[:2] + 0.1, near=point, avoid=geoms,
                 what="the switch of {0}", host=node, facing=normal)  # fmt: skip
    transfer(ctx, se3(pre, rot), "approach", near=point, avoid=geoms, fingers=0.0)
    reach(ctx, se3(pressed, rot), "press", speed=ctx.config.fine_speed, near=point, avoid=geoms, tolerance=0.02, track_tolerance=0.03)
    c.hold(0.2, "press")
    reach(ctx, se3(pre, rot), "retreat", near=point, avoid=geoms, tolerance=0.03)
    fold_arm(ctx)
    if (d.qpos[sw.qpos_adr] > 0.0) != on:
        raise SkillFailure(FailureKind.BLOCKED, "verify", f"the switch of {{0}} did not turn {'on' if on else 'off'}")


def touch(ctx: SkillContext, node: int, shove: float = 0.0) -> None:
    """Touch `node` with the closed fingertips; with `shove` != 0, push it that far (m) away from
    the robot (negative: pull towards it). Props are touched from above and shoved from the side."""
    idx, d, m, c = ctx.world.scene.index, ctx.world.data, ctx.world.model, ctx.controller
    info = idx.nodes[node]
    geoms = [g for g in range(m.ngeom) if idx.body_owner.get(int(m.geom_bodyid[g])) == node and m.geom_contype[g]]
    lo, hi = world_aabb(m, d, geoms)
    center = 0.5 * (lo + hi)
    base = ctx.base_pose()
    toward = center[:2] - base.xy
    toward /= max(float(np.linalg.norm(toward)), 1e-9)
    c.command_fingers(0.0)
    if info.kind == "prop" and shove == 0.0:  # fingertips onto the top face
        rot = top_rotation(np.array([-toward[1], toward[0], 0.0]))
        point = np.array([center[0], center[1], hi[2]])
        pre, contact = point + [0, 0, TIP_BEYOND_SITE + 0.08], point + [0, 0, TIP_BEYOND_SITE - 0.004]
    else:  # from the side facing the robot, at mid height (fixtures: their front at reach height)
        rot = front_rotation(toward if shove >= 0 else toward)
        z = float(np.clip(center[2], lo[2] + 0.02, hi[2] - 0.01))
        if info.kind != "prop":
            z = float(np.clip(z, 0.3, 1.4))
        t = (center[:2] - base.xy) @ toward
        half = float(np.abs(hi[:2] - lo[:2]) @ np.abs(toward)) / 2
        near_face = base.xy + toward * (t - half)
        if shove < 0:  # reach behind the object to pull it
            near_face = base.xy + toward * (t + half + 0.02)
            rot = front_rotation(-toward)
        point = np.array([near_face[0], near_face[1], z])
        x = rot[:, 0]
        pre = point - x * (TIP_BEYOND_SITE + 0.08) + ([0, 0, 0.1] if shove < 0 else 0)
        contact = point + x * (0.004 - TIP_BEYOND_SITE)
    position_for(ctx, [se3(pre, rot), se3(contact, rot)], lo[:2], hi[:2], near=center, avoid=frozenset(geoms),
                 what="{0}", host=node if info.kind == "fixture" else None)  # fmt: skip
    transfer(ctx, se3(pre, rot), "approach", near=center, avoid=frozenset(geoms), fingers=0.0)
    if shove < 0:
        reach(ctx, se3(pre - [0, 0, 0.1], rot), "approach", near=center, avoid=frozenset(geoms), tolerance=0.02)
    reach(ctx, se3(contact, rot), "touch", speed=ctx.config.fine_speed, near=center, avoid=frozenset(geoms), tolerance=0.02,
          track_tolerance=0.04)
    touched = _robot_touches(ctx, node)
    start = d.xpos[idx.props[node].body_id].copy() if info.kind == "prop" else None
    if shove != 0.0:
        end = contact + np.array([toward[0], toward[1], 0.0]) * shove
        reach(ctx, se3(end, rot), "push" if shove > 0 else "pull", speed=ctx.config.fine_speed, near=center,
              avoid=frozenset(geoms), tolerance=0.03, track_tolerance=0.05)  # fmt: skip
    reach(ctx, se3(pre, rot), "retreat", near=center, avoid=frozenset(geoms), tolerance=0.03)
    fold_arm(ctx)
    if shove != 0.0 and start is not None:
        moved = float(np.linalg.norm(d.xpos[idx.props[node].body_id][:2] - start[:2]))
        if moved < 0.5 * abs(shove):
            raise SkillFailure(FailureKind.BLOCKED, "verify", f"{{0}} moved only {100 * moved:.0f} cm")
    elif not touched:
        raise SkillFailure(FailureKind.UNREACHABLE, "touch", "the fingers did not reach {0}")


def _robot_touches(ctx: SkillContext, node: int) -> bool:
    m, d, idx = ctx.world.model, ctx.world.data, ctx.world.scene.index
    robot = idx.robot.geom_ids
    for con in d.contact[: d.ncon]:
        for mine, other in ((con.geom1, con.geom2), (con.geom2, con.geom1)):
            if mine in robot and idx.body_owner.get(int(m.geom_bodyid[other])) == node:
                return True
    return False
