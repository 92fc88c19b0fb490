"""What a skill's motion achieved, read from physics: the checks `bench skills` and the tests hold
each motion-only skill to (one definition, so the bench and the tests cannot drift apart).

TURNTO / LOOKAT face the object (`heading_error`), POINTAT aims the gripper at it at some moment
(`MotionLog.min_pointing_error`), TOUCH brings the robot into contact with it (`MotionLog.touched`),
PUSH / PULL move it away from / towards the robot (`MotionLog.radial_shift`). Skills that change a
predicate are checked through the symbolic state instead.
"""

from __future__ import annotations

import math

import numpy as np

from embodied.physics.world import World
from embodied.state.readout import world_aabb

FACING_TOLERANCE = 0.1  # rad between the base's heading and the direction to the object's centre
POINTING_TOLERANCE = math.radians(15)  # rad between the gripper's approach axis and the direction to the object
SHOVE_MIN = 0.03  # m an object must move away from (PUSH) or towards (PULL) the robot; the skills shove 8 cm


def node_center(world: World, node: int) -> np.ndarray:
    """(3,) centre of the node's collision geometry's world bounding box (m)."""
    idx = world.scene.index
    lo, hi = world_aabb(world.model, world.data, idx.solid_geoms(world.model, node))
    return 0.5 * (lo + hi)


def base_xy(world: World) -> np.ndarray:
    return world.data.site_xpos[world.scene.index.robot.base_site_id][:2].copy()


def heading_error(world: World, node: int) -> float:
    """|angle| (rad) between the base's heading (+x of the base) and the direction to `node`."""
    rb = world.scene.index.robot
    yaw = float(world.data.qpos[rb.joint_qpos_adr["base_yaw"]])
    to = node_center(world, node)[:2] - base_xy(world)
    return abs(math.remainder(math.atan2(to[1], to[0]) - yaw, 2 * math.pi))


def pointing_error(world: World, node: int) -> float:
    """|angle| (rad) between the gripper's approach axis and the direction from it to `node`."""
    site = world.scene.index.robot.grasp_site_id
    axis = world.data.site_xmat[site].reshape(3, 3)[:, 0]
    to = node_center(world, node) - world.data.site_xpos[site]
    cos = float(np.dot(axis, to) / max(float(np.linalg.norm(to)), 1e-9))
    return math.acos(float(np.clip(cos, -1.0, 1.0)))


def robot_touches(world: World, node: int) -> bool:
    """True when a robot geom is in contact with a geom of `node` now."""
    m, d, idx = world.model, world.data, world.scene.index
    if d.ncon == 0:
        return False
    pairs = d.contact.geom[: d.ncon]  # (n, 2); a frame hook, so no Python loop over contacts
    robot = np.isin(pairs, list(idx.robot.geom_ids))
    others = np.concatenate([pairs[robot[:, 0] & ~robot[:, 1], 1], pairs[robot[:, 1] & ~robot[:, 0], 0]])
    return any(idx.body_owner.get(int(b)) == node for b in np.unique(m.geom_bodyid[others]))


class MotionLog:
    """A frame hook that watches one object through a skill: the best pointing seen, any contact,
    and (with `radial_shift`) how far the object moved relative to the robot. Create it just
    before the action, append it to the executor's `frame_hooks`."""

    def __init__(self, world: World, node: int):
        self.world, self.node = world, node
        self.start = node_center(world, node)
        self.min_pointing_error = math.inf
        self.touched = False

    def __call__(self, world: World, caption: str) -> None:
        self.min_pointing_error = min(self.min_pointing_error, pointing_error(world, self.node))
        self.touched |= robot_touches(world, self.node)

    def radial_shift(self) -> float:
        """Change (m) of the object's horizontal distance from where the base stands now: > 0 pushed
        away, < 0 pulled closer. The base stands still while it shoves, so its final pose is the one
        the shove was made from."""
        here = base_xy(self.world)
        now = node_center(self.world, self.node)[:2]
        return float(np.linalg.norm(now - here) - np.linalg.norm(self.start[:2] - here))
