"""The mobile manipulator: tracking, gravity compensation, no self-collision, footprint and reach."""

import mujoco
import numpy as np
import pytest

from embodied.paths import ROBOT_XML
from embodied.physics.world import World
from embodied.scene import contact_groups as cg
from embodied.scene.builder import STOW_POSTURE
from embodied.scene.draft import SceneDraft

ARM = ("shoulder_pan", "shoulder_lift", "elbow", "forearm_roll", "wrist_pitch", "wrist_roll")


@pytest.fixture
def world() -> World:
    draft = SceneDraft("empty", rooms=[("livingroom", 6.0, 6.0)])
    draft.place_robot(3.0, 3.0)
    return World.from_spec(draft.finish())


def _command(world: World, targets: dict[str, float]) -> None:
    for j, v in targets.items():
        world.data.ctrl[world.scene.index.robot.actuator_ids[j]] = v


def _q(world: World, joint: str) -> float:
    return float(world.data.qpos[world.scene.index.robot.joint_qpos_adr[joint]])


def test_holds_the_stowed_posture_under_gravity(world):
    world.step(1000)
    for j, v in STOW_POSTURE.items():
        assert abs(_q(world, j) - v) < 0.01, j


def test_tracks_joint_targets_and_error_shrinks(world):
    targets = {
        "base_x": 3.4,
        "base_y": 2.7,
        "base_yaw": 0.8,
        "torso_lift": 0.6,
        "shoulder_pan": 0.5,
        "shoulder_lift": 0.3,
        "elbow": -0.6,
        "forearm_roll": 0.4,
        "wrist_pitch": 0.5,
        "wrist_roll": -0.3,
    }
    _command(world, targets)
    errors = []
    for _ in range(6):
        world.step(100)
        errors.append(max(abs(_q(world, j) - v) for j, v in targets.items()))
    assert errors[-1] < 0.01
    assert errors[-1] < errors[0]


def test_no_self_collision_in_any_posture(world):
    rng = np.random.default_rng(0)
    m, d = world.model, world.data
    robot_geoms = world.scene.index.robot.geom_ids
    for _ in range(30):
        for j in ARM:
            lo, hi = m.jnt_range[m.joint(f"robot/{j}").id]
            d.qpos[world.scene.index.robot.joint_qpos_adr[j]] = rng.uniform(lo, hi)
        mujoco.mj_forward(m, d)
        for c in d.contact[: d.ncon]:
            assert not (c.geom1 in robot_geoms and c.geom2 in robot_geoms)
    for g in robot_geoms:
        if m.geom_contype[g] or m.geom_conaffinity[g]:
            assert (m.geom_contype[g], m.geom_conaffinity[g]) == cg.ROBOT


def test_footprint_fits_a_doorway(world):
    m, d = world.model, world.data
    base = world.scene.index.robot.base_body_id
    pts = []
    for g in world.scene.index.robot.geom_ids:
        if m.geom_bodyid[g] == base and m.geom_contype[g]:
            half = m.geom_size[g]
            for sx in (-1, 1):
                for sy in (-1, 1):
                    pts.append(d.geom_xpos[g][:2] + d.geom_xmat[g].reshape(3, 3)[:2, :2] @ (half[:2] * [sx, sy]))
    pts = np.array(pts) - d.xpos[base][:2]
    radius = np.linalg.norm(pts, axis=1).max()
    width = np.ptp(pts[:, 1])
    assert width < 0.5 and radius < 0.8 / 2 + 0.05


def test_reach_spans_floor_to_a_high_shelf(world):
    m, d = world.model, world.data
    q = world.scene.index.robot.joint_qpos_adr
    site = world.scene.index.robot.grasp_site_id
    d.qpos[q["torso_lift"]] = m.jnt_range[m.joint("robot/torso_lift").id][1]
    d.qpos[q["shoulder_lift"]], d.qpos[q["elbow"]] = -0.6, 0.0
    mujoco.mj_forward(m, d)
    high = d.site_xpos[site].copy()
    d.qpos[q["torso_lift"]] = 0.0
    d.qpos[q["shoulder_lift"]], d.qpos[q["elbow"]], d.qpos[q["wrist_pitch"]] = 1.0, 0.5, 0.0
    mujoco.mj_forward(m, d)
    low = d.site_xpos[site].copy()
    base = d.xpos[world.scene.index.robot.base_body_id]
    assert high[2] >= 1.6 and np.linalg.norm(high[:2] - base[:2]) > 0.4
    assert low[2] <= 0.1


def test_robot_xml_documents_its_cameras():
    spec = mujoco.MjSpec.from_file(str(ROBOT_XML))
    assert {c.name for c in spec.cameras} == {"head", "wrist"}
    assert {a.name for a in spec.actuators} >= {"left_finger", "right_finger", "torso_lift"}
