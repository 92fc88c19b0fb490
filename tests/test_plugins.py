"""Planners and world models from outside the package: `package.module:Name`, installed entry
points, the example planner end to end, and what a plug-in may not do."""

import json
import textwrap

import pytest

from embodied.cli import main
from embodied.errors import UsageError
from embodied.paths import REPO_ROOT
from planner.base import PlannerInput
from planner.registry import make_planner, planner_names
from planner.world_models import make_world_model
from tests.support.kitchen import SPEC, kitchen_task

EXAMPLE = "examples.my_planner:NamedObjectsPlanner"


def _input() -> PlannerInput:
    from embodied.state.declared import declared_state

    task, state = kitchen_task(), declared_state(SPEC)
    return PlannerInput(task.id, task.title, task.description, state.describe(), state.to_graph())


def test_the_example_planner_loads_by_module_and_name_and_plans(monkeypatch):
    monkeypatch.chdir(REPO_ROOT)  # as a user runs it: from the checkout
    planner = make_planner(EXAMPLE)
    lines = planner.plan(_input())
    assert planner.name == "named-objects" and any(line.startswith("[GRAB] <apple>") for line in lines)
    assert planner.last_trace.inner_iterations == 1


def test_the_example_planner_runs_through_evaluate(small_dataset, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(REPO_ROOT)
    out = tmp_path / "mine.json"
    argv = ["evaluate", "--planner", EXAMPLE, "--split", "train", "--episodes", "2", "--symbolic", "--dataset", small_dataset,
            "--feedback", "env", "--max-corrections", "1", "--json", str(out)]  # fmt: skip
    assert main(argv) == 0, capsys.readouterr().err
    summary = json.loads(out.read_text())
    assert summary["episodes"] == 2 and summary["planner"] == EXAMPLE and summary["mean_inner_iterations"] == 1.0
    records = [json.loads(line) for line in out.with_suffix(".episodes.jsonl").read_text().splitlines()]
    assert {r["planner"] for r in records} == {"named-objects"}


def _plugin_package(tmp_path, monkeypatch) -> None:
    """A module and an installed distribution that registers it in both entry-point groups."""
    (tmp_path / "lab_plugins.py").write_text(
        textwrap.dedent("""
        class Fetch:
            name = "fetch"
            def __init__(self, options):
                self.options = options
            def plan(self, inp):
                return ["[WALK] <fridge> (1)"]

        class Peeker(Fetch):
            reads_privileged = True

        class AlwaysWorks:
            name = "always-works"
            def predict(self, inp, plan):
                return None
    """)
    )
    dist = tmp_path / "lab_plugins-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: lab-plugins\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text("[embodied.planners]\nlab-fetch = lab_plugins:Fetch\n\n"
                                           "[embodied.world_models]\nlab-oracle = lab_plugins:AlwaysWorks\n")  # fmt: skip
    monkeypatch.syspath_prepend(str(tmp_path))


def test_an_installed_package_registers_planners_and_world_models_by_entry_point(tmp_path, monkeypatch):
    _plugin_package(tmp_path, monkeypatch)
    assert "lab-fetch" in planner_names() and make_planner("lab-fetch").plan(None) == ["[WALK] <fridge> (1)"]
    assert make_world_model("lab-oracle").predict(None, []) is None
    assert make_world_model("lab_plugins:AlwaysWorks").name == "always-works"
    with pytest.raises(UsageError, match="valid planners: .*lab-fetch"):
        make_planner("lab-fecth")
    with pytest.raises(UsageError, match="valid world models: .*lab-oracle"):
        make_world_model("lab-orcale")


def test_a_plugin_may_not_read_the_goal_and_a_bad_reference_is_one_line(tmp_path, monkeypatch):
    _plugin_package(tmp_path, monkeypatch)
    with pytest.raises(UsageError, match="declares reads_privileged"):
        make_planner("lab_plugins:Peeker")
    with pytest.raises(UsageError, match="has no 'Missing'"):
        make_planner("lab_plugins:Missing")
    with pytest.raises(UsageError, match="cannot import no_such_lab"):
        make_planner("no_such_lab.planners:Fetch")
    with pytest.raises(UsageError, match="neither plan"):
        make_planner("string:Template")  # a class that makes something else than a planner
