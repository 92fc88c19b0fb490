"""`SkillContext`: what every skill works with (world, controller, IK, grids) and what persists
between skills (the held object and where it came from), plus the assisted-grasp welds."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import mujoco
import numpy as np

from embodied.physics.world import World
from embodied.scene.builder import GRASP_WELD_PREFIX
from embodied.state.symbolic import SymbolicState
from skills.control import ControlConfig, Controller
from skills.ik import IKConfig, WholeBodyIK
from skills.navigation import BasePose, NavConfig
from skills.occupancy import GridConfig, OccupancyGrid

# The grid is rebuilt once a door, drawer or prop has moved this far (m; quaternion units for
# turns). Building one is a few milliseconds, asked for several times per skill with only the robot
# moving; a millimetre is far below the 5 cm cells, so reusing it changes nothing the robot can use.
GRID_REUSE_TOLERANCE = 0.001


@dataclass(frozen=True)
class SkillConfig:
    """Parameters shared by all skills (metres, seconds, radians)."""

    control: ControlConfig = field(default_factory=ControlConfig)
    ik: IKConfig = field(default_factory=IKConfig)
    nav: NavConfig = field(default_factory=NavConfig)
    grid: GridConfig = field(default_factory=GridConfig)
    reach_speed: float = 0.35  # m/s of the gripper in free space
    fine_speed: float = 0.12  # m/s for the last centimetres of an approach, a lift or a release
    pregrasp_offset: float = 0.12  # m
    lift_height: float = 0.12  # m
    assisted_grasp: bool = True
    approach_attempts: int = 2  # base poses tried when the arm is stopped on its way to a grasp or a placement
    open_success_fraction: float = 0.7
    budgets: tuple[tuple[str, float], ...] = (
        ("navigate", 90.0), ("grab", 60.0), ("place", 60.0), ("articulate", 60.0), ("switch", 45.0), ("default", 45.0),
    )  # fmt: skip  # s of simulated time per skill; successful skills in the harness took up to 45 s

    def budget(self, kind: str) -> float:
        table = dict(self.budgets)
        return table.get(kind, table["default"])


@dataclass
class HeldObject:
    node_id: int
    weld_id: int
    mode: str  # 'top' or 'front'
    source: tuple[int, str] | None  # (host node, region) it was taken from, for PUTOBJBACK
    tilt: float = 0.0  # rad a top grasp's gripper leans from vertical, away from the robot


class SkillContext:
    def __init__(self, world: World, config: SkillConfig | None = None):
        self.world = world
        self.config = config or SkillConfig()
        self.controller = Controller(world, self.config.control)
        self.ik = WholeBodyIK(world, self.config.ik)
        self.held: HeldObject | None = None
        m = world.model
        self._welds = {
            m.eq(e).name[len(GRASP_WELD_PREFIX) :]: e for e in range(m.neq) if (m.eq(e).name or "").startswith(GRASP_WELD_PREFIX)
        }
        self.gripper_body = m.body("robot/gripper").id
        self._grid: OccupancyGrid | None = None
        self._grid_key: tuple | None = None
        robot = world.scene.index.robot.body_ids
        self._movable_bodies = np.array([b for b in range(m.nbody) if m.body_weldid[b] != 0 and b not in robot], dtype=int)
        self.ik.base_free = self._base_free

    # ---- queries ------------------------------------------------------------------------------
    def state(self) -> SymbolicState:
        return self.world.state()

    def grid(self) -> OccupancyGrid:
        """An occupancy grid of the current state (the held object does not count): the last one
        while nothing but the robot has moved by GRID_REUSE_TOLERANCE, else a fresh one."""
        ignore = self._held_bodies()
        d, bodies = self.world.data, self._movable_bodies
        key = (ignore, np.round(d.xpos[bodies] / GRID_REUSE_TOLERANCE).astype(int).tobytes(),
               np.round(d.xquat[bodies] / GRID_REUSE_TOLERANCE).astype(int).tobytes())  # fmt: skip
        if self._grid is None or key != self._grid_key:
            self._grid, self._grid_key = OccupancyGrid(self.world, self.config.grid, ignore_bodies=ignore), key
        return self._grid

    def forget_grid(self) -> None:
        """Furniture moved (a door opened): the cached grid is stale."""
        self._grid = self._grid_key = None

    def _base_free(self, poses: np.ndarray) -> np.ndarray:
        """Whether the base's footprint is clear at each pose (n, 3) of (x, y, yaw): (n,) bool."""
        grid = self._grid or self.grid()
        return grid.footprints_free(poses, self.config.grid.base_half)

    def _held_bodies(self) -> frozenset[int]:
        """The held object's body, which no occupancy grid counts."""
        return frozenset({self.world.scene.index.props[self.held.node_id].body_id}) if self.held else frozenset()

    def base_free_without(self, bodies: frozenset[int]) -> Callable[[np.ndarray], np.ndarray]:
        """A footprint check like `_base_free` against the current state without `bodies` (and
        without the held object), on a grid of its own."""
        grid = OccupancyGrid(self.world, self.config.grid, ignore_bodies=self._held_bodies() | bodies)
        half = self.config.grid.base_half
        return lambda poses: grid.footprints_free(poses, half)

    def static_base_free(self) -> Callable[[np.ndarray], np.ndarray]:
        """A footprint check against what cannot give way: walls and the fixed carcasses of
        furniture. Doors, drawers and props are left out: while a door is pulled, IK's own
        constraints keep the base off its leaf, and a room door's free leaf swings aside."""
        return self.base_free_without(frozenset(self._movable_bodies.tolist()))

    def base_pose(self) -> BasePose:
        q = self.controller.q()
        return BasePose(float(q[0]), float(q[1]), float(q[2]))

    def class_names(self) -> dict[int, str]:
        return {n: i.class_name for n, i in self.world.scene.index.nodes.items()}

    def body_pose(self, body: int) -> tuple[np.ndarray, np.ndarray]:
        d = self.world.data
        return d.xpos[body].copy(), d.xmat[body].reshape(3, 3).copy()

    # ---- assisted grasp -----------------------------------------------------------------------
    def weld_id(self, body: int) -> int:
        return self._welds[self.world.model.body(body).name]

    def attach(self, body: int) -> int:
        """Activate the gripper weld to `body` at the current relative pose; returns the weld id."""
        m, d = self.world.model, self.world.data
        e = self.weld_id(body)
        qg_inv = np.zeros(4)
        mujoco.mju_negQuat(qg_inv, d.xquat[self.gripper_body])
        rel_p = np.zeros(3)
        mujoco.mju_rotVecQuat(rel_p, d.xpos[body] - d.xpos[self.gripper_body], qg_inv)
        rel_q = np.zeros(4)
        mujoco.mju_mulQuat(rel_q, qg_inv, d.xquat[body])
        m.eq_data[e, 0:3] = 0.0
        m.eq_data[e, 3:6] = rel_p
        m.eq_data[e, 6:10] = rel_q
        m.eq_data[e, 10] = 1.0
        d.eq_active[e] = 1
        return e

    def detach(self, weld_id: int) -> None:
        self.world.data.eq_active[weld_id] = 0

    def track_held(self, prop: int) -> None:
        """Tell IK about the object now in the hand (its collision box in the gripper frame)."""
        from embodied.scene.catalog import prop_class

        d = self.world.data
        cls = prop_class(self.world.scene.index.nodes[prop].class_name)
        body = self.world.scene.index.props[prop].body_id
        half = np.array([cls.size[0], cls.size[0], cls.size[1]]) if cls.shape == "cylinder" else np.array(cls.size)
        g_rot = d.xmat[self.gripper_body].reshape(3, 3)
        b_rot = d.xmat[body].reshape(3, 3)
        center_world = d.xpos[body] + b_rot @ np.array([0.0, 0.0, half[2]])
        center = g_rot.T @ (center_world - d.xpos[self.gripper_body])
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, (g_rot.T @ b_rot).reshape(9))
        self.ik.hold(center, half * 1.05, quat)

    def _finger_bodies(self) -> tuple[set[int], set[int]]:
        """Body ids the left and the right finger touch now."""
        m, d = self.world.model, self.world.data
        rb = self.world.scene.index.robot
        left: set[int] = set()
        right: set[int] = set()
        for c in d.contact[: d.ncon]:
            for mine, other in ((c.geom1, c.geom2), (c.geom2, c.geom1)):
                if mine in rb.left_finger_geom_ids:
                    left.add(int(m.geom_bodyid[other]))
                elif mine in rb.right_finger_geom_ids:
                    right.add(int(m.geom_bodyid[other]))
        return left, right

    def finger_props(self) -> list[int]:
        """Node ids of the props either finger touches now."""
        left, right = self._finger_bodies()
        return [node for node, p in self.world.scene.index.props.items() if p.body_id in left | right]

    def finger_contacts(self, body: int) -> tuple[bool, bool]:
        """Whether the left and the right finger touch `body`."""
        left, right = self._finger_bodies()
        return body in left, body in right
