"""The rollout video: a camera that turns with the base slowly, each step's outcome in colour, and a
closing card with the episode's outcome."""

import mujoco
import numpy as np
import pytest

from embodied.physics.world import World
from embodied.render.renderer import RenderConfig
from embodied.render.video import FAIL_COLOR, OK_COLOR, SmoothFollow, VideoRecorder
from tests.support.kitchen import SPEC

pytestmark = pytest.mark.slow  # physics and rendering


@pytest.fixture(scope="module")
def world() -> World:
    return World.from_spec(SPEC)


def _turn_base(world: World, yaw: float) -> None:
    adr = world.scene.index.robot.joint_qpos_adr["base_yaw"]
    world.data.qpos[adr] = yaw
    mujoco.mj_forward(world.model, world.data)


def test_the_camera_pans_slowly_after_the_base_turns_and_keeps_the_hand_in_front(world):
    follow = SmoothFollow(world.model)
    _turn_base(world, 0.0)
    start = follow.update(world.data).azimuth
    _turn_base(world, np.pi / 2)  # a quarter turn at once
    steps = []
    for _ in range(20):
        world.data.time += 0.1
        steps.append(follow.update(world.data).azimuth)
    moves = np.abs(np.diff([start, *steps]))
    assert moves.max() < 15.0  # degrees a frame at 10 frames a second: no swing
    assert abs(steps[-1] - start - 90.0) < 10.0  # and it gets there within two seconds
    hand = world.data.site_xpos[follow.hand]
    assert np.linalg.norm(follow.cam.lookat[:2] - hand[:2]) < 1.0  # looks near the hand


def _colour_in_band(frame: np.ndarray, colour: tuple[int, int, int], rows: slice) -> int:
    return int((np.abs(frame[rows].astype(int) - colour).sum(-1) < 30).sum())


def test_outcomes_are_coloured_and_the_video_ends_on_an_outcome_card(world):
    rec = VideoRecorder(world.model, fps=5, config=RenderConfig(320, 240))
    rec.note, rec.note_ok = "[WALK] <fridge> (3) succeeded.", True
    rec.add_frame(world.data, "1.1 [WALK] <fridge> (3)")
    rec.note, rec.note_ok = "[GRAB] <cup> (4) failed: the gripper closed on nothing.", False
    rec.add_frame(world.data, "1.2 [GRAB] <cup> (4)")
    rec.card(["Task not done: Put the cup away (SR 0, GCR 0.00)", "", "Ended (budget): the plan failed"], ok=False, seconds=2)
    ok, failed, card = rec.frames[0], rec.frames[1], rec.frames[-1]
    assert _colour_in_band(ok, OK_COLOR, slice(0, 40)) > 20 and _colour_in_band(failed, FAIL_COLOR, slice(0, 40)) > 20
    assert len(rec.frames) == 2 + 10 and card.mean() < failed.mean()  # two seconds of a dimmed still
    assert _colour_in_band(card, FAIL_COLOR, slice(40, 200)) > 20  # its first line: the outcome, in the failure colour
    rec.close()


def _in_view(cam: mujoco.MjvCamera, point: np.ndarray, fovy: float) -> bool:
    """Whether `point` lies inside a free camera's cone of view (MuJoCo's lookat / distance / azimuth / elevation)."""
    az, el = np.radians(cam.azimuth), np.radians(cam.elevation)
    forward = np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    eye = np.asarray(cam.lookat) - cam.distance * forward
    to_point = (point - eye) / np.linalg.norm(point - eye)
    return float(np.degrees(np.arccos(np.clip(to_point @ forward, -1, 1)))) < 0.5 * fovy


def test_the_actions_object_is_kept_in_view_with_the_hand(world):
    follow = SmoothFollow(world.model)
    sofa = world.scene.index.nodes[next(f.id for f in world.scene.spec.fixtures if f.class_name == "sofa")].body_id
    far = world.data.xpos[sofa].copy()
    follow.focus = (sofa,)
    for _ in range(60):  # settled on its aim
        world.data.time += 0.1
        cam = follow.update(world.data)
    for point in (far, world.data.site_xpos[follow.hand], world.data.xpos[follow.base]):
        assert _in_view(cam, point, follow.fovy), point
