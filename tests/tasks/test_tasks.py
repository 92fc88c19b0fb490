"""Tasks: every template yields valid tasks whose expert plans replay symbolically; the planner
solves hand-built goals and refuses impossible ones; datasets are deterministic with disjoint splits."""

import json
from functools import cache

import numpy as np
import pytest

from embodied.errors import UsageError
from embodied.execution.symbolic import SymbolicExecutor
from embodied.state.declared import declared_state
from embodied.state.goals import GoalCondition
from embodied.tasks.dataset import SPLITS, DatasetConfig, build_dataset, load_split, make_task, novel_templates, split_plan, task_by_id
from embodied.tasks.pddl import NoPlanError, expert_plan
from embodied.tasks.spec import TaskSpec, task_scene
from embodied.tasks.templates import TEMPLATES
from tests.support.kitchen import IDS, SPEC

SCENES = range(0, 12)


@cache
def _task(name: str, seed: int, k: int) -> TaskSpec | str:
    """`make_task` on the training config, shared by the tests below (each task costs a plan search)."""
    return make_task(TEMPLATES[name], seed, k, "train", DatasetConfig())


def test_at_least_twenty_templates():
    assert len(TEMPLATES) >= 20


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(TEMPLATES))
def test_template_makes_valid_tasks(name):
    cfg = DatasetConfig()
    tasks = [t for seed in SCENES for k in range(2) if isinstance(t := _task(name, seed, k), TaskSpec)]
    assert tasks, f"{name} made no task in scenes {list(SCENES)}"
    for task in tasks[:3]:
        start = declared_state(task_scene(task))
        assert not all(g.holds(start) for g in task.goal)
        assert cfg.min_steps <= len(task.expert_plan) <= cfg.max_steps
        assert task.title and task.description and "{" not in task.title + task.description
        ex = SymbolicExecutor(start)
        from embodied.script.actions import to_action
        from embodied.script.parser import parse_line

        for line in task.expert_plan:
            assert ex.execute(to_action(parse_line(line))).success, line
        assert all(g.holds(ex.state) for g in task.goal)
        assert TaskSpec.from_json(json.loads(json.dumps(task.to_json()))) == task


def _identified(task: TaskSpec, node: int, start) -> bool:
    """The task's words pick out `node`: its class is alone in the house, its id is written, or it
    is the only one in a room named by a kind that the house has once."""
    from embodied.tasks.query import display

    text = (task.title + " " + task.description).lower()
    cls = start.nodes[node].class_name
    same = [n for n, s in start.nodes.items() if s.class_name == cls]
    if len(same) == 1 or f"({node})" in text:
        return True
    room = start.room_of(node)
    kind = start.nodes[room].class_name if room is not None else None
    rooms_of_kind = [r for r, s in start.nodes.items() if s.kind == "room" and s.class_name == kind]
    alone = sum(start.room_of(n) == room for n in same) == 1
    return bool(kind) and len(rooms_of_kind) == 1 and alone and f"in the {display(kind).lower()}" in text


# Its goal is every open door of a room, which the words name as a set ("the open doors in the kitchen").
GOALS_NAMED_AS_SETS = {"close_kitchen_doors"}


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(set(TEMPLATES) - GOALS_NAMED_AS_SETS))
def test_task_words_name_every_goal_object(name):
    tasks = [t for seed in SCENES for k in range(2) if isinstance(t := _task(name, seed, k), TaskSpec)]
    for task in tasks:
        start = declared_state(task_scene(task))
        for g in task.goal:
            for node in (g.node, *(() if g.relation == "STATE" else (g.target,))):
                assert _identified(task, node, start), f"{task.id}: {task.description!r} does not single out {node}"


@pytest.mark.slow
def test_titles_vary_within_a_template():
    titles = {t.title for name in TEMPLATES for seed in SCENES if isinstance(t := _task(name, seed, 0), TaskSpec)}
    assert len(titles) >= 2 * len(TEMPLATES)


def test_expert_plan_on_a_hand_built_goal():
    state = declared_state(SPEC)
    goal = (GoalCondition("INSIDE", IDS["milk"], IDS["cabinet"]), GoalCondition("STATE", IDS["fridge"], "CLOSED"))
    plan = expert_plan(state, goal)
    verbs = [a.verb for a in plan]
    assert verbs.index("OPEN") < verbs.index("GRAB") < verbs.index("PUTIN") < verbs.index("CLOSE")


def test_impossible_goal_has_no_plan():
    state = declared_state(SPEC)
    with pytest.raises(NoPlanError):
        expert_plan(state, (GoalCondition("INSIDE", IDS["cup"], IDS["table"]),))  # a table is no container


