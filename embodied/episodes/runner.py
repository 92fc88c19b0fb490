"""The episode runner: ask a planner for a script, execute it line by line, feed failures back.

One episode, in rounds. Each round the planner gets the task, the current scene (text and graph)
and the feedback so far, and returns script lines; they are parsed and executed in order until
one fails. A malformed line fails like an action does, with a sentence naming the line and what
is valid. With `feedback="env"` and `max_corrections=K`, the failure sentence goes back to the
planner and it re-plans from the state the world is in now, at most K times; with "none" the
first failure ends the episode. A physics blow-up or an internal error always ends it; after a
blow-up the episode is scored on the last state before it, since MuJoCo has reset the house.

A script that runs to the end with goal conditions still unmet (a step that succeeded bumped a
closed door open again) is reported the same way, with `goal_feedback` (the default): the sentence
names the conditions that do not hold, and the planner may re-plan. Such a round counts as
executed, and the episode's metrics are taken from the final state as always.

Alongside every physical episode the expert plan's symbolic verdict is recorded
(`symbolic_reference`), so symbolic/physical agreement on expert plans can be measured.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

from embodied.episodes.backends import make_backend
from embodied.episodes.metrics import goal_status, scores
from embodied.errors import UsageError
from embodied.execution.symbolic import SymbolicExecutor
from embodied.scene.spec import SceneSpec
from embodied.script.parser import ParseIssue, ScriptLine, parse_line
from embodied.state.declared import declared_state
from embodied.state.symbolic import SymbolicState
from embodied.tasks.spec import TaskSpec, task_scene
from planner.base import Planner, PlannerInput
from skills.actions import Action
from skills.results import FailureKind, SkillResult
from skills.verbalize import shorten

FEEDBACK_MODES = ("none", "env", "wm", "env+wm")
ENDS_EPISODE = frozenset({FailureKind.PHYSICS_UNSTABLE.value, FailureKind.INTERNAL_ERROR.value})


@dataclass(frozen=True)
class EpisodeConfig:
    symbolic: bool = False  # run in the symbolic executor instead of physics
    feedback: str = "none"  # none | env (wm and env+wm need a world model: the planner issue)
    max_corrections: int = 0  # re-plans allowed after failures (with feedback)
    max_steps: int = 80  # executed lines per episode, over all rounds
    goal_feedback: bool = True  # a script that ran to the end with unmet goal conditions gets feedback naming them

    def __post_init__(self) -> None:
        if self.feedback not in FEEDBACK_MODES:
            raise UsageError(f"feedback {self.feedback!r} is not one of {', '.join(FEEDBACK_MODES)}")
        if self.feedback in ("wm", "env+wm"):
            raise UsageError(f"feedback {self.feedback!r} needs a learned world model, and none is registered yet; valid now: none, env")
        if self.max_corrections < 0:
            raise UsageError(f"max_corrections must be 0 or more, not {self.max_corrections}")
        if self.max_steps < 1:
            raise UsageError(f"max_steps must be 1 or more, not {self.max_steps}")


@dataclass
class StepRecord:
    round: int
    index: int
    line: str
    success: bool
    kind: str
    phase: str
    message: str
    verb: str = ""
    symbolic_verb: bool = False
    sim_steps: int = 0
    sim_seconds: float = 0.0
    wall_seconds: float = 0.0
    ik_seconds: float = 0.0
    changes: dict = field(default_factory=dict)  # facts added / removed by this step

    @classmethod
    def from_result(cls, rnd: int, i: int, line: str, r: SkillResult, changes: dict) -> StepRecord:
        return cls(rnd, i, line, r.success, r.kind.value, r.phase, r.message, r.action.verb, r.symbolic, r.sim_steps, r.sim_seconds,
                   r.wall_seconds, r.ik_seconds, changes)  # fmt: skip


def unmet_goal_sentence(unmet, names: dict[int, str]) -> str:
    """Feedback for a script that ran to the end without reaching the goal."""
    return "The script ran to the end, but the task is not done: " + "; ".join(f"{g.describe(names)} does not hold" for g in unmet) + "."


def fact_changes(before, after) -> dict[str, list[list]]:
    """Facts a step added and removed, as sorted lists (JSON-ready)."""
    a, b = before.facts(), after.facts()
    return {"added": [list(f) for f in sorted(b - a, key=str)], "removed": [list(f) for f in sorted(a - b, key=str)]}


def to_action(line: ScriptLine, bindings: dict[str, int] | None = None) -> Action | ParseIssue:
    nodes = []
    for arg in line.args:
        node = arg.node(bindings)
        if node is None:
            shown = f'In "{shorten(str(line))}", ({shorten(arg.id, 24)})'
            return ParseIssue(str(line), f"{shown} is not an object id of this scene; ids are integers such as (12).")
        nodes.append(node)
    return Action(line.verb, tuple(nodes), tuple(a.name for a in line.args))


def symbolic_verdict(task: TaskSpec, lines: list[str], scene: SceneSpec | None = None) -> dict:
    """Run `lines` in the symbolic executor from the task's initial state: did it execute, succeed?"""
    ex = SymbolicExecutor(declared_state(scene or task_scene(task)))
    executed = 0
    for text in lines:
        parsed = parse_line(text)
        action = to_action(parsed) if isinstance(parsed, ScriptLine) else parsed
        if isinstance(action, ParseIssue) or not ex.execute(action).success:
            break
        executed += 1
    ok = executed == len(lines)
    return {"executable": ok, "success": ok and all(g.holds(ex.state) for g in task.goal), "steps_executed": executed}


