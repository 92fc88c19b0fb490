"""SR, GCR and Exec on hand-built states and episode records."""

import pytest

from embodied.episodes.metrics import goal_condition_rate, scores, summarize
from embodied.state.symbolic import Edge, NodeState, SymbolicState
from embodied.tasks.spec import GoalCondition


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


def _record(split, sr, gcr, ex, kinds=(), verbs=()):
    steps = [{"verb": v, "success": k == "NONE", "kind": k} for v, k in verbs]
    rounds = [{"failure_kind": k, "steps": steps if i == 0 else []} for i, k in enumerate(kinds or [None])]
    return {"split": split, "template": "t", "sr": sr, "gcr": gcr, "exec": ex, "wall_seconds": 2.0, "sim_seconds": 20.0,
            "env_interactions": len(steps), "corrections": len(rounds) - 1, "rounds": rounds}  # fmt: skip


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
