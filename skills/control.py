"""Low-level robot control inside a `World`: joint targets, control steps, monitoring, budgets.

One control step is `control_dt` of simulated time (several physics steps). Each step checks
physics health (NaN, runaway velocity, deep penetration -> PHYSICS_UNSTABLE), optionally hard
contacts between the robot and furniture (-> COLLISION), and the skill's time budget
(-> TIMEOUT). Frame hooks (video recorders) are called once per control step.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import mujoco
import numpy as np

from embodied.physics.health import HealthLimits, StepMark
from embodied.physics.world import World
from skills.results import FailureKind, SkillFailure

ROBOT_JOINTS: tuple[str, ...] = (
    "base_x", "base_y", "base_yaw", "torso_lift", "shoulder_pan", "shoulder_lift", "elbow",
    "forearm_roll", "wrist_pitch", "wrist_roll", "left_finger", "right_finger",
)  # fmt: skip
FINGER_OPEN = 0.07  # m per finger (0.142 m between the pads)


@dataclass(frozen=True)
class ControlConfig:
    control_dt: float = 0.02  # s
    collision_force: float = 200.0  # N of normal force between robot and furniture that counts as a collision
    health: HealthLimits = field(default_factory=HealthLimits)


FrameHook = Callable[[World, str], None]


class Controller:
    """Sends joint targets to the robot's position actuators and advances the simulation."""

    def __init__(self, world: World, config: ControlConfig | None = None):
        self.world = world
        self.config = config or ControlConfig()
        rb = world.scene.index.robot
        self.qadr = np.array([rb.joint_qpos_adr[j] for j in ROBOT_JOINTS])
        self.act = np.array([rb.actuator_ids[j] for j in ROBOT_JOINTS])
        self.substeps = max(1, int(round(self.config.control_dt / world.model.opt.timestep)))
        self.robot_geoms = rb.geom_ids
        self.prop_bodies = {p.body_id for p in world.scene.index.props.values()}
        self.frame_hooks: list[FrameHook] = []
        self.caption = ""
        self.deadline = float("inf")
        self.sim_steps = 0
        self.ik_seconds = 0.0
        self.monitor_collisions = False
        self.ignore_collision_bodies: set[int] = set()

    # ---- state -------------------------------------------------------------------------------
    def q(self) -> np.ndarray:
        """Measured robot joint positions, in `ROBOT_JOINTS` order."""
        return self.world.data.qpos[self.qadr].copy()

    def targets(self) -> np.ndarray:
        return self.world.data.ctrl[self.act].copy()

    def command(self, q: np.ndarray) -> None:
        self.world.data.ctrl[self.act] = q

    def command_joint(self, name: str, value: float) -> None:
        self.world.data.ctrl[self.act[ROBOT_JOINTS.index(name)]] = value

    def command_fingers(self, opening: float) -> None:
        """Both fingers to `opening` metres each (0 closed, 0.07 fully open)."""
        self.command_joint("left_finger", opening)
        self.command_joint("right_finger", opening)

    # ---- stepping ----------------------------------------------------------------------------
    def step(self, phase: str) -> None:
        w = self.world
        mark = StepMark.of(w.data)
        mujoco.mj_step(w.model, w.data, nstep=self.substeps)
        self.sim_steps += self.substeps
        health = w.health(mark)
        problem = health.problem(self.config.health)
        if health.was_reset:  # the state is MuJoCo's defaults now, not the house: nothing to blame on contact
            raise SkillFailure(FailureKind.PHYSICS_UNSTABLE, phase, f"the physics became unstable ({problem})")
        if problem is not None:
            node = self._robot_in_deepest_contact()
            if node is not None:  # the position-controlled arm or base forced into furniture
                what = f"{{node:{node}}}" if node >= 0 else "a wall"
                raise SkillFailure(FailureKind.COLLISION, phase, f"the robot pressed into {what}", node=node)
            raise SkillFailure(FailureKind.PHYSICS_UNSTABLE, phase, f"the physics became unstable ({problem})")
        if self.monitor_collisions:
            self._check_collisions(phase)
        for hook in self.frame_hooks:
            hook(w, self.caption)
        if w.time > self.deadline:
            raise SkillFailure(FailureKind.TIMEOUT, phase, f"it ran out of time while {phase.replace('_', ' ')}")

    def hold(self, seconds: float, phase: str) -> None:
        for _ in range(max(1, int(round(seconds / self.config.control_dt)))):
            self.step(phase)

    def _robot_in_deepest_contact(self) -> int | None:
        """Node (-1 for walls) the robot touches in the deepest contact, or None if that contact is not the robot's."""
        d = self.world.data
        if d.ncon == 0:
            return None
        c = d.contact[int(np.argmin(d.contact.dist[: d.ncon]))]
        mine = c.geom1 in self.robot_geoms
        if mine == (c.geom2 in self.robot_geoms):
            return None
        other = c.geom2 if mine else c.geom1
        node = self.world.scene.index.body_owner.get(int(self.world.model.geom_bodyid[other]))
        return -1 if node is None else node

    def touched_nodes(self, exclude: frozenset[int] = frozenset()) -> list[int]:
        """Scene nodes (fixtures and props, not in `exclude`) the robot is touching now, sorted."""
        m, d = self.world.model, self.world.data
        owner = self.world.scene.index.body_owner
        nodes = set()
        for c in d.contact[: d.ncon]:
            mine = c.geom1 in self.robot_geoms
            if mine == (c.geom2 in self.robot_geoms):
                continue
            node = owner.get(int(m.geom_bodyid[c.geom2 if mine else c.geom1]))
            if node is not None and node not in exclude:
                nodes.add(int(node))
        return sorted(nodes)

    def _check_collisions(self, phase: str) -> None:
        m, d = self.world.model, self.world.data
        force = np.zeros(6)
        for i in range(d.ncon):
            c = d.contact[i]
            mine = c.geom1 in self.robot_geoms
            if mine == (c.geom2 in self.robot_geoms):
                continue
            other = c.geom2 if mine else c.geom1
            body = int(m.geom_bodyid[other])
            if body in self.prop_bodies or body in self.ignore_collision_bodies:
                continue
            mujoco.mj_contactForce(m, d, i, force)
            if force[0] > self.config.collision_force:
                node = self.world.scene.index.body_owner.get(body)
                what = f"{{node:{node}}}" if node is not None else "a wall"
                raise SkillFailure(FailureKind.COLLISION, phase, f"the robot collided with {what}", node=node)

    def timed_ik(self, fn, *args, **kwargs):
        t0 = time.perf_counter()
        try:
            return fn(*args, **kwargs)
        finally:
            self.ik_seconds += time.perf_counter() - t0
