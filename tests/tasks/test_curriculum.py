"""The compositional curriculum: tasks like any other (a plan that reaches their goal), every verb
of the catalog, and the honesty rules: no held-out template's goal signature or wording, no
held-out or validation house in training."""

from collections import Counter

import pytest

from embodied.errors import UsageError
from embodied.execution.outcome import PlanEnd, plan_outcome
from embodied.state.declared import declared_state
from embodied.tasks.curriculum import (
    CURRICULUM,
    AtomKind,
    goal_signature,
    held_out_signatures,
    house_curriculum,
    uses_held_out_wording,
)
from embodied.tasks.dataset import VALIDATION, VALIDATION_SCENES, DatasetConfig, make_task, novel_templates
from embodied.tasks.spec import task_scene
from embodied.tasks.splits import split_tasks, validation_tasks
from embodied.tasks.templates import TEMPLATES
from planner.training.procedural_tasks import TrainingData

HOUSES = (0, 3, 1000, 1001)


@pytest.fixture(scope="module")
def tasks():
    return [t for seed in HOUSES for t in house_curriculum(seed, 12)[0]]


def _names(task) -> dict[int, str]:
    return {n: s.class_name for n, s in declared_state(task_scene(task)).nodes.items()}


def test_a_curriculum_task_is_a_task_its_expert_plan_solves(tasks):
    assert len(tasks) >= 20
    for t in tasks:
        assert t.template == CURRICULUM and t.id.startswith(CURRICULUM) and len(t.goal) >= 1
        assert plan_outcome(declared_state(task_scene(t)), t.goal, t.expert_plan).kind == PlanEnd.SUCCESS, t.id
        assert t.description.endswith(".") and t.title[0].isupper()


def test_the_curriculum_asks_for_every_kind_of_atom_and_its_plans_use_every_verb(tasks):
    states = Counter(str(g.target) for t in tasks for g in t.goal if g.relation == "STATE")
    placements = Counter(str(g.relation) for t in tasks for g in t.goal if g.relation != "STATE")
    assert {"ON", "OFF", "OPEN", "CLOSED", "CLEAN"} <= set(states) and {"ON", "INSIDE"} <= set(placements)
    verbs = {line.split("]")[0][1:] for t in tasks for line in t.expert_plan}
    assert {"PUTIN", "PUTBACK", "SWITCHON", "SWITCHOFF", "OPEN", "CLOSE", "WASH", "WIPE"} <= verbs
    assert len(AtomKind) == 8


def test_no_curriculum_task_has_a_held_out_templates_goal_signature(tasks):
    """The exclusion is real: held-out tasks made by their own templates have signatures in the set."""
    held_out = held_out_signatures()
    made = [make_task(TEMPLATES[n], 0, 0, "novel_task", DatasetConfig()) for n in novel_templates(DatasetConfig())]
    made = [t for t in made if not isinstance(t, str)]
    assert made and all(goal_signature(t.goal, _names(t)) in held_out for t in made)
    assert not [t.id for t in tasks if goal_signature(t.goal, _names(t)) in held_out]


def test_no_curriculum_text_uses_a_held_out_templates_wording(tasks):
    """Held-out tasks' own titles and descriptions are recognised; no curriculum text is one."""
    made = [make_task(TEMPLATES[n], 3, k, "novel_task", DatasetConfig()) for n in novel_templates(DatasetConfig()) for k in range(2)]
    made = [t for t in made if not isinstance(t, str)]
    assert made and all(uses_held_out_wording(t.title) and uses_held_out_wording(t.description) for t in made)
    assert not [t.id for t in tasks if uses_held_out_wording(t.title) or uses_held_out_wording(t.description)]


def test_training_refuses_held_out_and_validation_houses():
    with pytest.raises(UsageError, match="held out"):
        TrainingData(scenes=(0, 100)).check()
    with pytest.raises(UsageError, match="validation houses"):
        TrainingData(scenes=(0, VALIDATION_SCENES[0])).check()


@pytest.mark.slow
def test_the_validation_split_is_training_templates_and_curriculum_in_the_validation_houses():
    tasks = validation_tasks(VALIDATION_SCENES[:2])  # what split_tasks(VALIDATION) builds, in two of its ten houses
    seen = set(TrainingData().templates())
    assert {t.scene.seed for t in tasks} <= set(VALIDATION_SCENES) and {t.split for t in tasks} == {VALIDATION}
    assert {t.template for t in tasks} <= seen | {CURRICULUM} and CURRICULUM in {t.template for t in tasks}
    with pytest.raises(UsageError, match="without --dataset"):
        split_tasks(VALIDATION, "runs/some-dataset")
