"""The paper's metrics, per episode and aggregated.

- SR (success rate): 1 when every goal condition holds in the final state, else 0.
- GCR (goal-condition recall): the fraction of goal conditions that hold in the final state.
- Exec (executability): 1 when the last plan the planner wrote ran to its end without a failure.
- Exec lax (the paper's): also 1 when that plan stopped at a failed precondition.

What a planner costs, per episode: planner calls and seconds, world-model calls, actions executed
(`env_interactions`), and for planners with a `PlanTrace` the model's forward passes and generated
tokens; `mean_inner_iterations` (every draft, restarts' included), `restarts_per_planner_call` and
`kept_first_per_planner_call` (calls whose restarts found nothing new) are per planner call, over
the calls that have a trace. `repairs`: how often a re-plan after an environment failure does not
stop at the failing step the same way again, and `repairs_stopping_earlier` how many of those stop
earlier at another line (`embodied.episodes.repairs`).
"""

from __future__ import annotations

from collections import Counter, defaultdict

import numpy as np

from embodied.episodes.repairs import repair_rate
from embodied.state.goals import GoalCondition
from embodied.state.symbolic import SymbolicState


def goal_condition_rate(goal: tuple[GoalCondition, ...], state: SymbolicState) -> float:
    """Fraction of `goal` that holds in `state`; 1.0 for an empty goal."""
    return sum(g.holds(state) for g in goal) / len(goal) if goal else 1.0


def scores(goal: tuple[GoalCondition, ...], state: SymbolicState, executable: bool) -> dict[str, float]:
    gcr = goal_condition_rate(goal, state)
    return {"sr": float(gcr == 1.0), "gcr": gcr, "exec": float(executable)}


def goal_status(goal: tuple[GoalCondition, ...], state: SymbolicState, names: dict[int, str]) -> list[dict]:
    return [{"condition": g.describe(names), "holds": g.holds(state)} for g in goal]


def _mean(xs) -> float:
    xs = list(xs)
    return float(np.mean(xs)) if xs else 0.0


def _rates(records: list[dict]) -> dict[str, float]:
    return {m: _mean(r[m] for r in records) for m in ("sr", "gcr", "exec", "exec_lax")}


def costs(records: list[dict]) -> dict:
    """What the planner and the world model cost, per episode and per planner call."""
    traces = [rnd["trace"] for r in records for rnd in r["rounds"] if rnd.get("trace")]
    return {
        "mean_inner_iterations": _mean(t["inner_iterations"] for t in traces) if traces else None,  # None: no planner traced
        "traced_planner_calls": len(traces),
        "restarts_per_planner_call": _mean(t.get("restarts", 0) for t in traces) if traces else None,  # `--restarts`
        # calls whose restarts found no new plan, so the first solution stood (`PlanTrace.kept_first`)
        "kept_first_per_planner_call": _mean(bool(t.get("kept_first")) for t in traces) if traces else None,
        "planner_calls_per_episode": _mean(r["planner_calls"] for r in records),
        "planner_s_per_episode": _mean(r["planner_seconds"] for r in records),
        "forward_passes_per_episode": _mean(r["forward_passes"] for r in records),
        "generated_tokens_per_episode": _mean(r["generated_tokens"] for r in records),
        "prompt_tokens_per_episode": _mean(r.get("prompt_tokens", 0) for r in records),
        "wm_calls_per_episode": _mean(r["wm_calls"] for r in records),
        **world_model_verdicts(records),
        "env_interactions_per_episode": _mean(r["env_interactions"] for r in records),
        "corrections_per_episode": _mean(r["corrections"] for r in records),
    }


def world_model_verdicts(records: list[dict]) -> dict:
    """How the world model judged the planner's own plans, against the symbolic executor's truth:
    `wm_false_pass_rate` (of the failing plans it judged, the share it passed) and
    `wm_false_reject_rate` (of the working ones, the share it failed); None where there were none."""
    judged = [(rnd["wm_prediction"] is None, rnd["wm_truth"]) for r in records for rnd in r["rounds"] if rnd.get("wm_truth") is not None]
    failing, working = [p for p, ok in judged if not ok], [p for p, ok in judged if ok]
    return {"wm_judged_plans": len(judged), "wm_false_pass_rate": _mean(failing) if failing else None,
            "wm_false_reject_rate": _mean(not p for p in working) if working else None}  # fmt: skip


def sr_at_corrections(records: list[dict]) -> dict[str, float]:
    """SR had each episode stopped after k corrections: the fraction that succeeded using at most k
    (k from 0 to the most any episode used), the curve of SR against corrections used."""
    most = max((r["corrections"] for r in records), default=0)
    return {str(k): _mean(r["sr"] == 1.0 and r["corrections"] <= k for r in records) for k in range(most + 1)}


def summarize(records: list[dict]) -> dict:
    """Aggregate episode records: SR / GCR / Exec (strict and lax) overall, per split, per scene and
    per template, the costs, SR against corrections used, why episodes ended, failure kinds, per-verb
    skill outcomes, the time per episode and symbolic/physical agreement on expert plans."""
    out = {
        "episodes": len(records),
        **_rates(records),
        "wall_s_per_episode": _mean(r["wall_seconds"] for r in records),
        "sim_s_per_episode": _mean(r["sim_seconds"] for r in records),
        **costs(records),
        **repair_rate(records),
        "sr_at_corrections": sr_at_corrections(records),
        "ended_because": dict(Counter(r["ended_because"] for r in records).most_common()),
    }
    for key in ("split", "scene", "template"):
        groups: dict[str, list[dict]] = defaultdict(list)
        for r in records:
            groups[r.get(key, "unknown")].append(r)  # logs written before episodes named their scene: "unknown"
        out[f"by_{key}"] = {k: {"episodes": len(v), **_rates(v)} for k, v in sorted(groups.items())}
    kinds: Counter = Counter()
    verbs: dict[str, Counter] = defaultdict(Counter)
    for r in records:
        for rnd in r["rounds"]:
            if rnd["failure_kind"]:
                kinds[rnd["failure_kind"]] += 1
            for s in rnd["steps"]:
                if s["verb"]:
                    verbs[s["verb"]]["success" if s["success"] else s["kind"]] += 1
    out["failure_kinds"] = dict(kinds.most_common())
    out["skill_outcomes"] = {v: dict(c) for v, c in sorted(verbs.items())}
    refs = [r for r in records if "symbolic_reference" in r]
    if refs:
        agree = [r["symbolic_reference"]["executable"] == r["first_plan"]["executable"]
                 and r["symbolic_reference"]["success"] == r["first_plan"]["success"] for r in refs]  # fmt: skip
        out["symbolic_physical_agreement"] = _mean(agree)
        out["expert_plan_symbolic_sr"] = _mean(r["symbolic_reference"]["success"] for r in refs)
    return out
