"""WALK / RUN / FIND (go to a room or next to an object), TURNTO / LOOKAT (face an object) and
POINTAT (point the arm at it)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from embodied.state.readout import world_aabb
from embodied.state.symbolic import neighbourhood
from skills.context import SkillContext
from skills.grasping import front_rotation, host_bounds
from skills.ik import se3
from skills.motion import drive_base, fold_arm, move_joints, reach
from skills.navigation import BasePose, approach_poses, can_dock_from, plan_path, reachable_region, staging_point, wrap
from skills.results import FailureKind, SkillFailure

CLOSE_MARGIN = 0.05  # m inside the CLOSE distance that a WALK keeps what it walked to


def node_bounds(ctx: SkillContext, node: int) -> tuple[np.ndarray, np.ndarray]:
    """World bounding box of a node's collision geometry (a room: its floor up to 2 m)."""
    m, d, idx = ctx.world.model, ctx.world.data, ctx.world.scene.index
    if idx.nodes[node].kind == "room":
        r = idx.rooms[node]
        return np.array([r.xmin, r.ymin, 0.0]), np.array([r.xmax, r.ymax, 2.0])
    return world_aabb(m, d, idx.solid_geoms(m, node))


def walk_to_room(ctx: SkillContext, room: int, run: bool = False) -> None:
    grid = ctx.grid()
    rect = ctx.world.scene.index.rooms[room]
    i0, j0 = grid.to_cell((rect.xmin, rect.ymin))
    i1, j1 = grid.to_cell((rect.xmax, rect.ymax))
    window = grid.clearance[i0:i1, j0:j1] * grid.free[i0:i1, j0:j1]
    if window.size == 0 or window.max() <= 0:
        raise SkillFailure(FailureKind.PATH_BLOCKED, "navigate", "there is no free floor in {0}")
    # The free cell with the most clearance, preferring the middle of the room.
    ii, jj = np.meshgrid(np.arange(i0, i1), np.arange(j0, j1), indexing="ij")
    centre = np.array(grid.to_cell(rect.center))
    score = np.minimum(window, 0.8) - 0.05 * np.hypot(ii - centre[0], jj - centre[1]) * grid.config.resolution
    score[window <= 0] = -np.inf
    best = np.unravel_index(int(np.argmax(score)), score.shape)
    goal_xy = grid.to_world((i0 + best[0], j0 + best[1]))
    here = ctx.base_pose()
    heading = math.atan2(goal_xy[1] - here.y, goal_xy[0] - here.x) if np.linalg.norm(goal_xy - here.xy) > 0.05 else here.yaw
    _drive(ctx, BasePose(float(goal_xy[0]), float(goal_xy[1]), heading), run)


def walk_to_object(ctx: SkillContext, node: int, run: bool = False) -> None:
    """Drive to a pose next to `node`, facing it, from which it is CLOSE (within reach).

    A prop on or in furniture, or an appliance mounted on it, is approached from the side of the
    furniture nearest to it (its own box may lie deep inside a fridge, where no base pose faces it)."""
    lo, hi = node_bounds(ctx, node)
    target = 0.5 * (lo + hi)
    grid = ctx.grid()
    here = ctx.base_pose()
    idx = ctx.world.scene.index
    if idx.nodes[node].kind == "prop" and node not in ctx.state().held():
        placement = ctx.world.reader.placement_of(ctx.world.data, node)
        if placement is not None and idx.nodes[placement.node_id].kind == "fixture":
            hlo, hhi = host_bounds(ctx, placement.node_id, [], placement.body_id)
            lo, hi = np.minimum(lo, hlo), np.maximum(hi, hhi)
    elif idx.nodes[node].kind == "fixture":  # an appliance on a counter: approach the counter in front of it
        mounted_on = next((f.mounted_on for f in ctx.world.scene.spec.fixtures if f.id == node), None)
        if mounted_on is not None:
            hlo, hhi = host_bounds(ctx, mounted_on, [])
            lo, hi = np.minimum(lo, hlo), np.maximum(hi, hhi)
    region = reachable_region(grid, here.xy, ctx.config.nav, here.yaw)
    poses = [p for p in approach_poses(grid, lo[:2], hi[:2], ctx.config.nav, here, target=target) if can_dock_from(region, grid, p)]
    neighbours, limit = _neighbour_boxes(ctx, node), ctx.world.reader.config.close_distance - CLOSE_MARGIN
    # Poses from which all of it is CLOSE first (a stable sort: nearest the target still leads).
    poses.sort(key=lambda pose: sum(float(np.linalg.norm(np.clip(pose.xy, a[:2], b[:2]) - pose.xy)) > limit for a, b in neighbours))
    for pose in poses[:12]:
        stage = staging_point(grid, pose)
        if stage is None:
            continue
        try:
            plan_path(grid, here.xy, stage, ctx.config.nav, here.yaw)
        except SkillFailure:
            continue
        _drive(ctx, pose, run)
        return
    raise SkillFailure(FailureKind.PATH_BLOCKED, "navigate", "no collision-free path leads to {0}")


def _neighbour_boxes(ctx: SkillContext, node: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """World boxes of what a robot next to `node` counts as CLOSE to, as the symbolic WALK has it:
    the node, what it stands on or in, and what stands on or in those."""
    state = ctx.state()
    return [node_bounds(ctx, n) for n in neighbourhood(state, node) if state.nodes[n].kind in ("prop", "fixture")]


def _drive(ctx: SkillContext, goal: BasePose, run: bool) -> None:
    if run:
        fast = dataclasses.replace(ctx.config.nav, speed=1.2 * ctx.config.nav.speed / 0.7, yaw_rate=2.0)
        original = ctx.config
        ctx.config = dataclasses.replace(original, nav=fast)
        try:
            drive_base(ctx, goal)
        finally:
            ctx.config = original
    else:
        drive_base(ctx, goal)


def face(ctx: SkillContext, node: int) -> None:
    """Turn the base in place towards the centre of `node`."""
    lo, hi = node_bounds(ctx, node)
    center = 0.5 * (lo + hi)
    here = ctx.base_pose()
    yaw = math.atan2(center[1] - here.y, center[0] - here.x)
    fold_arm(ctx)
    ctx.controller.monitor_collisions = True
    try:
        move_joints(ctx, {"base_yaw": here.yaw + wrap(yaw - here.yaw)}, "turn", settle=0.2)
    finally:
        ctx.controller.monitor_collisions = False


def point_at(ctx: SkillContext, node: int) -> None:
    """Face `node`, then point the gripper at it from 0.5 m in front of the shoulder."""
    face(ctx, node)
    lo, hi = node_bounds(ctx, node)
    center = 0.5 * (lo + hi)
    idx, d = ctx.world.scene.index, ctx.world.data
    shoulder = d.xpos[ctx.world.model.body("robot/shoulder").id].copy()
    direction = center - shoulder
    direction[2] = np.clip(direction[2], -0.5 * np.linalg.norm(direction[:2]), 0.5 * np.linalg.norm(direction[:2]))
    direction /= np.linalg.norm(direction)
    horizontal = front_rotation(direction[:2])
    pitch = -math.asin(float(direction[2]))
    rot = horizontal @ np.array([[math.cos(pitch), 0, math.sin(pitch)], [0, 1, 0], [-math.sin(pitch), 0, math.cos(pitch)]])
    target = shoulder + direction * 0.55
    reach(ctx, se3(target, rot), "point", near=target, tolerance=0.03)
    ctx.controller.hold(0.5, "point")
    fold_arm(ctx)
    del idx
