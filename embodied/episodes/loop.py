"""The closed loop of one episode: ask the planner, maybe the world model, execute, feed back.

Every planner call is an `Attempt` (a record in the episode's `rounds`); `round` numbers the
environment round it belongs to, so with `wm` and `env+wm` several attempts share a round and only
one of them is executed. What the planner is shown is `history`: `Shown` plans with their feedback
sentences (and the failing step's index), oldest first, which `PlannerInput.previous_plans`,
`.feedback` and `.failed_steps` carry side by side. A world
model's sentence in `env+wm` is added for one call only and never enters `history`.

A planner that returns the plan of its previous call again ends the loop: if that plan was
executed, nothing new can come of running it (the episode ends, `same_plan`); if it was only
checked by the world model, it is executed now, since asking the world model again would repeat
its prediction.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from enum import StrEnum

from embodied.episodes.config import EndReason, EpisodeConfig, Feedback, ReplanFrom
from embodied.episodes.metrics import scores
from embodied.episodes.repairs import Repair, judge_repair
from embodied.episodes.steps import Execution, execute_plan
from embodied.execution.outcome import PlanEnd, plan_outcome
from embodied.state.goals import unmet_goal_sentence
from embodied.state.symbolic import SymbolicState
from embodied.tasks.spec import TaskSpec
from planner.base import Planner, PlannerInput, WorldModel
from skills.results import FailureKind


class FeedbackSource(StrEnum):
    ENV = "env"  # the executor's sentence: a failed step, or the unmet-goal sentence
    WM = "wm"  # the world model's prediction, the plan not executed


@dataclass
class Attempt:
    """One planner call and what came of it."""

    round: int  # the environment round it belongs to
    plan: list[str]
    planner_seconds: float
    trace: dict | None  # the planner's `last_trace` of this call (JSON), None for planners without one
    wm_asked: bool = False
    prediction: str | None = None  # the world model's sentence; None: predicted success (or not asked)
    execution: Execution | None = None  # None: not executed
    feedback_source: FeedbackSource | None = None  # where the feedback this attempt gave the planner came from
    start: SymbolicState | None = None  # the state its execution began from
    repair: Repair | None = None  # a re-plan after a step failure: what it did with it (`embodied.episodes.repairs`)
    wm_truth: bool | None = None  # whether the plan the world model judged succeeds, by the symbolic executor (None: not judged)

    def to_json(self, task: TaskSpec, names: dict[int, str]) -> dict:
        ex = self.execution
        failure = ex.failure if ex else None
        unmet = [g.describe(names) for g in task.goal if not g.holds(ex.final)] if ex and failure is None else []
        return {"round": self.round, "plan": list(self.plan), "executed": ex is not None,
                "steps": [s.__dict__ for s in ex.steps] if ex else [], "failure": failure.message if failure else None,
                "failure_kind": failure.kind if failure else None,
                "gcr_after": scores(task.goal, ex.final, failure is None)["gcr"] if ex else None, "goal_unmet": unmet,
                "feedback_source": self.feedback_source.value if self.feedback_source else None, "trace": self.trace,
                "planner_seconds": self.planner_seconds, "wm_asked": self.wm_asked, "wm_prediction": self.prediction,
                "repairs": self.repair.repairs if self.repair else None,
                "repair": self.repair.value if self.repair else None, "wm_truth": self.wm_truth}  # fmt: skip


@dataclass(frozen=True)
class Shown:
    """A plan the planner is shown again, with its feedback sentence and the index of the step that
    failed (None: it ran to its end, or the sentence is the world model's prediction)."""

    plan: tuple[str, ...]
    sentence: str
    failed_step: int | None = None


class EpisodeLoop:
    """Runs the outer loop on a backend; `run` returns why it stopped, `attempts` hold what happened."""

    def __init__(self, task: TaskSpec, planner: Planner, world_model: WorldModel | None, cfg: EpisodeConfig, backend):
        self.task, self.planner, self.world_model, self.cfg, self.backend = task, planner, world_model, cfg, backend
        self.start = backend.state()  # the task's start, which RESET re-planning shows the planner
        self.names = {n: s.class_name for n, s in self.start.nodes.items()}
        self.history: list[Shown] = []
        self.attempts: list[Attempt] = []
        self.steps_total = 0
        self._seen_trace = getattr(planner, "last_trace", None)  # a trace left from before this episode is not this episode's
        self.privileged = {"goal": [[g.relation, g.node, g.target] for g in task.goal], "expert_plan": list(task.expert_plan),
                           "tools": list(task.metadata.get("tools", ()))}  # fmt: skip

    # ---- the loop ------------------------------------------------------------------------------
    def run(self) -> EndReason:
        return self._run_world_model_only() if self.cfg.feedback is Feedback.WM else self._run_rounds()

    def _run_rounds(self) -> EndReason:
        """none, env and env+wm: one executed plan per round, environment feedback between rounds."""
        budget = self.cfg.max_corrections if self.cfg.feedback.uses_environment else 0
        for rnd in range(budget + 1):
            attempt = self.ask_planner(rnd)
            if rnd > 0:
                attempt.repair = self.repair_of(self.executed()[-1], attempt)
                if attempt.plan == self.attempts[-2].plan:  # the plan that was just executed
                    return EndReason.SAME_PLAN
            if self.cfg.feedback is Feedback.ENV_WM:
                attempt = self._check_once(attempt)
            self.execute(attempt)
            verdict = self.verdict(attempt)
            if verdict is not None:
                return verdict
            if rnd == budget:
                break
            attempt.feedback_source = FeedbackSource.ENV
            failed = attempt.execution.failure
            self.history.append(Shown(tuple(attempt.plan), self.env_sentence(attempt.execution), failed.index if failed else None))
        return EndReason.BUDGET

    def _check_once(self, attempt: Attempt) -> Attempt:
        """env+wm: on a predicted failure, re-plan once with the prediction, for this call only."""
        self.ask_world_model(attempt)
        if attempt.prediction is None:
            return attempt
        attempt.feedback_source = FeedbackSource.WM
        return self.ask_planner(attempt.round, [Shown(tuple(attempt.plan), attempt.prediction)])

    def _run_world_model_only(self) -> EndReason:
        """wm: refine against the world model without executing, then execute the last plan once."""
        attempt, repeated, replans = self.ask_planner(0), False, 0
        while True:
            self.ask_world_model(attempt)
            if attempt.prediction is None or replans == self.cfg.max_corrections:
                break
            attempt.feedback_source = FeedbackSource.WM
            self.history.append(Shown(tuple(attempt.plan), attempt.prediction))
            replans += 1
            nxt = self.ask_planner(0)
            repeated = nxt.plan == attempt.plan
            attempt = nxt
            if repeated:  # the world model would only say the same again
                break
        self.execute(attempt)
        return self.verdict(attempt) or (EndReason.SAME_PLAN if repeated else EndReason.BUDGET)

    # ---- the parts -----------------------------------------------------------------------------
    def scene(self) -> SymbolicState:
        """The state the next plan will run from: the start again after a RESET, else the world now."""
        if self.cfg.replan_from is ReplanFrom.RESET and self.executed():
            return self.start
        return self.backend.state()

    def executed(self) -> list[Attempt]:
        return [a for a in self.attempts if a.execution is not None]

    def _input(self, reader, shown: list[Shown]) -> PlannerInput:
        state = self.scene()
        return PlannerInput(self.task.id, self.task.title, self.task.description, state.describe(), state.to_graph(),
                            tuple(s.sentence for s in shown), tuple(s.plan for s in shown),
                            self.privileged if getattr(reader, "reads_privileged", False) else {},
                            tuple(s.failed_step for s in shown))  # fmt: skip

    def ask_planner(self, rnd: int, extra: list[Shown] | None = None) -> Attempt:
        inp = self._input(self.planner, self.history + (extra or []))
        t0 = time.perf_counter()
        lines = [str(x) for x in self.planner.plan(inp)]
        attempt = Attempt(rnd, lines, time.perf_counter() - t0, self._fresh_trace())
        self.attempts.append(attempt)
        return attempt

    def _fresh_trace(self) -> dict | None:
        trace = getattr(self.planner, "last_trace", None)
        if trace is None or trace is self._seen_trace:  # a planner that did not trace this call
            return None
        self._seen_trace = trace
        return trace.to_json()

    def ask_world_model(self, attempt: Attempt) -> None:
        assert self.world_model is not None
        attempt.wm_asked = True
        attempt.prediction = self.world_model.predict(self._input(self.world_model, self.history), list(attempt.plan))
        # What the plan really does from where it would run, so that every run measures the world model on the planner's own plans.
        attempt.wm_truth = plan_outcome(self.scene(), self.task.goal, attempt.plan).kind == PlanEnd.SUCCESS

    def execute(self, attempt: Attempt) -> None:
        if self.cfg.replan_from is ReplanFrom.RESET and self.executed():
            self.backend.reset()
        steps_left = self.cfg.max_steps - self.steps_total
        attempt.start = self.backend.state()
        attempt.execution = execute_plan(self.backend, attempt.plan, attempt.round, steps_left, self.cfg.max_steps, self.names)
        self.steps_total += attempt.execution.executed

    def repair_of(self, failed: Attempt, replan: Attempt) -> Repair | None:
        """What `replan` did with the step `failed` stopped at (None: it did not stop at a step)."""
        ex = failed.execution
        if ex is None or ex.failure is None or failed.start is None:
            return None
        from_start = self.cfg.replan_from is ReplanFrom.RESET
        return judge_repair(self.task.goal, failed.start, failed.plan, ex.failure.index, self.scene(), replan.plan, from_start)

    def unmet(self, state: SymbolicState) -> list:
        return [g for g in self.task.goal if not g.holds(state)]

    def verdict(self, attempt: Attempt) -> EndReason | None:
        """Why the loop must stop after this executed attempt, or None when there is feedback to give."""
        ex = attempt.execution
        assert ex is not None
        if ex.failure is not None:
            if ex.failure.kind == FailureKind.PHYSICS_UNSTABLE.value:
                return EndReason.PHYSICS
            if ex.failure.kind == FailureKind.INTERNAL_ERROR.value:
                return EndReason.INTERNAL_ERROR
            return EndReason.STEP_BUDGET if ex.failure.phase == "episode" else None
        if not self.unmet(ex.final):
            return EndReason.SUCCESS
        return None if self.cfg.goal_feedback and attempt.plan else EndReason.SCRIPT_DONE

    def env_sentence(self, ex: Execution) -> str:
        return ex.failure.message if ex.failure else unmet_goal_sentence(self.unmet(ex.final), self.names)
