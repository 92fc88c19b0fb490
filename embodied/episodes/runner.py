"""The episode runner: ask a planner for a script, execute it line by line, feed failures back.

One episode, in rounds. Each round the planner gets the task, the scene (text and graph) and the
feedback so far, and returns script lines; they are parsed and executed in order until one fails.
A malformed line fails like an action does, with a sentence naming the line and what is valid.
`EpisodeConfig.feedback` picks the loop (`embodied.episodes.config`): `none` executes one plan;
`env` sends the failure sentence back and re-plans, at most `max_corrections` times; `wm` refines
the plan against a world model without executing, then executes it once; `env+wm` asks the world
model before each executed round. `replan_from` says whether a re-planned round goes on from the
state the world is in (`current`) or from the task's start, the world put back (`reset`). A
planner that repeats its previous plan ends the episode; the record's `ended_because` says why it
ended. A physics blow-up or an internal error always ends it; after a blow-up the episode is
scored on the last state before it, since MuJoCo has reset the house.

A script that runs to the end with goal conditions still unmet (a step that succeeded bumped a
closed door open again) is reported the same way, with `goal_feedback` (the default): the sentence
names the conditions that do not hold, and the planner may re-plan. Such a round counts as
executed, and the episode's metrics are taken from the final state as always.

Exec is the paper's two ways: `exec` (strict) is 1 when the last executed plan ran to its end;
`exec_lax` also counts a plan that stopped at a failed precondition (a step whose preconditions
did not hold), not one that stopped at a malformed line or a failed skill.

Alongside every physical episode the expert plan's symbolic verdict is recorded
(`symbolic_reference`), so symbolic/physical agreement on expert plans can be measured.
"""

from __future__ import annotations

import time
from pathlib import Path

from embodied.episodes.backends import make_backend
from embodied.episodes.config import FEEDBACK_MODES, EndReason, EpisodeConfig, Feedback, ReplanFrom
from embodied.episodes.ending import ended_sentence
from embodied.episodes.loop import EpisodeLoop, FeedbackSource
from embodied.episodes.metrics import goal_status, scores
from embodied.episodes.steps import StepRecord, fact_changes
from embodied.errors import UsageError
from embodied.execution.outcome import PlanEnd, plan_outcome
from embodied.scene.spec import SceneSpec
from embodied.state.declared import declared_state
from embodied.tasks.spec import TaskSpec, task_scene
from planner.base import Planner, WorldModel
from skills.results import FailureKind

__all__ = ["FEEDBACK_MODES", "EndReason", "EpisodeConfig", "Feedback", "FeedbackSource", "ReplanFrom", "StepRecord", "fact_changes",
           "run_episode", "symbolic_verdict"]  # fmt: skip

HARD_ENDS = frozenset({EndReason.PHYSICS, EndReason.INTERNAL_ERROR, EndReason.STEP_BUDGET})  # `ended_early`


def symbolic_verdict(task: TaskSpec, lines: list[str], scene: SceneSpec | None = None) -> dict:
    """Whether `lines` run in the symbolic executor from the task's initial state (`plan_outcome`),
    and reach its goal."""
    outcome = plan_outcome(declared_state(scene or task_scene(task)), task.goal, lines)
    ok = outcome.step is None
    return {"executable": ok, "success": outcome.kind == PlanEnd.SUCCESS, "steps_executed": len(lines) if ok else outcome.step}


def check_world_model(cfg: EpisodeConfig, world_model: WorldModel | None) -> None:
    """wm and env+wm cannot run without a world model: refused before anything runs."""
    if cfg.feedback.uses_world_model and world_model is None:
        from planner.world_models import WORLD_MODELS

        raise UsageError(f"feedback {cfg.feedback.value!r} needs a world model (--world-model NAME or a checkpoint folder); "
                         f"valid world models: {', '.join(sorted(WORLD_MODELS))}")  # fmt: skip