def run_episode(
    task: TaskSpec, planner: Planner, cfg: EpisodeConfig | None = None, video: Path | None = None, scene: SceneSpec | None = None
) -> dict:
    """Plan, execute and score one task; returns the episode record (JSON-ready).

    `scene` replaces the task's scene reference (for hand-built scenes; edits already applied)."""
    cfg = cfg or EpisodeConfig()
    t0 = time.perf_counter()
    backend = make_backend(task, cfg.symbolic, video, scene)
    names = {n: s.class_name for n, s in backend.state().nodes.items()}
    rounds: list[dict] = []
    feedback: list[str] = []
    plans: list[tuple[str, ...]] = []
    planner_s, steps_total, ended = 0.0, 0, False
    valid: SymbolicState | None = None  # the last state before a physics blow-up, which ends the episode
    max_rounds = 1 + (cfg.max_corrections if cfg.feedback != "none" else 0)
    privileged = {"goal": [[g.relation, g.node, g.target] for g in task.goal], "expert_plan": list(task.expert_plan),
                  "tools": list(task.metadata.get("tools", ()))}  # fmt: skip
    try:
        for rnd in range(max_rounds):
            state = backend.state()
            inp = PlannerInput(task.id, task.title, task.description, state.describe(), state.to_graph(), tuple(feedback), tuple(plans),
                               privileged if getattr(planner, "reads_privileged", False) else {})  # fmt: skip
            tp = time.perf_counter()
            lines = [str(x) for x in planner.plan(inp)]
            planner_s += time.perf_counter() - tp
            plans.append(tuple(lines))
            steps, failure = [], None
            for i, text in enumerate(lines):
                if steps_total >= cfg.max_steps:
                    failure = StepRecord(rnd, i, text, False, FailureKind.TIMEOUT.value, "episode",
                                         f"The episode's budget of {cfg.max_steps} actions is used up.")  # fmt: skip
                    steps.append(failure)
                    break
                parsed = parse_line(text)
                action = to_action(parsed) if isinstance(parsed, ScriptLine) else parsed
                if isinstance(action, ParseIssue):
                    failure = StepRecord(rnd, i, text, False, FailureKind.INVALID_ARGUMENT.value, "parse", action.message)
                    if hasattr(backend, "note"):
                        backend.note(text, action.message)
                    steps.append(failure)
                    break
                before = backend.state()
                result = backend.execute(action, caption=f"{rnd + 1}.{i + 1} {action.script(names)}")
                steps_total += 1
                if result.kind is FailureKind.PHYSICS_UNSTABLE:  # the world after it is not the house: keep the state before
                    valid = before
                    changes = {}
                else:
                    changes = fact_changes(before, backend.state())
                steps.append(StepRecord.from_result(rnd, i, text, result, changes))
                if not result.success:
                    failure = steps[-1]
                    break
            now = valid or backend.state()
            unmet = [g for g in task.goal if not g.holds(now)] if failure is None else []
            rounds.append({"plan": list(lines), "steps": [s.__dict__ for s in steps], "failure": failure.message if failure else None,
                           "failure_kind": failure.kind if failure else None, "gcr_after": scores(task.goal, now, failure is None)["gcr"],
                           "goal_unmet": [g.describe(names) for g in unmet]})  # fmt: skip
            if failure is None:
                if not (cfg.goal_feedback and unmet and steps):
                    break
                feedback.append(unmet_goal_sentence(unmet, names))
                continue
            if failure.kind in ENDS_EPISODE or failure.phase == "episode":
                ended = True
                break
            feedback.append(failure.message)
        final = valid or backend.state()
    finally:
        video_path = backend.close()
    executable = rounds[-1]["failure"] is None
    s = scores(task.goal, final, executable)
    record = {
        "task_id": task.id, "split": task.split, "template": task.template, "title": task.title, "planner": planner.name,
        "mode": backend.kind, "feedback": cfg.feedback, "max_corrections": cfg.max_corrections, **s,
        "goal": goal_status(task.goal, final, names), "rounds": rounds, "corrections": len(rounds) - 1, "ended_early": ended,
        "env_interactions": steps_total, "planner_calls": len(rounds), "planner_seconds": planner_s,
        "sim_seconds": backend.sim_seconds, "wall_seconds": time.perf_counter() - t0, "video": str(video_path) if video_path else None,
    }  # fmt: skip
    if planner.name == "oracle" and task.expert_plan:
        record["symbolic_reference"] = symbolic_verdict(task, list(task.expert_plan), scene)
        first = rounds[0]
        record["first_plan"] = {"executable": first["failure"] is None, "success": first["failure"] is None and first["gcr_after"] == 1.0}
    return record
