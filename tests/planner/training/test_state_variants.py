"""State variants (`planner.training.state_variants`): more training tasks from one task by flipping the start
states of its objects; each keeps the task's words and gets its own expert plan."""

import pytest

from embodied.state.declared import declared_state
from embodied.tasks.dataset import DatasetConfig, iter_tasks
from embodied.tasks.spec import StateEdit, TaskSpec, apply_edits
from planner.training.examples import example_of, house
from planner.training.state_variants import FLIPPABLE, is_variant, state_variants


@pytest.fixture(scope="module")
def tasks() -> list[TaskSpec]:
    cfg = DatasetConfig(train_scenes=(0,), novel_scenes=(), tasks_per_pair=1)
    return [t for t in iter_tasks(cfg, ("train",)) if isinstance(t, TaskSpec)]


def _start(task: TaskSpec):
    return declared_state(apply_edits(house(task.scene), task.initial_edits))


def test_a_variant_differs_in_flippable_states_only_and_its_own_expert_plan_reaches_the_goal(tasks):
    variants = [(t, v) for t in tasks for v in state_variants(t, 2)]
    assert len(variants) >= 3
    changed_plans = 0
    for task, variant in variants:
        assert (variant.title, variant.description, variant.goal, variant.scene) == (task.title, task.description, task.goal, task.scene)
        before, after = _start(task), _start(variant)
        diff = {n for n in before.nodes if before.states_of(n) != after.states_of(n)}
        assert diff, "a variant changes at least one start state"
        set_by_task = {e.node for e in task.initial_edits if isinstance(e, StateEdit)}
        for n in diff:
            assert before.states_of(n) ^ after.states_of(n) <= set(FLIPPABLE) and n not in set_by_task
            assert before.nodes[n].kind != "door"
        assert before.edges == after.edges  # nothing moved: only states
        assert not all(g.holds(after) for g in variant.goal)
        assert example_of(variant).outcome(variant.expert_plan).sentence is None  # its own plan reaches the goal
        assert is_variant(variant.id) and not is_variant(task.id)
        changed_plans += variant.expert_plan != task.expert_plan
    assert changed_plans >= len(variants) // 2  # a flipped state mostly changes what has to be done


def test_variants_are_the_same_for_the_same_seed(tasks):
    task = next(t for t in tasks if state_variants(t, 1))
    assert state_variants(task, 3, seed=4) == state_variants(task, 3, seed=4)
    assert len({v.id for v in state_variants(task, 3)}) == len(state_variants(task, 3))
