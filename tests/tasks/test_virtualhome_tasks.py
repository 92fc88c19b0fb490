"""VirtualHome programs as tasks: binding, the two-handed effect replay, the goal, splits, and the
grounded suite (the last group skips without the data)."""

from __future__ import annotations

import json

import pytest

from embodied.execution.symbolic import SymbolicExecutor
from embodied.scene.draft import FACING, SceneDraft
from embodied.state.declared import declared_state
from embodied.state.goals import GoalCondition
from embodied.tasks.pddl import expert_plan
from embodied.tasks.virtualhome_programs import (
    ProgramDoesNotRun,
    ProgramRecord,
    bind_program,
    object_goal,
    parse_steps,
    physical_steps,
    replay_effects,
)
from embodied.tasks.virtualhome_suite import SuiteConfig, novel_titles, split_of, title_key
from skills.actions import Action

EQUIVALENCE = {"cup": ("mug", "waterglass"), "dining_room": ("kitchen",)}


@pytest.fixture()
def kitchen():
    """A kitchen with a fridge, a table, two mugs and an apple on the table."""
    d = SceneDraft("vh_kitchen", rooms=[("kitchen", 5.0, 4.0)])
    fridge = d.add_fixture("fridge", 1.0, 0.4, FACING["+y"])
    table = d.add_fixture("kitchentable", 3.0, 2.0)
    ids = {"fridge": fridge, "table": table}
    for i, cls in enumerate(("mug", "mug", "apple")):
        ids[f"{cls}{i}"] = d.add_prop(cls, on=table, at=(-0.3 + 0.3 * i, 0.0))
    d.place_robot(2.5, 3.0)
    return d.finish(), ids


def run(scene, lines):
    steps = parse_steps(tuple(lines))
    binding = bind_program(steps, scene, EQUIVALENCE)
    steps = physical_steps(steps, binding)
    start = declared_state(scene)
    return binding, replay_effects(steps, binding.nodes, scene, {n: set(s.states) for n, s in start.nodes.items()})


def test_instances_bind_to_different_nodes_of_equivalent_classes(kitchen):
    scene, ids = kitchen
    binding = bind_program(parse_steps(("[GRAB] <cup> (1.1)", "[GRAB] <cup> (2.1)", "[WALK] <dining_room> (1.2)")), scene, EQUIVALENCE)
    assert binding.nodes[("cup", "1.1")] == ids["mug0"] and binding.nodes[("cup", "2.1")] == ids["mug1"]
    assert scene.room(binding.nodes[("dining_room", "1.2")]).class_name == "kitchen" and not binding.missing


def test_effects_replay_with_two_hands_and_the_goal_is_the_difference(kitchen):
    scene, ids = kitchen
    lines = ["[WALK] <sofa> (1.9)", "[GRAB] <cup> (1.1)", "[GRAB] <apple> (1.3)", "[OPEN] <fridge> (1.2)",
             "[PUTBACK] <apple> (1.3) <fridge> (1.2)", "[SIT] <sofa> (1.9)"]  # fmt: skip
    binding, effects = run(scene, lines)
    assert binding.missing == [("sofa", "1.9")]  # no sofa: its WALK and SIT (character facts) are left out
    assert effects.placed == {ids["apple2"]: ("INSIDE", ids["fridge"])}  # PUTBACK into a host without a surface: INSIDE
    assert effects.states == [(ids["fridge"], "OPEN")] and effects.held == [ids["mug0"]]
    goal = object_goal(effects, scene.robot.id)
    assert GoalCondition("HOLDS", scene.robot.id, ids["mug0"]) in goal and len(goal) == 3


def test_steps_virtualhome_would_refuse_mean_the_program_does_not_run(kitchen):
    scene, _ = kitchen
    with pytest.raises(ProgramDoesNotRun, match="both hands"):
        run(scene, ["[GRAB] <mug> (1.1)", "[GRAB] <mug> (2.1)", "[GRAB] <apple> (1.3)"])
    with pytest.raises(ProgramDoesNotRun, match="not a prop"):
        run(scene, ["[GRAB] <fridge> (1.2)"])
    with pytest.raises(ProgramDoesNotRun, match="does not hold"):
        run(scene, ["[PUTBACK] <apple> (1.3) <kitchen_table> (1.4)"])
    with pytest.raises(ProgramDoesNotRun, match="cannot be"):
        run(scene, ["[OPEN] <kitchen_table> (1.4)"])
    with pytest.raises(ProgramDoesNotRun, match="lacks"):
        run(scene, ["[SWITCHON] <light> (1.5)"])  # a change to something the scene does not model


