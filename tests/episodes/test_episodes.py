"""Episodes: plans run step by step, stop at the first failure, feed it back, and are scored; a
physical oracle episode on a hand-built kitchen succeeds, agrees with its symbolic verdict, and
writes a captioned video."""

import imageio.v3 as iio
import pytest

from embodied.episodes.ending import ended_sentence
from embodied.episodes.runner import EpisodeConfig, run_episode, symbolic_verdict
from planner.oracle import OraclePlanner
from tests.support.kitchen import IDS, SPEC, ScriptedPlanner, kitchen_task

SYMBOLIC = EpisodeConfig(symbolic=True)


def test_symbolic_oracle_episode_succeeds():
    r = run_episode(kitchen_task(), OraclePlanner(), SYMBOLIC, scene=SPEC)
    assert (r["sr"], r["gcr"], r["exec"]) == (1.0, 1.0, 1.0)
    assert r["env_interactions"] == len(kitchen_task().expert_plan) and r["symbolic_reference"]["success"]


def test_malformed_line_is_feedback_and_ends_without_corrections():
    task = kitchen_task()
    planner = ScriptedPlanner([f"[WALK] <apple> ({IDS['apple']})", "grab the apple please", *task.expert_plan])
    r = run_episode(task, planner, SYMBOLIC, scene=SPEC)
    assert (r["sr"], r["exec"]) == (0.0, 0.0)
    step = r["rounds"][0]["steps"][-1]
    assert step["kind"] == "INVALID_ARGUMENT" and "grab the apple please" in step["message"]
    assert len(r["rounds"]) == 1 and r["env_interactions"] == 1
    said = ended_sentence(r)
    assert said.startswith("the plan failed: ") and "grab the apple please" in said and "--feedback none" in said
    r = run_episode(task, ScriptedPlanner(["grab the apple please"]), EpisodeConfig(symbolic=True, feedback="env"), scene=SPEC)
    assert "no re-plan was allowed (--max-corrections 0)" in ended_sentence(r)


def test_feedback_goes_back_and_the_planner_corrects():
    task = kitchen_task()
    bad = [f"[GRAB] <apple> ({IDS['apple']})", f"[PUTIN] <apple> ({IDS['apple']}) <table> ({IDS['table']})"]
    fix = [f"[WALK] <kitchencabinet> ({IDS['cabinet']})", f"[PUTIN] <apple> ({IDS['apple']}) <kitchencabinet> ({IDS['cabinet']})"]
    planner = ScriptedPlanner(bad, fix)
    r = run_episode(task, planner, EpisodeConfig(symbolic=True, feedback="env", max_corrections=2), scene=SPEC)
    assert r["corrections"] == 1 and (r["sr"], r["exec"]) == (1.0, 1.0)
    second = planner.inputs[1]
    assert second.feedback == (r["rounds"][0]["failure"],) and "is not a container" in second.feedback[0]
    assert second.previous_plans == (tuple(bad),)
    assert f"({IDS['apple']})" in second.scene_text  # the planner sees the state it must continue from


@pytest.mark.parametrize("goal_feedback", [True, False])
def test_a_script_that_ends_short_of_the_goal_gets_feedback_naming_what_is_unmet(goal_feedback):
    """The apple is put on the table, not in the cabinet: every step succeeds. With goal feedback
    the planner is told which condition does not hold and finishes the job; without, the episode
    ends executed but unsuccessful."""
    task = kitchen_task()
    short = [f"[WALK] <apple> ({IDS['apple']})", f"[GRAB] <apple> ({IDS['apple']})"]
    rest = [f"[WALK] <kitchencabinet> ({IDS['cabinet']})", f"[PUTIN] <apple> ({IDS['apple']}) <kitchencabinet> ({IDS['cabinet']})"]
    planner = ScriptedPlanner(short, rest)
    cfg = EpisodeConfig(symbolic=True, feedback="env", max_corrections=2, goal_feedback=goal_feedback)
    r = run_episode(task, planner, cfg, scene=SPEC)
    assert r["rounds"][0]["failure"] is None
    assert r["rounds"][0]["goal_unmet"] == [f"<apple> ({IDS['apple']}) is INSIDE <kitchencabinet> ({IDS['cabinet']})"]
    if goal_feedback:
        assert (r["sr"], r["exec"], r["corrections"]) == (1.0, 1.0, 1)
        assert "not done" in planner.inputs[1].feedback[0] and r["rounds"][0]["goal_unmet"][0] in planner.inputs[1].feedback[0]
        assert r["rounds"][1]["goal_unmet"] == []
    else:
        assert (r["sr"], r["exec"], r["corrections"]) == (0.0, 1.0, 0)


