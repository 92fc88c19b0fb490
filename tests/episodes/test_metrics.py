"""SR, GCR and Exec on hand-built states and episode records."""

import pytest

from embodied.episodes.metrics import goal_condition_rate, scores, summarize
from embodied.state.goals import GoalCondition
from embodied.state.symbolic import Edge, NodeState, SymbolicState


def _state(edges=(), states=None) -> SymbolicState:
    states = states or {}
    kinds = [(1, "character", "robot"), (2, "kitchen", "room"), (5, "fridge", "fixture"), (7, "apple", "prop")]
    nodes = {i: NodeState(i, c, "", frozenset(), frozenset(states.get(i, ())), k) for i, c, k in kinds}
    return SymbolicState(nodes, frozenset(Edge(*e) for e in edges), 1)


GOAL = (GoalCondition("INSIDE", 7, 5), GoalCondition("STATE", 5, "CLOSED"))


@pytest.mark.parametrize(
    "edges, states, executable, expected",
    [
        ([(7, "INSIDE", 5)], {5: {"CLOSED"}}, True, {"sr": 1.0, "gcr": 1.0, "exec": 1.0}),
        ([(7, "INSIDE", 5)], {5: {"OPEN"}}, True, {"sr": 0.0, "gcr": 0.5, "exec": 1.0}),
        ([(7, "ON", 5)], {5: {"OPEN"}}, False, {"sr": 0.0, "gcr": 0.0, "exec": 0.0}),
        ([(7, "INSIDE", 5)], {5: {"CLOSED"}}, False, {"sr": 1.0, "gcr": 1.0, "exec": 0.0}),
    ],
)
def test_scores(edges, states, executable, expected):
    assert scores(GOAL, _state(edges, states), executable) == expected


def test_empty_goal_is_met():
    assert goal_condition_rate((), _state()) == 1.0


def _trace(iterations: int, passes: int, tokens: int, restarts: int = 0, kept_first: bool = False) -> dict:
    return {"drafts": [["[WALK] <apple> (7)"]] * iterations, "converged": True, "inner_iterations": iterations,
            "forward_passes": passes, "generated_tokens": tokens, "restarts": restarts, "kept_first": kept_first}  # fmt: skip


def _record(split, sr, gcr, ex, kinds=(), verbs=(), lax=None, traces=(), wm_calls=0, planner_s=0.5, ended="budget"):
    steps = [{"verb": v, "success": k == "NONE", "kind": k} for v, k in verbs]
    rounds = [{"failure_kind": k, "steps": steps if i == 0 else [], "trace": traces[i] if i < len(traces) else None}
              for i, k in enumerate(kinds or [None])]  # fmt: skip
    traced = [t for t in traces if t]
    return {"split": split, "template": "t", "sr": sr, "gcr": gcr, "exec": ex, "exec_lax": ex if lax is None else lax,
            "wall_seconds": 2.0, "sim_seconds": 20.0, "env_interactions": len(steps), "corrections": len(rounds) - 1, "rounds": rounds,
            "planner_calls": len(rounds), "planner_seconds": planner_s, "wm_calls": wm_calls, "ended_because": ended,
            "inner_iterations": sum(t["inner_iterations"] for t in traced), "forward_passes": sum(t["forward_passes"] for t in traced),
            "generated_tokens": sum(t["generated_tokens"] for t in traced)}  # fmt: skip


def test_summary_aggregates():
    recs = [
        _record("a", 1.0, 1.0, 1.0, verbs=[("WALK", "NONE"), ("GRAB", "NONE")]),
        _record("a", 0.0, 0.5, 0.0, kinds=["GRASP_FAILED"], verbs=[("WALK", "NONE"), ("GRAB", "GRASP_FAILED")]),
        _record("b", 0.0, 0.0, 0.0, kinds=["UNREACHABLE", "UNREACHABLE"]),
    ]
    s = summarize(recs)
    assert s["episodes"] == 3
    assert s["sr"] == pytest.approx(1 / 3) and s["gcr"] == pytest.approx(0.5) and s["exec"] == pytest.approx(1 / 3)
    assert s["by_split"]["a"]["sr"] == 0.5 and s["by_split"]["b"]["gcr"] == 0.0
    assert s["failure_kinds"] == {"UNREACHABLE": 2, "GRASP_FAILED": 1}
    assert s["skill_outcomes"]["GRAB"] == {"success": 1, "GRASP_FAILED": 1}
    assert s["wall_s_per_episode"] == 2.0 and s["corrections_per_episode"] == pytest.approx(1 / 3)


def test_summary_costs_and_lax_exec_from_traced_records():
    """Inner iterations are averaged per traced planner call; the others per episode; lax Exec
    counts a precondition failure; SR against corrections used is cumulative."""
    recs = [
        _record("a", 1.0, 1.0, 1.0, traces=[_trace(4, 100, 30)], wm_calls=1, planner_s=1.0, ended="success"),
        _record("a", 0.0, 0.5, 0.0, kinds=["PRECONDITION", "PRECONDITION"], lax=1.0, traces=[_trace(2, 50, 10), None], wm_calls=3),
        _record("b", 1.0, 1.0, 1.0, kinds=["UNREACHABLE", None], traces=[_trace(6, 150, 50, 2, True), _trace(1, 20, 5)], ended="success"),
    ]
    s = summarize(recs)
    assert s["mean_inner_iterations"] == pytest.approx((4 + 2 + 6 + 1) / 4) and s["traced_planner_calls"] == 4
    assert s["restarts_per_planner_call"] == pytest.approx(2 / 4) and s["kept_first_per_planner_call"] == pytest.approx(1 / 4)
    assert s["forward_passes_per_episode"] == pytest.approx((100 + 50 + 170) / 3)
    assert s["generated_tokens_per_episode"] == pytest.approx((30 + 10 + 55) / 3)
    assert s["planner_s_per_episode"] == pytest.approx(2.0 / 3) and s["wm_calls_per_episode"] == pytest.approx(4 / 3)
    assert s["planner_calls_per_episode"] == pytest.approx(5 / 3)
    assert s["exec"] == pytest.approx(2 / 3) and s["exec_lax"] == 1.0
    assert s["by_split"]["a"]["exec_lax"] == 1.0 and s["by_split"]["a"]["exec"] == 0.5 and s["by_template"]["t"]["exec_lax"] == 1.0
    assert s["sr_at_corrections"] == {"0": pytest.approx(1 / 3), "1": pytest.approx(2 / 3)}
    assert s["ended_because"] == {"success": 2, "budget": 1}
    untraced = summarize([_record("a", 1.0, 1.0, 1.0)])
    assert untraced["mean_inner_iterations"] is None and untraced["forward_passes_per_episode"] == 0.0
