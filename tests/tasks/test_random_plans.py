"""Template-free plans for the world model: each drawn step may run where it stands (a failing
plan fails at its last), the expert plan survives the insertions, the draws are seeded, and the
world model's examples built from them carry the symbolic executor's labels."""

import numpy as np

from embodied.execution.symbolic import SymbolicExecutor
from embodied.state.symbolic import SymbolicState
from embodied.tasks.corrupt import Corruption, expert_action
from embodied.tasks.pddl import EXPERT_VERBS
from embodied.tasks.random_plans import draw_step, random_plan, step_candidates, with_inserted_steps
from planner.lm.roles import Role
from planner.training.world_model import WorldModelConfig, world_model_examples
from tests.support.tiny_lm import GRAPH, PLAN, tiny_example


def _start() -> SymbolicState:
    return SymbolicState.from_graph(GRAPH)


def _runs(plan: tuple[str, ...]) -> list[bool]:
    executor = SymbolicExecutor(_start())
    return [executor.execute(expert_action(line)).success for line in plan]


def test_random_plans_run_step_by_step_and_only_a_failing_one_fails_at_its_last_step():
    rng, failing = np.random.default_rng(0), 0
    for _ in range(40):
        plan = random_plan(_start(), rng)
        assert plan and all(expert_action(line).verb in EXPERT_VERBS for line in plan)
        runs = _runs(plan)
        assert all(runs[:-1])
        failing += not runs[-1]
    assert 5 < failing < 35  # both kinds of plan are drawn


def test_random_plans_are_seeded():
    assert [random_plan(_start(), np.random.default_rng(3)) for _ in range(3)] == [
        random_plan(_start(), np.random.default_rng(3)) for _ in range(3)
    ]
    draws = {random_plan(_start(), np.random.default_rng(s)) for s in range(10)}
    assert len(draws) > 5


def test_a_drawn_step_may_run_or_not_as_asked():
    state, rng = _start(), np.random.default_rng(1)
    candidates = step_candidates(state, rng)
    assert any(a.verb == "WALK" for a in candidates) and any(a.verb != "WALK" for a in candidates)
    for runs in (True, False):
        for _ in range(10):
            action = draw_step(candidates, runs, state, rng)
            assert action is not None and SymbolicExecutor(state).execute(action).success == runs


def test_inserted_steps_keep_the_expert_plan_in_order_and_can_break_it():
    rng, outcomes = np.random.default_rng(0), set()
    for _ in range(30):
        plan = with_inserted_steps(PLAN, _start(), rng, count=2)
        assert len(PLAN) + 1 <= len(plan) <= len(PLAN) + 2  # none inserted after a step that fails
        rest = iter(plan)
        assert all(line in rest for line in PLAN)  # a subsequence
        outcomes.add(tiny_example().outcome(plan).kind)
    assert "success" in outcomes and len(outcomes) > 1


def test_world_model_examples_add_inserted_and_random_plans_with_the_executors_labels():
    e = tiny_example(goal=(("INSIDE", *_goal_nodes()),))
    cfg = WorldModelConfig(corruptions=2, corruption_kinds=(Corruption.REPEAT_STEP, Corruption.DROP_STEP), inserted=2, random_plans=3)
    examples = world_model_examples([e], cfg, pairs=[], seed=0)
    assert len(examples) == 1 + 2 + 2 + 3 and all(x.role is Role.STEP_WORLD_MODEL for x in examples)
    assert len(examples[1].draft) == len(PLAN) + 1  # a step repeated first
    assert len(examples[2].draft) == len(PLAN) - 1  # then a drop
    for x in examples:
        trace = e.outcome(x.draft)
        runs = len(x.draft) if trace.step is None else trace.step
        assert x.target[:runs] == ("ok",) * runs and x.target[runs] == trace.kind


def _goal_nodes() -> tuple[int, int]:
    from tests.support.kitchen import kitchen_task

    (goal,) = kitchen_task().goal
    return goal.node, goal.target
