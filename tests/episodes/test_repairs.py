"""`repairs`: what the re-plan after an environment failure does with the failing step, on
hand-written plans and on real symbolic episodes."""

import pytest

from embodied.episodes.config import ReplanFrom
from embodied.episodes.metrics import summarize
from embodied.episodes.repairs import Repair, judge_repair
from embodied.episodes.runner import EpisodeConfig, run_episode
from embodied.execution.symbolic import SymbolicExecutor
from embodied.script.actions import parse_action
from embodied.state.declared import declared_state
from tests.support.kitchen import SPEC, ScriptedPlanner, kitchen_task

START = declared_state(SPEC)
GOAL = kitchen_task().goal


def label(cls: str) -> str:
    (node,) = [n for n, s in START.nodes.items() if s.class_name == cls]
    return f"<{cls}> ({node})"


APPLE, CABINET = label("apple"), label("kitchencabinet")
GOOD = [f"[WALK] {APPLE}", f"[GRAB] {APPLE}", f"[WALK] {CABINET}", f"[PUTIN] {APPLE} {CABINET}"]
NOT_HELD = [f"[WALK] {CABINET}", f"[PUTIN] {APPLE} {CABINET}"]  # fails at its second line: the apple is not held
ROOM = "[WALK] <kitchen> (2)"
BREAKS_BEFORE = [f"[OPEN] {CABINET}", *NOT_HELD]  # an answer to the wrong question that fails at its first line: already open


def after(lines) -> object:
    """The state after running `lines` (each must succeed)."""
    ex = SymbolicExecutor(START)
    for line in lines:
        assert ex.execute(parse_action(line)).success, line
    return ex.state


@pytest.mark.parametrize(
    "new, judged",
    [
        (NOT_HELD, Repair.REPEATED),  # the same plan
        ([*NOT_HELD, ROOM], Repair.REPEATED),  # changed, but after the failing step
        ([ROOM, *NOT_HELD], Repair.REPEATED),  # changed before it, but nothing that the failing step needs
        (GOOD, Repair.GOES_ON),  # the apple grabbed first: the same line now succeeds
        (NOT_HELD[:1], Repair.GOES_ON),  # the failing line removed (the plan now ends short of the goal: another feedback)
        ([NOT_HELD[0], f"[PUTIN] <apple> (999) {CABINET}"], Repair.GOES_ON),  # rewritten: it fails, but not the same way
        (BREAKS_BEFORE, Repair.STOPS_EARLIER),  # changed before it, and that change fails first
    ],
)
def test_a_replan_repairs_a_failure_only_when_it_does_not_stop_there_the_same_way(new, judged):
    assert judge_repair(GOAL, START, NOT_HELD, 1, START, new, from_same_start=True) is judged
    assert judged.repairs is (judged is not Repair.REPEATED)


def test_from_where_the_failure_left_the_world_the_replan_starts_there():
    state = after(NOT_HELD[:1])
    assert judge_repair(GOAL, START, NOT_HELD, 1, state, NOT_HELD[1:], from_same_start=False) is Repair.REPEATED
    assert judge_repair(GOAL, START, NOT_HELD, 1, state, GOOD, from_same_start=False) is Repair.GOES_ON
    # From there the re-plan begins at the failing step's position: stopping at its first line is not stopping earlier.
    assert judge_repair(GOAL, START, NOT_HELD, 1, state, BREAKS_BEFORE, from_same_start=False) is Repair.GOES_ON


def test_a_failure_the_symbolic_executor_does_not_reproduce_is_not_judged():
    """A step that failed in physics only (here: index 0, which symbolically succeeds) has no verdict."""
    assert judge_repair(GOAL, START, NOT_HELD, 0, START, NOT_HELD, from_same_start=True) is None


def _episode(*plans) -> dict:
    cfg = EpisodeConfig(symbolic=True, feedback="env", max_corrections=3, replan_from=ReplanFrom.RESET)
    return run_episode(kitchen_task(), ScriptedPlanner(*plans), cfg, scene=SPEC)


def test_the_summary_counts_the_first_replan_after_each_environment_failure():
    unread = _episode(NOT_HELD, [*NOT_HELD, f"[WALK] {CABINET}"], GOOD)  # a change that keeps the failure, then a repair
    read = _episode(NOT_HELD, GOOD)
    clean = _episode(GOOD)  # nothing failed: no re-plan to judge
    broke = _episode(NOT_HELD, BREAKS_BEFORE, GOOD)  # a repair that stops earlier, at another line
    s = summarize([unread, read, clean])
    assert s["replans_after_env_failure"] == 3 and s["repairs"] == pytest.approx(2 / 3) and s["replans_changed"] == 1.0
    assert s["repairs_stopping_earlier"] == 0.0 and summarize([broke])["repairs_stopping_earlier"] == pytest.approx(1 / 2)
    assert summarize([clean])["repairs"] is None and summarize([clean])["replans_after_env_failure"] == 0


def test_the_summary_scores_the_world_model_on_the_planners_own_plans():
    """A world model that passes everything: every failing plan it judged is a false pass, no working one a false reject."""

    class PassesAll:
        name = "passes-all"

        def predict(self, inp, plan):
            return None

    cfg = EpisodeConfig(symbolic=True, feedback="env+wm", max_corrections=2, replan_from=ReplanFrom.RESET)
    r = run_episode(kitchen_task(), ScriptedPlanner(NOT_HELD, GOOD), cfg, scene=SPEC, world_model=PassesAll())
    assert [x["wm_truth"] for x in r["rounds"]] == [False, True]
    s = summarize([r])
    assert (s["wm_judged_plans"], s["wm_false_pass_rate"], s["wm_false_reject_rate"]) == (2, 1.0, 0.0)
