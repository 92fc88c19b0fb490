"""How an episode runs: the feedback mode, where re-planned rounds start, budgets, and why it ended.

- `Feedback.NONE`: one plan, executed once.
- `Feedback.ENV`: the executor's failure sentence (or the unmet-goal sentence) goes back to the
  planner, which re-plans; at most `max_corrections` re-plans.
- `Feedback.WM`: a world model checks each plan before it runs; a predicted failure goes back as
  feedback and the planner re-plans (at most `max_corrections` times) without executing; the last
  plan is executed once and scores the episode.
- `Feedback.ENV_WM`: every round asks the world model first and re-plans once on a predicted
  failure (that sentence is kept for the round only), then executes; environment failures go back
  as with `ENV`, and only environment rounds count against `max_corrections`.

`ReplanFrom.CURRENT`: a re-planned round goes on from the state the world is in now.
`ReplanFrom.RESET` (the paper's protocol): the world is put back to the task's start and the
whole new plan runs from there; the planner is shown the start state.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

from embodied.errors import UsageError


class Feedback(StrEnum):
    NONE = "none"
    ENV = "env"
    WM = "wm"
    ENV_WM = "env+wm"

    @property
    def uses_world_model(self) -> bool:
        return self in (Feedback.WM, Feedback.ENV_WM)

    @property
    def uses_environment(self) -> bool:
        return self in (Feedback.ENV, Feedback.ENV_WM)


class ReplanFrom(StrEnum):
    CURRENT = "current"  # the robot goes on from where it is
    RESET = "reset"  # the world goes back to the task's start; the whole new plan runs again


class EndReason(StrEnum):
    """Why an episode's loop stopped (the record's `ended_because`)."""

    SUCCESS = "success"  # the last executed plan ran to its end and every goal condition holds
    SAME_PLAN = "same_plan"  # the planner returned the plan of its previous call again
    BUDGET = "budget"  # no re-plan left (max_corrections used, or a mode that executes once)
    SCRIPT_DONE = "script_done"  # the script ran to its end short of the goal, with nothing to feed back
    STEP_BUDGET = "step_budget"  # max_steps actions executed over all rounds
    PHYSICS = "physics"  # the simulation blew up; the episode is scored on the state before it
    INTERNAL_ERROR = "internal_error"  # a skill raised (a bug), reported as a step failure


FEEDBACK_MODES = tuple(m.value for m in Feedback)
REPLAN_MODES = tuple(m.value for m in ReplanFrom)


def _enum(cls: type[StrEnum], value: object, what: str) -> StrEnum:
    try:
        return cls(value)
    except ValueError:
        raise UsageError(f"{what} {value!r} is not one of {', '.join(m.value for m in cls)}") from None


@dataclass(frozen=True)
class EpisodeConfig:
    symbolic: bool = False  # run in the symbolic executor instead of physics
    feedback: Feedback = Feedback.NONE  # a `Feedback` or its name; wm and env+wm need a world model
    max_corrections: int = 0  # re-plans allowed after failures (environment failures; for wm, predicted ones)
    max_steps: int = 80  # executed lines per episode, over all rounds
    goal_feedback: bool = True  # a script that ran to the end with unmet goal conditions gets feedback naming them
    replan_from: ReplanFrom = ReplanFrom.CURRENT  # a `ReplanFrom` or its name

    def __post_init__(self) -> None:
        # names are accepted so configs read from JSON or the command line need no conversion
        object.__setattr__(self, "feedback", _enum(Feedback, self.feedback, "feedback"))
        object.__setattr__(self, "replan_from", _enum(ReplanFrom, self.replan_from, "replan_from"))
        if self.max_corrections < 0:
            raise UsageError(f"max_corrections must be 0 or more, not {self.max_corrections}")
        if self.max_steps < 1:
            raise UsageError(f"max_steps must be 1 or more, not {self.max_steps}")
