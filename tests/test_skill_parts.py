"""Pieces of the skills: IK convergence, the occupancy grid and path planner, the verbaliser."""

import math

import mink
import numpy as np
import pytest

from embodied.physics.world import World
from embodied.scene.draft import FACING, SceneDraft
from skills.actions import Action
from skills.context import SkillContext
from skills.grasping import top_rotation
from skills.ik import pose_error, se3
from skills.navigation import NavConfig, plan_path
from skills.occupancy import OccupancyGrid
from skills.results import FailureKind, SkillFailure
from skills.verbalize import failure_sentence, success_sentence


@pytest.fixture(scope="module")
def world():
    d = SceneDraft("parts", rooms=[("kitchen", 5.0, 4.0), ("livingroom", 4.0, 4.0)], door_between=True, door_states={"OPEN"})
    d.add_fixture("kitchentable", 2.5, 2.0)
    d.add_fixture("fridge", 1.0, 0.41, FACING["+y"])
    d.place_robot(2.5, 0.9, math.pi / 2)
    return World.from_spec(d.finish())


def test_ik_error_shrinks_to_tolerance(world):
    ctx = SkillContext(world)
    target = se3([2.6, 1.75, 0.95], top_rotation(np.array([1.0, 0.0, 0.0])))
    ctx.ik.begin(ctx.controller.q(), near=target.translation())
    errors = []
    for _ in range(60):
        pos, rot = ctx.ik.solve(target, dt=0.05, iterations=2)
        errors.append(pos)
    assert errors[-1] < ctx.ik.config.position_tolerance
    assert all(b <= a + 1e-3 for a, b in zip(errors, errors[1:], strict=False))  # it never grows
    assert errors[0] > errors[-1]


def test_ik_reports_unreachable_targets(world):
    ctx = SkillContext(world)
    far = se3([4.8, 3.8, 2.3], np.eye(3))
    assert ctx.ik.plan(ctx.controller.q(), [far]) is None


def test_occupancy_grid_marks_furniture_and_inflates(world):
    grid = OccupancyGrid(world)
    assert not grid.is_free((2.5, 2.0))  # under the table
    assert grid.is_free((2.5, 1.0))  # open floor in front of it
    assert not grid.is_free((0.1, 2.0))  # against the west wall: inflated by the robot's radius
    assert grid.footprint_free(2.5, 1.0, 0.0, grid.config.base_half)


def test_path_planner_goes_through_the_doorway(world):
    grid = OccupancyGrid(world)
    path = plan_path(grid, (2.5, 1.0), (7.0, 2.0), NavConfig())
    assert np.allclose(path[0], (2.5, 1.0)) and np.allclose(path[-1], (7.0, 2.0))
    assert any(abs(p[0] - 5.0) < 0.6 and 1.4 < p[1] < 2.6 for p in path)  # via the doorway at x = 5
    for a, b in zip(path, path[1:], strict=False):
        assert grid.segment_free(a, b)


def test_path_planner_reports_a_blocked_goal():
    d = SceneDraft("shut", rooms=[("kitchen", 4.0, 4.0), ("bedroom", 4.0, 4.0)], door_between=True, door_states={"CLOSED"})
    world = World.from_spec(d.finish())
    with pytest.raises(SkillFailure) as err:
        plan_path(OccupancyGrid(world), (2.0, 2.0), (6.0, 2.0), NavConfig())
    assert err.value.kind is FailureKind.PATH_BLOCKED


def test_verbaliser_names_objects_as_the_script_did():
    names = {12: "apple", 5: "fridge"}
    a = Action("PUTIN", (12, 5), ("food_apple", "fridge"))
    assert failure_sentence(a, "{1} is closed", names) == "[PUTIN] <food_apple> (12) <fridge> (5) failed: <fridge> (5) is closed."
    b = Action("GRAB", (7,))
    text = failure_sentence(b, "the arm cannot reach {0} from any base pose near {node:4}", {7: "mug", 4: "kitchencabinet"})
    assert text == "[GRAB] <mug> (7) failed: the arm cannot reach <mug> (7) from any base pose near <kitchencabinet> (4)."
    assert success_sentence(b, {7: "mug"}) == "[GRAB] <mug> (7) succeeded."


def test_pose_error_is_a_metric():
    a = se3([0, 0, 0], np.eye(3))
    b = se3([0.3, 0.4, 0], mink.SO3.from_z_radians(0.5).as_matrix())
    pos, rot = pose_error(a, b)
    assert pos == pytest.approx(0.5) and rot == pytest.approx(0.5)
