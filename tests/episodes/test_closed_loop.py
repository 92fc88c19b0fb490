"""The outer loop: world-model feedback refines a plan before it runs (wm) or before each round
(env+wm, for that round only); a repeated plan ends the episode; RESET re-planning starts every
round from the task's start; lax Exec forgives a failed precondition; the symbolic world model
words its predictions as the executor does; planner traces reach the record."""

import numpy as np
import pytest

import embodied.episodes.runner as runner_module
from embodied.episodes.runner import EpisodeConfig, ReplanFrom, run_episode
from embodied.errors import UsageError
from embodied.state.declared import declared_state
from embodied.state.symbolic import SymbolicState
from planner.base import PlannerInput, PlanTrace
from planner.world_models import SymbolicWorldModel, make_world_model
from skills.actions import Action
from tests.support.kitchen import SPEC, ScriptedPlanner, kitchen_task

START = declared_state(SPEC)


def node(cls: str) -> int:
    """The id of the scene's one object of class `cls`."""
    (found,) = [n for n, s in START.nodes.items() if s.class_name == cls]
    return found


def label(cls: str) -> str:
    return f"<{cls}> ({node(cls)})"


APPLE, CABINET, FRIDGE, TABLE = (label(c) for c in ("apple", "kitchencabinet", "fridge", "kitchentable"))
GOOD = [f"[WALK] {APPLE}", f"[GRAB] {APPLE}", f"[WALK] {CABINET}", f"[PUTIN] {APPLE} {CABINET}"]
NOT_HELD = [f"[WALK] {CABINET}", f"[PUTIN] {APPLE} {CABINET}"]  # PUTIN of an apple the robot does not hold: a precondition
ON_TABLE = [f"[WALK] {APPLE}", f"[GRAB] {APPLE}", f"[PUTIN] {APPLE} {TABLE}"]  # a table is no container


def _symbolic(**kw) -> EpisodeConfig:
    return EpisodeConfig(symbolic=True, **kw)


def _run(planner, world_model=None, **kw) -> dict:
    return run_episode(kitchen_task(), planner, _symbolic(**kw), scene=SPEC, world_model=world_model)


def _executed(r: dict) -> list[dict]:
    return [x for x in r["rounds"] if x["executed"]]


def test_wm_feedback_replans_without_executing_then_executes_once():
    planner = ScriptedPlanner(NOT_HELD, ON_TABLE, GOOD)
    r = _run(planner, SymbolicWorldModel(), feedback="wm", max_corrections=2)
    assert [x["executed"] for x in r["rounds"]] == [False, False, True]
    first, second = (x["wm_prediction"] for x in r["rounds"][:2])
    assert "does not hold" not in first and "is not a container" in second and r["rounds"][2]["wm_prediction"] is None
    assert planner.inputs[1].feedback == (first,) and planner.inputs[2].feedback == (first, second)
    assert planner.inputs[2].previous_plans == (tuple(NOT_HELD), tuple(ON_TABLE))
    assert r["env_interactions"] == len(GOOD) and (r["sr"], r["exec"]) == (1.0, 1.0)
    assert (r["wm_calls"], r["wm_corrections"], r["corrections"], r["ended_because"]) == (3, 2, 0, "success")
    assert [x["feedback_source"] for x in r["rounds"]] == ["wm", "wm", None]


def test_wm_budget_spent_executes_the_last_plan_and_gives_no_environment_feedback():
    planner = ScriptedPlanner(NOT_HELD, ON_TABLE, GOOD)
    r = _run(planner, SymbolicWorldModel(), feedback="wm", max_corrections=1)
    assert len(planner.inputs) == 2 and [x["executed"] for x in r["rounds"]] == [False, True]
    assert r["rounds"][1]["failure"] == r["rounds"][1]["wm_prediction"]  # the oracle world model was right
    assert (r["sr"], r["exec"], r["ended_because"]) == (0.0, 0.0, "budget")


