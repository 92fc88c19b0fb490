"""Whole-body IK with mink over the base, the torso lift and the arm.

The IK model is the robot plus the scene's static collision geometry (walls, fixture carcasses),
so `CollisionAvoidanceLimit` keeps the arm and gripper off the furniture. The base's planar
joints are confined to a window around its pose when the manipulation began, so IK adjusts the
base slightly but never drives it across the room. `solve` integrates the reference configuration;
`plan` runs IK offline to decide reachability before anything moves.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import mink
import mujoco
import numpy as np

from embodied.paths import ROBOT_XML
from embodied.physics.world import World
from embodied.scene import contact_groups as cg
from embodied.state.readout import geom_aabbs
from skills.control import ROBOT_JOINTS

ARM_JOINTS = ROBOT_JOINTS[:10]  # IK moves these; the fingers are commanded directly
COLLIDING_LINKS = ("forearm_link", "forearm_roll_geom", "wrist_link", "palm", "left_finger_link", "right_finger_link",
                   "left_pad", "right_pad", "upper_arm_link", "base_body", "base_bumper", "mast", "carriage")  # fmt: skip
BASE_LINKS = ("base_body", "base_bumper", "mast", "carriage")
BASE_STEP = 0.02  # m between footprint checks when fitting the base window
PLAN_STEP = 0.1  # m between waypoints when `plan` checks a straight gripper path
PLAN_WAYPOINT_TOLERANCE = 0.03  # m allowed at intermediate waypoints
# IK iterations between convergence checks in `plan`: checking every 2 was faster, but it ends a plan
# less converged, and CLOSE of a door taken by its free edge was then stopped by the door.
PLAN_CHECK_EVERY = 10


@dataclass(frozen=True)
class IKConfig:
    position_tolerance: float = 0.01  # m
    orientation_tolerance: float = 0.08  # rad
    base_window: float = 0.3  # m the base may move during one manipulation
    base_yaw_window: float = 0.6  # rad
    posture_cost: float = 0.005
    base_cost: float = 0.02  # posture cost on base dofs, so IK prefers moving the arm
    damping: float = 1e-3
    collision_distance: float = 0.01  # m kept between arm links and furniture
    collision_radius: float = 1.0  # m: furniture geoms closer than this to the target are avoided
    max_pairs: int = 36
    velocity_limits: tuple[tuple[str, float], ...] = (
        ("base_x", 0.25), ("base_y", 0.25), ("base_yaw", 0.3), ("torso_lift", 0.35),
        ("shoulder_pan", 1.5), ("shoulder_lift", 1.5), ("elbow", 1.5), ("forearm_roll", 2.5),
        ("wrist_pitch", 2.5), ("wrist_roll", 3.0),
    )  # fmt: skip


def pose_error(a: mink.SE3, b: mink.SE3) -> tuple[float, float]:
    """(position m, rotation rad) distance between two poses."""
    delta = a.inverse() @ b
    return float(np.linalg.norm(a.translation() - b.translation())), float(np.linalg.norm(delta.rotation().log()))


def interpolator(a: mink.SE3, b: mink.SE3) -> Callable[[float], mink.SE3]:
    """`a.interpolate(b, alpha)` as a function of alpha, with the log taken once: a reach asks for
    a waypoint on the same segment every IK step."""
    delta = (a.inverse() @ b).log()
    return lambda alpha: a @ mink.SE3.exp(alpha * delta)


class WholeBodyIK:
    """mink IK for the gripper's `grasp` site, on a copy of the robot amid static furniture."""

    def __init__(self, world: World, config: IKConfig | None = None):
        self.config = cfg = config or IKConfig()
        self.world = world
        spec = mujoco.MjSpec()
        spec.compiler.degree = False
        # The robot hangs from a mount with a locked joint: mink drops collision pairs between a body
        # and its parent, and a base attached straight to the world would count every piece of
        # static furniture as its parent, so base-furniture avoidance would silently vanish.
        mount = spec.worldbody.add_body(name="robot_mount")
        # (range [0, 0] would mean "unlimited" to MuJoCo, so the lock is a hair wide)
        mount.add_joint(name="robot_mount_lock", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 0, 1], range=[-1e-6, 1e-6])
        mount.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.01, 0, 0], contype=0, conaffinity=0, mass=1.0)
        spec.attach(mujoco.MjSpec.from_file(str(ROBOT_XML)), prefix="robot/", frame=mount.add_frame())
        m, d = world.model, world.data
        self.static_names: dict[str, int] = {}  # IK geom name -> scene geom id
        idx = world.scene.index
        movable = idx.robot.body_ids | {p.body_id for p in idx.props.values()}
        parts: dict[int, mujoco.MjsBody] = {}  # scene body id -> IK mocap body (doors, drawers, switches)
        for g in range(m.ngeom):
            body = int(m.geom_bodyid[g])
            if body in movable or not m.geom_contype[g] or m.geom_type[g] == mujoco.mjtGeom.mjGEOM_PLANE:
                continue
            name = f"static/{g}"
            kwargs = {"name": name, "type": m.geom_type[g], "size": list(m.geom_size[g]), "contype": cg.STATIC[0],
                      "conaffinity": cg.STATIC[1]}  # fmt: skip
            if m.body_weldid[body] == 0:
                spec.worldbody.add_geom(pos=list(d.geom_xpos[g]), quat=list(_mat_to_quat(d.geom_xmat[g])), **kwargs)
            else:  # articulated: a mocap copy whose pose is refreshed from the simulation in `begin`
                if body not in parts:
                    parts[body] = spec.worldbody.add_body(name=f"part/{body}", mocap=True)
                parts[body].add_geom(pos=list(m.geom_pos[g]), quat=list(m.geom_quat[g]), **kwargs)
            self.static_names[name] = g
        # Stands in for a held object. Collision bits as a prop's: mink pairs only geoms whose bits
        # would collide, and with (0, 0) it silently drops every pair of the held object. (The IK
        # model is never stepped, so the bits serve those distance checks only.)
        spec.body("robot/gripper").add_geom(
            name="robot/held", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.01, 0.01, 0.01], contype=cg.PROP[0], conaffinity=cg.PROP[1]
        )
        self.model = spec.compile()
        self._held_geom = self.model.geom("robot/held").id
        # footprint check, set by the skill context: base poses (n, 3) of (x, y, yaw) -> free (n,) bool
        self.base_free: Callable[[np.ndarray], np.ndarray] | None = None
        self._holding = False
        self._parts = [(self.model.body(f"part/{b}").mocapid[0], b) for b in parts]
        self._scene_ids = np.array(list(self.static_names.values()), dtype=int)
        self._ik_ids = np.array([self.model.geom(n).id for n in self.static_names], dtype=int)
        self.configuration = mink.Configuration(self.model)
        self.qadr = np.array([self.model.jnt_qposadr[self.model.joint(f"robot/{j}").id] for j in ROBOT_JOINTS])
        self.task = mink.FrameTask("robot/grasp", "site", position_cost=1.0, orientation_cost=0.5, lm_damping=1e-3)
        nv = self.model.nv
        cost = np.full(nv, cfg.posture_cost)
        for j in ("base_x", "base_y", "base_yaw"):
            cost[self.model.jnt_dofadr[self.model.joint(f"robot/{j}").id]] = cfg.base_cost
        self.posture = mink.PostureTask(self.model, cost=cost)
        self.velocity_limit = mink.VelocityLimit(
            self.model, {"robot_mount_lock": 1e-6, **{f"robot/{j}": v for j, v in cfg.velocity_limits}}
        )
        self._limits: list = []
        self._arm_geoms = [self.model.geom(f"robot/{n}").id for n in COLLIDING_LINKS]
        self._base_geoms = [self.model.geom(f"robot/{n}").id for n in BASE_LINKS]

    # ---- the held object ----------------------------------------------------------------------
    def hold(self, center: np.ndarray, half: np.ndarray, quat: np.ndarray) -> None:
        """Carry a box (in the gripper body's frame) so IK keeps the held object off furniture too."""
        g, m = self._held_geom, self.model
        m.geom_pos[g], m.geom_size[g], m.geom_quat[g] = center, half, quat
        m.geom_rbound[g] = float(np.linalg.norm(half))
        m.geom_aabb[g] = np.concatenate([np.zeros(3), half])
        m.geom_sameframe[g] = mujoco.mjtSameFrame.mjSAMEFRAME_NONE  # compiled as "at the body's frame", which ignores geom_pos
        self._holding = True

    def release(self) -> None:
        self._holding = False

    # ---- setup per manipulation ----------------------------------------------------------------
    def begin(
        self,
        q_robot: np.ndarray,
        near: np.ndarray | None = None,
        avoid: frozenset[int] = frozenset(),
        base_only: frozenset[int] = frozenset(),
    ) -> None:
        """Start from measured joints `q_robot`; confine the base around it; avoid furniture near `near`.

        `avoid` holds scene geom ids the arm may touch (the support under a prop, a grasped handle);
        `base_only` holds geoms only the base must keep clear of (the door leaf being pulled).
        """
        cfg = self.config
        q = self.configuration.q.copy()
        q[self.qadr] = q_robot
        m = self.model
        windows = (
            ("base_x", cfg.base_window),
            ("base_y", cfg.base_window),
            ("base_yaw", cfg.base_yaw_window),
            ("left_finger", 1e-4),
            ("right_finger", 1e-4),
        )  # fingers are frozen: commanded directly
        for j, w in windows:
            jid = m.joint(f"robot/{j}").id
            center = q_robot[ROBOT_JOINTS.index(j)]
            m.jnt_limited[jid] = 1
            m.jnt_range[jid] = (center - w, center + w)
        if self.base_free is not None:
            self._fit_base_window(q_robot)
        self._sync_parts()
        self.configuration.update(q)
        self.posture.set_target(q.copy())  # regularise towards where the robot is: no null-space drift
        self._limits = [mink.ConfigurationLimit(m), self.velocity_limit]
        groups = []
        if near is not None:  # furniture near the target, and near the base (which IK may move too)
            base_xyz = np.array([q_robot[0], q_robot[1], 0.3])
            pairs = self._nearby_static(near, avoid | base_only, also=base_xyz)
            if pairs:
                groups.append((self._arm_geoms + ([self._held_geom] if self._holding else []), pairs))
        if self._holding:  # a wide object brought out of a low shelf would swing into the robot's own base
            groups.append(([self._held_geom], self._base_geoms))
        if base_only:
            groups.append((self._base_geoms, [m.geom(f"static/{g}").id for g in base_only if f"static/{g}" in self.static_names]))
        if groups:
            self._limits.append(mink.CollisionAvoidanceLimit(
                m, groups, minimum_distance_from_collisions=cfg.collision_distance,
                collision_detection_distance=cfg.collision_distance + 0.04,
            ))  # fmt: skip

    def avoided_pairs(self) -> list[tuple[str, str]]:
        """Names of the geom pairs the current manipulation keeps apart, as mink kept them (it drops
        pairs whose collision bits would never collide, and pairs on one body or parent and child)."""
        m = self.model
        limits = [lim for lim in self._limits if isinstance(lim, mink.CollisionAvoidanceLimit)]
        return [(m.geom(a).name, m.geom(b).name) for lim in limits for a, b in lim.geom_id_pairs]

    def _sync_parts(self) -> None:
        wd = self.world.data
        for mocap, body in self._parts:
            self.configuration.data.mocap_pos[mocap] = wd.xpos[body]
            self.configuration.data.mocap_quat[mocap] = wd.xquat[body]

    def follow_parts(self) -> None:
        """Refresh moving furniture (a door being opened) from the simulation."""
        self._sync_parts()
        self.configuration.update()

    def _fit_base_window(self, q_robot: np.ndarray) -> None:
        """Shrink the base window to where the base's footprint stays clear of furniture.

        A hard joint-range bound, because linearised collision constraints let a turning base's
        corners creep into furniture a few millimetres per step."""
        m, cfg = self.model, self.config
        x, y, yaw = (float(v) for v in q_robot[:3])
        steps = np.arange(BASE_STEP, cfg.base_window + 1e-9, BASE_STEP)
        for j, axis in (("base_x", 0), ("base_y", 1)):
            jid = m.joint(f"robot/{j}").id
            lo, hi = m.jnt_range[jid]
            for sign in (-1.0, 1.0):
                poses = np.tile([x, y, yaw], (len(steps), 1))
                poses[:, axis] += sign * steps
                reach = free_run(steps, self.base_free(poses))
                if sign < 0:
                    lo = max(lo, (x if axis == 0 else y) - reach)
                else:
                    hi = min(hi, (x if axis == 0 else y) + reach)
            m.jnt_range[jid] = (lo, hi)
        jid = m.joint("robot/base_yaw").id
        turns = np.arange(0.1, cfg.base_yaw_window + 1e-9, 0.1)
        both = self.base_free(np.array([[x, y, yaw + sign * t] for sign in (1.0, -1.0) for t in turns]))
        turn = free_run(turns, both[: len(turns)] & both[len(turns) :])
        m.jnt_range[jid] = (yaw - turn, yaw + turn)

    def recenter_base(self) -> None:
        """Move the base window to the reference base pose (long motions such as a door's arc),
        shrunk to where the footprint stays clear (walls beside a door the base backs away with).
        A reference whose footprint is no longer clear (the yaw the window allowed turned a corner
        into a cell) keeps the window it has: a window fitted from there could not be trusted."""
        cfg, m = self.config, self.model
        q = self.configuration.q
        q_robot = q[self.qadr]
        if self.base_free is not None and not bool(self.base_free(q_robot[None, :3])[0]):
            return
        for j, w in (("base_x", cfg.base_window), ("base_y", cfg.base_window), ("base_yaw", cfg.base_yaw_window)):
            jid = m.joint(f"robot/{j}").id
            center = q[m.jnt_qposadr[jid]]
            m.jnt_range[jid] = (center - w, center + w)
        if self.base_free is not None:
            self._fit_base_window(q_robot)
        self._limits[0] = mink.ConfigurationLimit(m)

    def _nearby_static(self, near: np.ndarray, avoid: frozenset[int], also: np.ndarray | None = None) -> list[int]:
        """IK geom ids of the furniture geoms closest to `near` (or, horizontally, to `also`)."""
        lo, hi = geom_aabbs(self.world.model, self.world.data, self._scene_ids)
        dist = np.linalg.norm(np.clip(near, lo, hi) - near, axis=1)
        if also is not None:
            dist = np.minimum(dist, np.linalg.norm((np.clip(also, lo, hi) - also)[:, :2], axis=1) + 0.2)
        if avoid:
            dist[np.isin(self._scene_ids, list(avoid))] = np.inf
        order = np.argsort(dist)[: self.config.max_pairs]
        return [int(self._ik_ids[i]) for i in order if dist[i] < self.config.collision_radius]

    # ---- solving -----------------------------------------------------------------------------
    def q_robot(self) -> np.ndarray:
        return self.configuration.q[self.qadr].copy()

    def site_pose(self) -> mink.SE3:
        return self.configuration.get_transform_frame_to_world("robot/grasp", "site")

    def solve(self, target: mink.SE3, dt: float, iterations: int = 1, orientation: bool = True) -> tuple[float, float]:
        """Advance the reference configuration towards `target`; returns the remaining error."""
        self.task.set_orientation_cost(0.5 if orientation else 0.0)
        self.task.set_target(target)
        for _ in range(iterations):
            try:
                v = mink.solve_ik(
                    self.configuration, [self.task, self.posture], dt, solver="daqp", damping=self.config.damping, limits=self._limits
                )
            except mink.NoSolutionFound:
                break
            self.configuration.integrate_inplace(v, dt)
        pos, rot = pose_error(self.site_pose(), target)
        return pos, (rot if orientation else 0.0)

    def plan(
        self,
        q_robot: np.ndarray,
        targets: list[mink.SE3],
        near: np.ndarray | None = None,
        avoid: frozenset[int] = frozenset(),
        iterations: int = 200,
        orientation: bool = True,
    ) -> list[np.ndarray] | None:
        """Kinematic check: IK solutions (robot joint vectors) reaching each target in turn from
        `q_robot`, or None when one of them cannot be reached within tolerance."""
        self.begin(q_robot, near, avoid)
        cfg = self.config
        solutions = []
        here = self.site_pose()
        if targets:  # the transfer rises (or sinks) to the first target's height before crossing over
            first = targets[0].translation()
            via = np.array([*here.translation()[:2], max(first[2], here.translation()[2]) + 0.03])
            path = [mink.SE3.from_rotation_and_translation(targets[0].rotation(), via), *targets]
        for k, target in enumerate(path):
            # Follow the straight segment in steps, as the arm will under physics.
            steps = max(1, int(np.ceil(pose_error(here, target)[0] / PLAN_STEP)))
            along = interpolator(here, target)
            for i in range(1, steps + 1):
                waypoint = along(i / steps)
                tol = cfg.position_tolerance if i == steps else PLAN_WAYPOINT_TOLERANCE
                for _ in range(iterations // PLAN_CHECK_EVERY):
                    pos, rot = self.solve(waypoint, dt=0.05, iterations=PLAN_CHECK_EVERY, orientation=orientation)
                    if pos < tol and rot < (cfg.orientation_tolerance if i == steps else 0.3):
                        break
                else:
                    return None
            here = target
            if k > 0:
                solutions.append(self.q_robot())
        return solutions

    def converged(self, target: mink.SE3, orientation: bool = True, tolerance: float | None = None) -> bool:
        pos, rot = pose_error(self.site_pose(), target)
        return pos < (tolerance or self.config.position_tolerance) and (not orientation or rot < self.config.orientation_tolerance)


def free_run(steps: np.ndarray, free: np.ndarray) -> float:
    """The last of `steps` before the first one that is not `free` (0 when the first is not)."""
    blocked = np.flatnonzero(~free)
    k = int(blocked[0]) if blocked.size else len(steps)
    return float(steps[k - 1]) if k else 0.0


def _mat_to_quat(mat: np.ndarray) -> np.ndarray:
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.asarray(mat, float).reshape(9))
    return q


def se3(position, rotation: np.ndarray) -> mink.SE3:
    """mink pose from a position (3,) and a rotation matrix (3, 3)."""
    return mink.SE3.from_rotation_and_translation(mink.SO3.from_matrix(np.asarray(rotation, float)), np.asarray(position, float))