def test_correction_budget_is_respected():
    planner = ScriptedPlanner(*([f"[FLY] <apple> ({i})"] for i in range(5)))  # a new plan each time: a repeat would end it sooner
    r = run_episode(kitchen_task(), planner, EpisodeConfig(symbolic=True, feedback="env", max_corrections=2), scene=SPEC)
    assert len(r["rounds"]) == 3 and r["exec"] == 0.0 and r["ended_because"] == "budget"


def test_feedback_modes_name_what_is_valid():
    with pytest.raises(ValueError, match="none, env, wm, env\\+wm"):
        EpisodeConfig(feedback="telepathy")
    with pytest.raises(ValueError, match="world model"):
        run_episode(kitchen_task(), ScriptedPlanner([]), EpisodeConfig(symbolic=True, feedback="wm"), scene=SPEC)


def test_symbolic_verdict_of_a_broken_plan():
    task = kitchen_task()
    plan = list(task.expert_plan)
    v = symbolic_verdict(task, [plan[0], plan[3], plan[1]], SPEC)  # PUTIN before GRAB
    assert v == {"executable": False, "success": False, "steps_executed": 1}
    assert symbolic_verdict(task, plan, SPEC) == {"executable": True, "success": True, "steps_executed": 4}


@pytest.mark.slow
@pytest.mark.slow
def test_physical_oracle_episode_with_video(tmp_path):
    task = kitchen_task()
    r = run_episode(task, OraclePlanner(), EpisodeConfig(), video=tmp_path / "ep.mp4", scene=SPEC)
    assert r["mode"] == "physical"
    assert (r["sr"], r["gcr"], r["exec"]) == (1.0, 1.0, 1.0), r["rounds"]
    assert r["sim_seconds"] > 5.0 and all(s["sim_seconds"] > 0 for s in r["rounds"][0]["steps"])
    assert r["symbolic_reference"]["success"] == r["first_plan"]["success"]
    added = {tuple(f) for s in r["rounds"][0]["steps"] for f in s["changes"]["added"]}
    assert ("INSIDE", IDS["apple"], IDS["cabinet"]) in added
    frames = iio.imread(tmp_path / "ep.mp4")
    assert frames.shape[0] > 30 and frames.shape[-1] == 3


def test_only_planners_that_declare_it_see_the_goal_and_the_expert_plan():
    """`PlannerInput.privileged` is empty for every planner but one with `reads_privileged`."""
    task = kitchen_task()
    plain = ScriptedPlanner(list(task.expert_plan))
    run_episode(task, plain, SYMBOLIC, scene=SPEC)
    assert plain.inputs and all(inp.privileged == {} for inp in plain.inputs)

    class Oracle(ScriptedPlanner):
        reads_privileged = True

    oracle = Oracle(list(task.expert_plan))
    run_episode(task, oracle, SYMBOLIC, scene=SPEC)
    seen = oracle.inputs[0].privileged
    assert seen["expert_plan"] == list(task.expert_plan) and seen["goal"] == [["INSIDE", IDS["apple"], IDS["cabinet"]]]
