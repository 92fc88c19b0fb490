"""The symbolic executor against VirtualHome's own (`embodied bench peer`, issue #15): the graph
conversion, expert plans of held-out tasks, corrupted plans and VirtualHome's programs."""

from itertools import islice

import numpy as np
import pytest

from embodied.bench.peer_bench import HELD_OUT, PeerBenchConfig, PeerResults, run_task, summary
from embodied.bench.peer_classes import Disagreement
from embodied.bench.peer_compare import compare_plan
from embodied.bench.peer_report import agreement_table, class_table
from embodied.execution import virtualhome_peer
from embodied.state.declared import declared_state
from embodied.state.symbolic import SymbolicState
from embodied.tasks.corrupt import Corruption, corrupt
from embodied.tasks.dataset import DatasetConfig, iter_tasks
from embodied.tasks.spec import TaskSpec, task_scene
from skills.actions import Action
from tests.support.kitchen import IDS, ROBOT, SPEC

TASKS = 8  # held-out tasks of the small dataset: 8 expert plans and 48 corrupted ones, a few seconds
FIRST_FAILURE_FLOOR = 0.93  # measured 47 / 48 on these plans (the one miss: a HAND_NOT_CHECKED CLOSE)


@pytest.fixture(scope="module")
def tasks() -> list[tuple[TaskSpec, SymbolicState]]:
    """The first held-out tasks of the small dataset, each with its initial state."""
    found = islice((t for t in iter_tasks(DatasetConfig.small(), HELD_OUT) if isinstance(t, TaskSpec)), TASKS)
    return [(t, declared_state(task_scene(t))) for t in found]


def test_missing_package_names_the_install_command(monkeypatch):
    monkeypatch.setattr(virtualhome_peer.importlib.util, "find_spec", lambda name: None)
    with pytest.raises(virtualhome_peer.PeerUnavailable, match=r"pip install --no-deps virtualhome==2\.3\.0"):
        virtualhome_peer.load_evolving_graph.__wrapped__()


def test_state_converts_to_virtualhomes_vocabulary(virtualhome_executor):
    state = declared_state(SPEC)
    graph = virtualhome_peer.to_vh_graph(state)
    node = {n["id"]: n for n in graph["nodes"]}
    edges = {(e["from_id"], e["relation_type"], e["to_id"]) for e in graph["edges"]}
    assert node[ROBOT]["class_name"] == "character" and node[IDS["room"]]["category"] == "Rooms"
    assert (IDS["cup"], "ON", IDS["table"]) in edges and (IDS["table"], "CLOSE", IDS["cup"]) in edges
    assert all((b, "CLOSE", a) in edges for a, r, b in edges if r == "CLOSE")  # symmetric, as VirtualHome's are
    env = virtualhome_executor.environment.EnvironmentGraph(graph)  # every property and state is one it knows
    assert len(list(env.get_nodes())) == len(state.nodes)


def test_expert_plans_agree_on_every_step_and_goal(tasks, virtualhome_executor, virtualhome_data):
    for task, start in tasks:
        c = compare_plan(start, task.expert_plan, task.goal)
        assert c.disagreement is None, (task.id, c.example())
        assert c.steps == (len(task.expert_plan), len(task.expert_plan)) and c.goals_ours == c.goals_peer == (True,) * len(task.goal)


def test_corrupted_plans_first_failures_agree(tasks, virtualhome_executor, virtualhome_data):
    cfg = PeerBenchConfig(dataset=DatasetConfig.small(), per_corruption=2, programs=0)
    results = PeerResults()
    for task, start in tasks:
        run_task(cfg, task, start, results)
    plans = sum(results.groups[k.value].plans for k in cfg.corruptions)
    agree = sum(results.groups[k.value].first_failure_agree for k in cfg.corruptions)
    assert plans == TASKS * len(cfg.corruptions) * 2 and agree / plans >= FIRST_FAILURE_FLOOR, (agree, plans)
    assert "OTHER" not in results.classes and "expert" not in {g for by in results.classes.values() for g in by}
    result = summary(cfg, results, TASKS, 0)
    assert result["corrupted"]["first_failure_agree"] == agree and result["expert"]["step_agreement"] == 1.0
    assert any(line.startswith(f"| expert | {TASKS} |") for line in agreement_table(result))
    assert len(class_table(result)) == 2 + len(results.classes)


def test_corruptions_are_seeded_and_change_the_plan(tasks):
    task, state = tasks[0]
    for kind in Corruption:
        a = corrupt(task.expert_plan, kind, state, np.random.default_rng(3))
        assert a == corrupt(task.expert_plan, kind, state, np.random.default_rng(3))
        assert len(a) == len(task.expert_plan) - (kind is Corruption.DROP_STEP) + (kind is Corruption.REPEAT_STEP) and a != task.expert_plan


def test_a_same_class_replacement_names_another_object_of_that_class(tasks):
    """The one changed argument is another node of the same class (a task with two of a class has one such slot)."""
    from embodied.script.parser import parse_line

    replaced = 0
    for task, state in tasks:
        for seed in range(3):
            got = corrupt(task.expert_plan, Corruption.REPLACE_SAME_CLASS, state, np.random.default_rng(seed))
            ((old, new),) = [(a, b) for a, b in zip(task.expert_plan, got, strict=True) if a != b]
            before, after = [[o.id for o in parse_line(line).args] for line in (old, new)]
            changed = [(x, y) for x, y in zip(before, after, strict=True) if x != y]
            assert len(changed) == 1 and parse_line(old).verb == parse_line(new).verb
            x, y = changed[0]
            replaced += state.nodes[int(x)].class_name == state.nodes[int(y)].class_name
    assert replaced >= len(tasks)  # most tasks have two of some class (rooms, cabinets, lamps)
    with pytest.raises(ValueError, match="valid: drop_step, swap_steps, replace_object"):
        Corruption.parse("shuffle")


def test_virtualhome_programs_on_its_testscene(virtualhome_executor, virtualhome_data):
    """A few of VirtualHome's programs on TestScene1, read by our from_graph: ours never raises and
    every disagreement is a known class."""
    from embodied.bench.peer_programs import grounded_programs, scene_graph, scene_state

    graph = scene_graph(1, virtualhome_data)
    state = scene_state(graph)
    programs = grounded_programs(graph, 8, virtualhome_data)
    assert len(programs) == 8
    for p in programs:
        c = compare_plan(state, p.lines, (), peer_state=graph)
        assert c.disagreement is not Disagreement.OTHER, (p.id, c.example())


@pytest.mark.parametrize(
    "plan, step, expected",
    [
        ([("WALK", "cup"), ("GRAB", "cup"), ("GRAB", "apple")], 2, Disagreement.ONE_HAND),
        ([("WALK", "cup"), ("GRAB", "cup"), ("WALK", "tv"), ("SWITCHON", "tv")], 3, Disagreement.HAND_NOT_CHECKED),
        ([("WALK", "microwave"), ("OPEN", "microwave"), ("SWITCHON", "microwave")], 2, Disagreement.SWITCH_WHILE_OPEN),
    ],
)
def test_the_robots_own_rules_are_the_disagreements(plan, step, expected, virtualhome_executor, virtualhome_data):
    """Where the rules differ on purpose, ours fails the step and VirtualHome runs it."""
    state = declared_state(SPEC)
    names = {n: s.class_name for n, s in state.nodes.items()}
    c = compare_plan(state, tuple(Action(verb, (IDS[key],)).script(names) for verb, key in plan), ())
    assert (c.disagreement, c.step, c.ours.first_failure, c.peer.first_failure) == (expected, step, step, None)
