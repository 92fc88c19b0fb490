"""The benchmark as a `dm_env.Environment`, for dm_control and Acme users: the same episodes as the
Gymnasium environment (`embodied.gym_env`), in dm_env's conventions.

    from embodied.dm_env_adapter import HouseholdDmEnv
    env = HouseholdDmEnv(split="train", symbolic=True, seed=0)
    step = env.reset()                       # TimeStep(FIRST, reward=None, discount=None, observation)
    step = env.step("[WALK] <fridge> (92)")  # TimeStep(MID or LAST, reward, discount, observation)

Observation: a dict with `text` (the task, the scene and the last step's feedback, exactly the
Gymnasium observation), `goal_condition_rate` (float, 0 to 1) and `step_succeeded` (1 when the
last action ran, 0 when it failed or was malformed; 1 on FIRST). Action: one script line (a
string). Reward 1.0 on the step that makes every goal condition hold, which ends the episode with
discount 0; running out of `max_steps` ends it with discount 1 (a truncation: the task could still
be done, so value bootstraps). dm_env's protocol rather than Gymnasium's: `step` on a fresh
environment, or after a LAST step, starts a new episode and returns its FIRST step. Each new
episode's task is drawn by the adapter's seeded generator, so one seed gives one sequence of tasks.
"""

from __future__ import annotations

import dm_env
import numpy as np
from dm_env import specs

from embodied.gym_env import HouseholdTextEnv
from embodied.scene.spec import SceneSpec
from embodied.tasks.spec import TaskSpec


class HouseholdDmEnv(dm_env.Environment):
    def __init__(self, split: str = "train", symbolic: bool = True, dataset: str | None = None, max_steps: int = 60,
                 tasks: list[TaskSpec] | None = None, scene: SceneSpec | None = None, seed: int = 0):  # fmt: skip
        self._env = HouseholdTextEnv(split, symbolic, dataset, max_steps, tasks, scene)
        self._rng = np.random.default_rng(seed)
        self._needs_reset = True

    @property
    def task(self) -> TaskSpec | None:
        """The current episode's task (None before the first reset)."""
        return self._env.task

    def reset(self, task_id: str | None = None) -> dm_env.TimeStep:
        """A new episode: the task `task_id`, or one drawn by the adapter's generator."""
        seed = int(self._rng.integers(2**31))
        text, info = self._env.reset(seed=seed, options={"task_id": task_id} if task_id else None)
        self._needs_reset = False
        return dm_env.restart(self._observation(text, info["gcr"], True))

    def step(self, action) -> dm_env.TimeStep:
        if self._needs_reset:
            return self.reset()
        text, reward, terminated, truncated, info = self._env.step(str(np.asarray(action).item()))
        observation = self._observation(text, info["gcr"], info["success"])
        if terminated or truncated:
            self._needs_reset = True
            return dm_env.termination(reward, observation) if terminated else dm_env.truncation(reward, observation)
        return dm_env.transition(reward, observation)

    @staticmethod
    def _observation(text: str, gcr: float, succeeded: bool) -> dict:
        return {"text": np.array(text, dtype=object), "goal_condition_rate": np.float64(gcr), "step_succeeded": np.int32(succeeded)}

    def observation_spec(self) -> dict:
        return {
            "text": specs.StringArray((), name="text"),
            "goal_condition_rate": specs.BoundedArray((), np.float64, 0.0, 1.0, name="goal_condition_rate"),
            "step_succeeded": specs.BoundedArray((), np.int32, 0, 1, name="step_succeeded"),
        }

    def action_spec(self) -> specs.StringArray:
        return specs.StringArray((), name="action")

    def reward_spec(self) -> specs.Array:
        return specs.BoundedArray((), np.float64, 0.0, 1.0, name="reward")

    def discount_spec(self) -> specs.BoundedArray:
        return specs.BoundedArray((), np.float64, 0.0, 1.0, name="discount")

    def close(self) -> None:
        self._env.close()