def test_env_wm_keeps_the_prediction_for_its_round_only_and_counts_environment_rounds():
    """Round 1: NOT_HELD is predicted to fail, the re-plan ON_TABLE runs unchecked and fails in the
    executor with the apple in hand; round 2 sees only that failure, and NOT_HELD, now right,
    passes the check and runs. One correction."""
    planner = ScriptedPlanner(NOT_HELD, ON_TABLE, NOT_HELD)
    r = _run(planner, SymbolicWorldModel(), feedback="env+wm", max_corrections=1)
    wm_sentence, env_sentence = r["rounds"][0]["wm_prediction"], r["rounds"][1]["failure"]
    assert planner.inputs[1].feedback == (wm_sentence,) and planner.inputs[1].previous_plans == (tuple(NOT_HELD),)
    assert planner.inputs[2].feedback == (env_sentence,) and planner.inputs[2].previous_plans == (tuple(ON_TABLE),)
    assert [(x["round"], x["executed"], x["wm_asked"]) for x in r["rounds"]] == [(0, False, True), (0, True, False), (1, True, True)]
    assert (r["sr"], r["corrections"], r["wm_calls"], r["planner_calls"], r["ended_because"]) == (1.0, 1, 2, 3, "success")
    assert [x["feedback_source"] for x in r["rounds"]] == ["wm", "env", None]


@pytest.mark.parametrize("feedback", ["env", "wm"])
def test_the_same_plan_twice_in_a_row_ends_the_episode(feedback):
    planner = ScriptedPlanner(NOT_HELD)
    r = _run(planner, SymbolicWorldModel(), feedback=feedback, max_corrections=3)
    assert len(planner.inputs) == 2 and r["ended_because"] == "same_plan"
    assert len(_executed(r)) == 1 and r["env_interactions"] == len(NOT_HELD)  # the repeat is not run (env) or run once (wm)
    assert r["corrections"] == 0


@pytest.mark.parametrize("replan_from", [ReplanFrom.CURRENT, ReplanFrom.RESET])
def test_reset_replanning_starts_the_next_round_from_the_task_start(replan_from):
    """Round 1 opens the fridge, then fails; with RESET the planner is shown the closed fridge and
    the world runs round 2 from the start (the fridge is closed again and the apple is on the table)."""
    opened = [f"[WALK] {FRIDGE}", f"[OPEN] {FRIDGE}", f"[PUTIN] {APPLE} {FRIDGE}"]
    planner = ScriptedPlanner(opened, [f"[GRAB] {APPLE}"])
    r = _run(planner, feedback="env", max_corrections=1, replan_from=replan_from)
    assert r["rounds"][0]["steps"][1]["success"] and r["replan_from"] == replan_from.value
    shown = {n["id"]: n for n in planner.inputs[1].scene_graph["nodes"]}[node("fridge")]["states"]
    grab = r["rounds"][1]["steps"][0]
    if replan_from is ReplanFrom.RESET:
        assert shown == ["CLOSED"] and planner.inputs[1].scene_text == planner.inputs[0].scene_text
        assert grab["success"]  # from the start the robot stands by the table again
    else:
        assert shown == ["OPEN"] and not grab["success"]  # the robot is by the fridge, not the apple
    assert r["env_interactions"] == 4


def test_the_symbolic_backend_resets_to_the_task_start():
    backend = runner_module.make_backend(kitchen_task(), True, scene=SPEC)
    for verb in ("WALK", "OPEN"):
        assert backend.execute(Action(verb, (node("fridge"),))).success
    assert backend.state() != START
    backend.reset()
    assert backend.state() == START


def test_lax_exec_forgives_a_failed_precondition_but_not_a_malformed_line():
    r = _run(ScriptedPlanner(NOT_HELD))
    assert r["rounds"][0]["failure_kind"] == "PRECONDITION" and (r["exec"], r["exec_lax"]) == (0.0, 1.0)
    bad = _run(ScriptedPlanner([f"[WALK] {APPLE}", "grab the apple"]))
    assert bad["rounds"][0]["failure_kind"] == "INVALID_ARGUMENT" and (bad["exec"], bad["exec_lax"]) == (0.0, 0.0)
    done = _run(ScriptedPlanner(GOOD))
    assert (done["exec"], done["exec_lax"]) == (1.0, 1.0)


@pytest.mark.parametrize("plan", [NOT_HELD, ON_TABLE, [f"[WALK] {APPLE}", "grab the apple"], ["[FLY] <apple> (3)"],
                                  [f"[WALK] {APPLE}", f"[GRAB] {APPLE}"], GOOD])  # fmt: skip
