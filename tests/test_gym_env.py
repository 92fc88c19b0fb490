"""The Gymnasium wrapper: text in, text out, reward on success, malformed lines as feedback."""

import gymnasium as gym
import pytest
from gymnasium.utils.env_checker import check_env

import embodied.gym_env  # noqa: F401  (registers the environment)
from embodied.gym_env import ENV_ID, HouseholdTextEnv
from tests.support.kitchen import SPEC, kitchen_task


def test_expert_plan_earns_the_reward():
    task = kitchen_task()
    env = HouseholdTextEnv(tasks=[task], symbolic=True, scene=SPEC)
    env.reset(seed=0)
    rewards = []
    for line in task.expert_plan:
        obs, reward, terminated, truncated, info = env.step(line)
        rewards.append(reward)
        assert info["success"], info["message"]
    assert rewards[-1] == 1.0 and terminated and sum(rewards) == 1.0
    assert obs.startswith("Feedback: ") and "succeeded" in obs


def _small_tasks():
    from embodied.tasks.dataset import DatasetConfig, iter_tasks
    from embodied.tasks.spec import TaskSpec

    return [t for t in iter_tasks(DatasetConfig.small(), ("train",)) if isinstance(t, TaskSpec)]


def test_malformed_action_is_feedback_and_steps_are_bounded():
    env = gym.make(ENV_ID, tasks=_small_tasks(), symbolic=True, max_steps=2)
    obs, info = env.reset(seed=3)
    assert "Task:" in obs and info["task_id"]
    obs, reward, terminated, truncated, info = env.step("please tidy up")
    assert reward == 0.0 and not terminated and not truncated and info["kind"] == "INVALID_ARGUMENT"
    obs, reward, terminated, truncated, info = env.step("[FLY] <cup> (3)")
    assert truncated and "valid actions" in obs
    env.close()


@pytest.mark.slow
def test_passes_the_gymnasium_checker():
    env = HouseholdTextEnv(tasks=_small_tasks(), symbolic=True)
    check_env(env, skip_render_check=True)


def test_an_ended_episode_must_be_reset():
    """After the goal is reached the episode is over: no second reward, `step` asks for `reset`."""
    from gymnasium.error import ResetNeeded

    task = kitchen_task()
    env = HouseholdTextEnv(tasks=[task], symbolic=True, scene=SPEC)
    with pytest.raises(ResetNeeded):
        env.step(task.expert_plan[0])
    env.reset(seed=0)
    for line in task.expert_plan:
        _, reward, terminated, _, _ = env.step(line)
    assert terminated and reward == 1.0
    with pytest.raises(ResetNeeded):
        env.step(task.expert_plan[-1])
    env.reset(seed=0)  # and a reset starts a new one
    assert env.step(task.expert_plan[0])[1] == 0.0


def test_observations_stay_in_the_observation_space():
    """A megabyte action of non-ASCII text comes back as feedback inside the declared space."""
    env = HouseholdTextEnv(tasks=_small_tasks(), symbolic=True)
    obs, _ = env.reset(seed=1)
    assert env.observation_space.contains(obs)
    for action in ("[GRAB] <tasse à café> (3)", "ü" * 1_000_000, "[WALK] <" + "é" * 300_000 + "> (2)"):
        obs, *_ = env.step(action)
        assert env.observation_space.contains(obs), (len(obs), {c for c in obs if not c.isascii()})
