"""A physics blow-up is a typed failure that ends the episode, even when MuJoCo hides it.

MuJoCo answers a NaN or a runaway value by resetting the data to the model's defaults, so right
after it the state is finite again: the robot at the origin, doors shut, time near zero. A
NaN injected into a prop's or the robot's qpos mid-skill, and a velocity MuJoCo rejects, must
all come back as PHYSICS_UNSTABLE; the episode ends there, is scored on the last state before
the blow-up, and the next episode in the same process runs as if nothing had happened."""

import mujoco
import numpy as np
import pytest

import embodied.episodes.runner as runner_module
from embodied.episodes.runner import EpisodeConfig, run_episode
from embodied.physics.health import StepMark, check_health
from embodied.physics.world import World
from skills.actions import Action
from skills.executor import SkillExecutor
from skills.results import FailureKind
from tests.support.kitchen import IDS, SPEC, ScriptedPlanner, kitchen_task


def _prop_qpos(world: World, node: int) -> int:
    return world.scene.index.props[node].qpos_adr


def nan_in_prop(world: World) -> None:
    world.data.qpos[_prop_qpos(world, IDS["book"])] = np.nan


def nan_in_robot(world: World) -> None:
    world.data.qpos[world.scene.index.robot.joint_qpos_adr["base_x"]] = np.nan


def runaway_velocity(world: World) -> None:
    world.data.qvel[world.scene.index.props[IDS["apple"]].dof_adr] = 1e12  # past MuJoCo's own limit: it resets


class CorruptOnce:
    """A frame hook that corrupts the world once, after `after` control steps of the skill."""

    def __init__(self, corrupt, after: int = 20):
        self.corrupt, self.after, self.calls = corrupt, after, 0

    def __call__(self, world: World, caption: str) -> None:
        self.calls += 1
        if self.calls == self.after:
            self.corrupt(world)


def test_check_health_sees_the_reset_that_the_state_hides():
    world = World.from_spec(SPEC)
    world.step(50)
    mark = StepMark.of(world.data)
    nan_in_prop(world)
    mujoco.mj_step(world.model, world.data, nstep=10)
    health = check_health(world.data, mark)
    assert health.finite  # what a state-only check sees: no NaN anywhere
    assert health.was_reset and "reset" in health.problem()


@pytest.mark.parametrize("corrupt", [nan_in_prop, nan_in_robot, runaway_velocity])
def test_a_blow_up_mid_skill_is_physics_unstable(corrupt):
    world = World.from_spec(SPEC)
    ex = SkillExecutor(world)
    ex.frame_hooks.append(CorruptOnce(corrupt))
    result = ex.execute(Action("WALK", (IDS["fridge"],)))
    assert result.kind is FailureKind.PHYSICS_UNSTABLE, result.message
    assert "MuJoCo reset the simulation" in result.message


def test_settling_through_a_blow_up_is_reported():
    world = World.from_spec(SPEC)
    nan_in_prop(world)
    report = world.settle(0.1)
    assert report.was_reset and not report.stable


def _plan():
    return [f"[WALK] <cup> ({IDS['cup']})", f"[GRAB] <cup> ({IDS['cup']})"]


def test_the_episode_ends_on_the_blow_up_and_the_next_one_is_unaffected(monkeypatch):
    task, cfg = kitchen_task(), EpisodeConfig(feedback="env", max_corrections=2, goal_feedback=False)
    before = run_episode(task, ScriptedPlanner(_plan()), cfg, scene=SPEC)
    assert before["sr"] == 0.0 and before["exec"] == 1.0  # the plan runs; the apple is not the goal

    make_backend = runner_module.make_backend

    def corrupted(*args, **kwargs):
        backend = make_backend(*args, **kwargs)
        backend.executor.frame_hooks.append(CorruptOnce(nan_in_robot, after=30))
        return backend

    monkeypatch.setattr(runner_module, "make_backend", corrupted)
    blown = run_episode(task, ScriptedPlanner(_plan()), cfg, scene=SPEC)
    monkeypatch.undo()
    last = blown["rounds"][-1]
    assert last["failure_kind"] == "PHYSICS_UNSTABLE" and blown["ended_early"]
    assert len(blown["rounds"]) == 1 and blown["exec"] == 0.0  # no correction is asked for in a reset house
    assert last["steps"][-1]["changes"] == {}  # no facts read off MuJoCo's defaults

    after = run_episode(task, ScriptedPlanner(_plan()), cfg, scene=SPEC)
    keys = ("sr", "gcr", "exec", "env_interactions", "sim_seconds")
    assert {k: after[k] for k in keys} == {k: before[k] for k in keys}
    assert [s["message"] for s in after["rounds"][0]["steps"]] == [s["message"] for s in before["rounds"][0]["steps"]]


@pytest.mark.parametrize("field, value", [("qpos", np.nan), ("qpos", -np.inf), ("qvel", np.nan), ("qvel", np.inf)])
def test_check_health_sees_a_nan_or_an_infinity_in_the_state(field, value):
    world = World.from_spec(SPEC)
    data = mujoco.MjData(world.model)
    getattr(data, field)[3] = value
    health = check_health(data)
    assert not health.finite and "NaN or infinite" in health.problem()
    assert check_health(mujoco.MjData(world.model)).problem() is None