def test_the_symbolic_world_model_words_its_prediction_as_the_executor_does(plan):
    """Its sentence is the feedback `env` gives the planner: a failing step's, or the unmet-goal one."""
    task = kitchen_task()
    planner = ScriptedPlanner(plan, GOOD)
    r = _run(planner, feedback="env", max_corrections=1)
    told = planner.inputs[1].feedback[0] if len(planner.inputs) > 1 else None
    inp = PlannerInput(task.id, task.title, task.description, START.describe(), START.to_graph(),
                       privileged={"goal": [[g.relation, g.node, g.target] for g in task.goal]})  # fmt: skip
    assert SymbolicWorldModel().predict(inp, list(plan)) == told
    assert (told is None) == (r["rounds"][0]["failure"] is None and not r["rounds"][0]["goal_unmet"])


def test_world_models_are_looked_up_by_name_and_a_missing_one_is_refused_before_anything_runs(tmp_path):
    assert make_world_model("symbolic").reads_privileged
    with pytest.raises(UsageError, match="valid world models: learned, openai-compatible, symbolic"):
        make_world_model("crystal_ball")
    with pytest.raises(UsageError, match="embodied train world-model"):  # a folder is a learned world model's checkpoint
        make_world_model(str(tmp_path))
    planner = ScriptedPlanner(GOOD)
    for feedback in ("wm", "env+wm"):
        with pytest.raises(UsageError, match="needs a world model"):
            _run(planner, feedback=feedback)
    assert planner.inputs == []
    with pytest.raises(UsageError, match="current, reset"):
        EpisodeConfig(replan_from="sideways")


class TracingPlanner(ScriptedPlanner):
    """Leaves a `PlanTrace` for each of its first `traced` calls only."""

    def __init__(self, *plans, traced: int):
        super().__init__(*plans)
        self.traced, self.last_trace = traced, None

    def plan(self, inp):
        lines = super().plan(inp)
        if len(self.inputs) <= self.traced:
            self.last_trace = PlanTrace((("x",), tuple(lines), tuple(lines)), True, 40 + len(self.inputs), 7)
        return lines


def test_planner_traces_and_costs_reach_the_record():
    planner = TracingPlanner(NOT_HELD, ON_TABLE, GOOD, traced=2)
    r = _run(planner, feedback="env", max_corrections=2)
    assert [x["trace"] is not None for x in r["rounds"]] == [True, True, False]  # the third call left the second's trace
    assert r["rounds"][0]["trace"]["drafts"][-1] == NOT_HELD
    assert (r["inner_iterations"], r["forward_passes"], r["generated_tokens"]) == (6, 41 + 42, 14)
    assert r["planner_calls"] == 3 and all(x["planner_seconds"] >= 0 for x in r["rounds"])
    assert r["planner_seconds"] == pytest.approx(sum(x["planner_seconds"] for x in r["rounds"]))


@pytest.mark.slow
def test_reset_in_physics_puts_the_house_back(monkeypatch):
    """Physically: round 1 walks to the fridge and opens it, then fails a precondition; RESET puts
    the house back as it started (the fridge shut), settled, and the sim time of round 1 is kept."""
    made, make_backend = [], runner_module.make_backend

    def keep(*args, **kwargs):
        made.append(make_backend(*args, **kwargs))
        return made[-1]

    monkeypatch.setattr(runner_module, "make_backend", keep)
    opened = [f"[WALK] {FRIDGE}", f"[OPEN] {FRIDGE}", f"[PUTIN] {APPLE} {FRIDGE}"]
    planner = ScriptedPlanner(opened, [])
    cfg = EpisodeConfig(feedback="env", max_corrections=1, replan_from="reset")
    r = run_episode(kitchen_task(), planner, cfg, scene=SPEC)
    assert [s["success"] for s in r["rounds"][0]["steps"]] == [True, True, False], r["rounds"][0]["steps"]
    assert planner.inputs[1].scene_text == planner.inputs[0].scene_text  # the planner is shown the start
    after = made[0].state()
    assert ["STATE", node("fridge"), "OPEN"] in r["rounds"][0]["steps"][1]["changes"]["added"]  # round 1 opened it
    assert "CLOSED" in after.nodes[node("fridge")].states
    assert after.facts() == SymbolicState.from_graph(planner.inputs[0].scene_graph).facts()  # the house as it started
    fresh = runner_module.make_backend(kitchen_task(), False, scene=SPEC)
    assert np.allclose(made[0].world.data.qpos, fresh.world.data.qpos, atol=1e-6)  # the robot and every prop where they started
    assert r["sim_seconds"] == pytest.approx(sum(s["sim_seconds"] for s in r["rounds"][0]["steps"]))  # not lost in the reset