def test_splits_hold_out_scenes_and_forty_percent_of_templates():
    cfg = DatasetConfig()
    plan = split_plan(cfg)
    novel = novel_templates(cfg)
    assert abs(len(novel) / len(TEMPLATES) - 0.4) < 0.5 / len(TEMPLATES) + 1e-9
    assert set(plan["train"][1]).isdisjoint(novel) and set(plan["novel_task"][1]) == set(novel)
    assert set(plan["train"][0]).isdisjoint(plan["novel_scene"][0])


@pytest.mark.slow
def test_dataset_is_deterministic(tmp_path):
    a = build_dataset(tmp_path / "a", DatasetConfig.small())
    b = build_dataset(tmp_path / "b", DatasetConfig.small())
    assert a == b
    for split in SPLITS:
        assert (tmp_path / "a" / f"{split}.jsonl").read_bytes() == (tmp_path / "b" / f"{split}.jsonl").read_bytes()
    assert sum(s["tasks"] for s in a["splits"].values()) > 0
    assert (tmp_path / "a" / "README.md").exists()
    ids = [json.loads(line)["id"] for split in SPLITS for line in (tmp_path / "a" / f"{split}.jsonl").read_text().splitlines()]
    assert len(ids) == len(set(ids))
    first = json.loads((tmp_path / "a" / "train.jsonl").read_text().splitlines()[0])
    assert task_by_id(first["id"], DatasetConfig.small()).to_json() == first


def test_task_ids_name_what_is_wrong():
    with pytest.raises(KeyError, match="valid templates"):
        task_by_id("no_such_template-s1-0")
    with pytest.raises(KeyError, match="not a task id"):
        task_by_id("garbage")


@pytest.mark.slow
def test_template_sampling_uses_its_seed():
    cfg = DatasetConfig()
    a = [make_task(TEMPLATES["set_the_table"], s, 0, "train", cfg) for s in SCENES]
    b = [make_task(TEMPLATES["set_the_table"], s, 0, "train", cfg) for s in SCENES]
    assert a == b
    assert np.mean([isinstance(t, TaskSpec) for t in a]) > 0


@pytest.mark.slow
def test_expert_plans_do_not_depend_on_the_hash_seed():
    """pyperplan iterates over sets of fact strings; plans must not change with PYTHONHASHSEED."""
    import os
    import subprocess
    import sys

    code = (
        "from embodied.tasks.dataset import make_task, DatasetConfig\n"
        "from embodied.tasks.templates import TEMPLATES\n"
        "for name in ('set_the_table', 'switch_off_devices', 'put_away_groceries', 'tidy_living_room'):\n"
        "    t = make_task(TEMPLATES[name], 106, 0, 'train', DatasetConfig())\n"
        "    print(name, t if isinstance(t, str) else '|'.join(t.expert_plan))\n"
    )
    env = lambda seed: {**os.environ, "PYTHONHASHSEED": seed}  # noqa: E731
    runs = [subprocess.run([sys.executable, "-c", code], env=env(s), capture_output=True, text=True, check=True).stdout for s in ("1", "2")]
    assert runs[0] == runs[1]
    assert runs[0].count("[WALK]") >= 4  # the tasks exist and have plans


def test_fresh_houses_are_drawn_reproducibly_from_seeds_no_dataset_or_training_run_uses(tmp_path):
    from embodied.tasks.fresh import FRESH_SEEDS, check_fresh_split, fresh_dataset, fresh_seeds
    from planner.training.procedural_tasks import TrainingData

    seeds = fresh_seeds(30, seed=3)
    assert seeds == fresh_seeds(30, seed=3) != fresh_seeds(30, seed=4) and len(set(seeds)) == 30
    used = {*DatasetConfig().train_scenes, *DatasetConfig().novel_scenes, *TrainingData().scenes, *TrainingData().validation_scenes}
    assert all(s in FRESH_SEEDS for s in seeds) and not used & set(seeds) and FRESH_SEEDS.start > max(used)
    folder = fresh_dataset(1, seed=3, root=tmp_path)
    tasks = load_split(folder / "novel_scene.jsonl")
    assert tasks and {t.scene.seed for t in tasks} == set(fresh_seeds(1, seed=3))
    assert (folder / "train.jsonl").read_text() == ""
    with pytest.raises(UsageError, match="valid: novel_scene, both_novel"):
        check_fresh_split("train")


def test_a_plural_name_takes_a_plural_verb_in_every_wording():
    import re
    from collections import defaultdict

    from embodied.tasks.query import agreeing

    for template in TEMPLATES.values():
        for wording in template.descriptions:
            text = agreeing(wording.format_map(defaultdict(lambda: "bananas")), ["bananas"])
            assert not re.search(r"\bbananas (goes|is|belongs|needs)\b", text), text
    assert agreeing("The apple goes into the fridge.", ["apple"]) == "The apple goes into the fridge."
    assert task_by_id("store_leftovers-s8-0").description == "The bananas go into the fridge; leave the fridge closed."