def test_a_node_can_gain_two_states():
    d = SceneDraft("vh_micro", rooms=[("kitchen", 5.0, 4.0)])
    counter = d.add_fixture("kitchencounter", 2.5, 0.4, FACING["+y"])
    micro = d.add_fixture("microwave", 2.5, 0.4, FACING["+y"], mounted_on=counter)
    d.place_robot(2.5, 3.0)
    _, effects = run(d.finish(), ["[SWITCHON] <microwave> (1.1)", "[OPEN] <microwave> (1.1)"])
    assert effects.states == sorted([(micro, "ON"), (micro, "OPEN")])  # both kept, in a fixed order


def test_a_put_back_object_leaves_no_goal(kitchen):
    scene, _ = kitchen
    _, effects = run(scene, ["[GRAB] <apple> (1.3)", "[PUTOBJBACK] <apple> (1.3)", "[OPEN] <fridge> (1.2)", "[CLOSE] <fridge> (1.2)"])
    assert object_goal(effects, scene.robot.id) == ()


def test_holds_goal_is_planned_for_and_read(kitchen):
    scene, ids = kitchen
    start = declared_state(scene)
    goal = (GoalCondition("HOLDS", scene.robot.id, ids["apple2"]),)
    assert not goal[0].holds(start)
    ex = SymbolicExecutor(start)
    for action in expert_plan(start, goal):
        assert ex.execute(action).success
    assert goal[0].holds(ex.state) and goal[0].describe({ids["apple2"]: "apple"}) == f"the robot holds <apple> ({ids['apple2']})"
    assert not GoalCondition("HOLDS", scene.robot.id, ids["mug0"]).holds(ex.state)
    assert ex.execute(Action("PUTBACK", (ids["apple2"], ids["table"]))).success


def test_splits_hold_out_the_novel_scene_and_forty_percent_of_titles():
    records = tuple(ProgramRecord(i, str(i), f"Title {i % 50}", "", (), ()) for i in range(200))
    cfg = SuiteConfig()
    novel = novel_titles(records, cfg)
    assert len(novel) == 20 and novel == novel_titles(records, cfg)
    seen = next(f"Title {i}" for i in range(50) if title_key(f"Title {i}") not in novel)
    held = next(f"Title {i}" for i in range(50) if title_key(f"Title {i}") in novel)
    assert (split_of(seen, 1, novel, cfg), split_of(seen, 6, novel, cfg)) == ("train", "novel_scene")
    assert (split_of(held, 1, novel, cfg), split_of(held, 6, novel, cfg)) == ("novel_task", "both_novel")


# ---- the real programs (skip without the data) ------------------------------------------------


def test_grounded_tasks_have_plans_that_reach_their_goals(virtualhome_data):
    from embodied.episodes.runner import EpisodeConfig, run_episode
    from embodied.tasks.virtualhome_programs import load_programs
    from embodied.tasks.virtualhome_suite import ground
    from planner.registry import make_planner

    programs = load_programs(str(virtualhome_data))
    tasks = [t for r in programs[:120] if not isinstance(t := ground(r, 2, "train", str(virtualhome_data), SuiteConfig()), str)]
    assert len(tasks) >= 10
    for task in tasks:
        assert task.scene.kind == "virtualhome" and task.metadata["program"] and task.expert_plan
        record = run_episode(task, make_planner("oracle"), EpisodeConfig(symbolic=True))
        assert record["sr"] == 1.0, (task.id, record["rounds"][0]["failure"])


@pytest.fixture(scope="module")
def small_suite(virtualhome_data, tmp_path_factory):
    """The first 150 programs grounded in apartments 2 and 6 (the novel scene)."""
    from embodied.tasks.virtualhome_suite import build_suite

    out = tmp_path_factory.mktemp("vh_suite")
    return out, build_suite(str(virtualhome_data), out, SuiteConfig(programs=150, scenes=(2, 6)))


def test_suite_card_counts_and_the_suite_loads(small_suite):
    from embodied.tasks.dataset import load_split

    out, card = small_suite
    assert card["programs"] == 150 and card["programs_grounded"] >= 30
    assert sum(card["tasks_per_split"].values()) == card["tasks_grounded"]
    novel_scene = load_split(out / "novel_scene.jsonl")
    assert novel_scene and {t.scene.name for t in novel_scene} == {"TestScene6"}
    assert "TestScene6" not in {t.scene.name for t in load_split(out / "train.jsonl")}
    assert (out / "README.md").read_text().count("|") > 10