def run_episode(
    task: TaskSpec, planner: Planner, cfg: EpisodeConfig | None = None, video: Path | None = None, scene: SceneSpec | None = None,
    world_model: WorldModel | None = None,
) -> dict:  # fmt: skip
    """Plan, execute and score one task; returns the episode record (JSON-ready).

    `scene` replaces the task's scene reference (for hand-built scenes; edits already applied);
    `world_model` is needed by the `wm` and `env+wm` feedback modes."""
    cfg = cfg or EpisodeConfig()
    check_world_model(cfg, world_model)
    t0 = time.perf_counter()
    backend = make_backend(task, cfg.symbolic, video, scene)
    try:
        loop = EpisodeLoop(task, planner, world_model, cfg, backend)
        ended = loop.run()
        record = episode_record(task, planner, world_model, cfg, loop, ended)
        backend.end_card(outcome_card(record), ok=record["sr"] == 1.0)
    finally:
        video_path = backend.close()
    record |= {"sim_seconds": backend.sim_seconds, "wall_seconds": time.perf_counter() - t0,
               "video": str(video_path) if video_path else None}  # fmt: skip
    if planner.name == "oracle" and task.expert_plan:
        record["symbolic_reference"] = symbolic_verdict(task, list(task.expert_plan), scene)
        first = next(r for r in record["rounds"] if r["executed"])
        record["first_plan"] = {"executable": first["failure"] is None, "success": first["failure"] is None and first["gcr_after"] == 1.0}
    return record


def outcome_card(record: dict) -> list[str]:
    """The lines a video ends on: done or not, the goal conditions, and what ended the episode."""
    done = "Task done" if record["sr"] == 1.0 else "Task not done"
    lines = [f"{done}: {record['title']} (SR {record['sr']:.0f}, GCR {record['gcr']:.2f})", ""]
    lines += [f"{'met    ' if g['holds'] else 'NOT met'}  {g['condition']}" for g in record["goal"]]
    return [*lines, "", f"Ended ({record['ended_because']}): {ended_sentence(record)}."]


def episode_record(task: TaskSpec, planner: Planner, world_model: WorldModel | None, cfg: EpisodeConfig, loop: EpisodeLoop,
                   ended: EndReason) -> dict:  # fmt: skip
    """Scores from the state after the last executed plan, plus what the loop cost."""
    executed = loop.executed()
    last = executed[-1].execution
    assert last is not None
    strict = last.failure is None
    lax = strict or last.failure.kind == FailureKind.PRECONDITION.value
    traces = [a.trace for a in loop.attempts if a.trace is not None]
    return {
        "task_id": task.id, "split": task.split, "scene": task.scene.key(), "template": task.template, "title": task.title,
        "planner": planner.name,
        "world_model": world_model.name if world_model is not None and cfg.feedback.uses_world_model else None,
        "mode": loop.backend.kind, "feedback": cfg.feedback.value, "replan_from": cfg.replan_from.value,
        "max_corrections": cfg.max_corrections,
        **scores(task.goal, last.final, strict), "exec_lax": float(lax),
        "goal": goal_status(task.goal, last.final, loop.names), "rounds": [a.to_json(task, loop.names) for a in loop.attempts],
        "corrections": len(executed) - 1, "wm_corrections": sum(a.feedback_source is FeedbackSource.WM for a in loop.attempts),
        "ended_because": ended.value, "ended_early": ended in HARD_ENDS, "env_interactions": loop.steps_total,
        "planner_calls": len(loop.attempts), "planner_seconds": sum(a.planner_seconds for a in loop.attempts),
        "wm_calls": sum(a.wm_asked for a in loop.attempts), "inner_iterations": sum(t["inner_iterations"] for t in traces),
        "forward_passes": sum(t["forward_passes"] for t in traces), "generated_tokens": sum(t["generated_tokens"] for t in traces),
        "prompt_tokens": sum(t.get("prompt_tokens", 0) for t in traces),
    }  # fmt: skip
