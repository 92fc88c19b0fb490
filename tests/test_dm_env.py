"""The dm_env adapter, checked with dm_env's own test mixin and on an episode that ends."""

import dm_env
from absl.testing import absltest
from dm_env import test_utils

from embodied.dm_env_adapter import HouseholdDmEnv
from tests.support.kitchen import SPEC, kitchen_task


def _env(max_steps: int = 60) -> HouseholdDmEnv:
    return HouseholdDmEnv(tasks=[kitchen_task()], symbolic=True, scene=SPEC, max_steps=max_steps)


class HouseholdDmEnvTest(test_utils.EnvironmentTestMixin, absltest.TestCase):
    """dm_env's contract, with an action sequence that reaches LAST twice: the expert plan (a
    termination), then malformed lines until the step budget (a truncation)."""

    def make_object_under_test(self):
        return _env(max_steps=3)

    def make_action_sequence(self):
        plan = list(kitchen_task().expert_plan)
        yield from plan[:3]  # three steps of the plan end the episode (budget 3) unless it is done
        yield from ["not a line"] * 8


def test_the_expert_plan_terminates_with_reward_one_and_discount_zero():
    env, task = _env(), kitchen_task()
    step = env.step("anything")  # a fresh environment's step starts an episode
    assert step.first() and step.observation["goal_condition_rate"] == 0.0 and env.task.id == task.id
    for line in task.expert_plan:
        step = env.step(line)
        assert step.observation["step_succeeded"] == 1
    assert step.last() and step.reward == 1.0 and step.discount == 0.0 and step.observation["goal_condition_rate"] == 1.0
    assert env.step(task.expert_plan[0]).step_type is dm_env.StepType.FIRST  # after LAST, a new episode


def test_the_step_budget_truncates_with_discount_one_and_bad_lines_are_feedback():
    env = _env(max_steps=2)
    env.reset()
    step = env.step("please tidy up")
    assert step.mid() and step.observation["step_succeeded"] == 0 and "Feedback:" in str(step.observation["text"])
    step = env.step("[FLY] <cup> (3)")
    assert step.last() and step.discount == 1.0 and step.reward == 0.0