def test_evaluate_runs_the_virtualhome_suite(small_suite, tmp_path):
    from embodied.cli import main

    out, _ = small_suite
    summary = tmp_path / "s.json"
    argv = ["evaluate", "--suite", "virtualhome", "--dataset", str(out), "--split", "novel_scene", "--symbolic", "--episodes", "4"]
    assert main([*argv, "--json", str(summary)]) == 0
    result = json.loads(summary.read_text())
    assert result["episodes"] == 4 and result["sr"] == 1.0 and list(result["by_scene"]) == ["virtualhome:TestScene6"]


def test_planners_train_on_the_suites_train_split_only(small_suite, tmp_path):
    """`embodied train ... --suite virtualhome`: the examples are the train split's tasks (never the
    novel scene's or a novel title's), validation apart from training; the supervised model, an
    equilibrium round and a world model train on them, and their manifests name the suite."""
    from dataclasses import replace

    from embodied.tasks.dataset import load_split
    from planner.lm.id_schemes import IdScheme
    from planner.lm.model import ModelConfig
    from planner.training.equilibrium_rounds import EquilibriumConfig, train_equilibrium
    from planner.training.supervised import TrainConfig, train_supervised
    from planner.training.virtualhome_tasks import VirtualHomeTrainingData
    from planner.training.world_model import WorldModelConfig, train_world_model

    out, _ = small_suite
    data = VirtualHomeTrainingData(suite_dir=str(out), state_variants=0, validation_every=4)
    train, validation = data.examples("train"), data.examples("validation")
    held_out = {t.id for split in ("novel_scene", "novel_task", "both_novel") for t in load_split(out / f"{split}.jsonl")}
    ids = [e.task_id for e in train + validation]
    assert train and validation and len(ids) == len(set(ids)) == len(load_split(out / "train.jsonl"))
    assert not set(ids) & held_out and not any(i.startswith("vh6-") for i in ids)
    novel_titles = {t.title for t in load_split(out / "novel_task.jsonl")}
    assert novel_titles and not {e.title for e in train + validation} & novel_titles
    cfg = TrainConfig(out=str(tmp_path / "vh"), data=data, model=ModelConfig(hidden=32, layers=2, heads=2, intermediate=64),
                      epochs=0.25, batch_size=4, warmup_steps=1, eval_every=2, threads=1)  # fmt: skip
    init = train_supervised(cfg, progress=False)
    manifest = json.loads((init / "manifest.json").read_text())
    assert manifest["data"]["suite"] == "virtualhome" and manifest["data"]["train_examples"] == len(train)
    assert manifest["data"]["apartments"] == ["TestScene2"]  # the small suite's other apartment is the novel scene
    rounds = EquilibriumConfig(init=str(init), out=str(tmp_path / "eq"), data=data, rounds=1, tasks_per_round=2, max_iters=2,
                               depth=1, batch_size=2, solve_batch=2, threads=1)  # fmt: skip
    assert json.loads((train_equilibrium(rounds, progress=False) / "manifest.json").read_text())["data"]["suite"] == "virtualhome"
    world = WorldModelConfig(train=replace(cfg, out=str(tmp_path / "wm"), ids=IdScheme.CLASS), data=data, corruptions=1)
    assert json.loads((train_world_model(world, progress=False) / "manifest.json").read_text())["data"]["suite"] == "virtualhome"
    with pytest.raises(ValueError, match="virtualhome import"):
        replace(data, suite_dir=str(tmp_path / "none")).examples("train")


def test_virtualhome_commands_refuse_bad_input(tmp_path, capsys, monkeypatch):
    from embodied.cli import main

    monkeypatch.setenv("VIRTUALHOME_DIR", str(tmp_path / "none"))  # --data sets it for the process: restored after the test
    assert main(["virtualhome", "import", "--data", str(tmp_path / "none")]) == 2
    assert "VirtualHome data file" in capsys.readouterr().err
    assert main(["render", "--suite", "virtualhome", "--out", str(tmp_path / "a.png"), "--data", str(tmp_path / "none")]) == 2


def test_render_an_apartment(virtualhome_data, tmp_path):
    from embodied.cli import main

    assert main(["render", "--suite", "virtualhome", "--scene", "9", "--out", str(tmp_path / "x.png")]) == 2
    assert main(["render", "--suite", "virtualhome", "--scene", "6", "--out", str(tmp_path / "apt6.png")]) == 0
    assert (tmp_path / "apt6.png").stat().st_size > 10_000
