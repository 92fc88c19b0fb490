"""What a model of this package is for: planning, or judging a plan (the world model in its forms).

A checkpoint's manifest names its role; the prompt text (`planner.lm.text`) and the way the learned
world model reads its output (`planner.lm.world_model`) follow from it.
"""

from __future__ import annotations

from enum import StrEnum


class Role(StrEnum):
    """Which model an example trains: the planner (writes plans) or the world model (writes outcomes)."""

    PLANNER = "planner"
    WORLD_MODEL = "world_model"  # reads the whole plan, then writes its outcome
    STEP_WORLD_MODEL = "step_world_model"  # writes a verdict after each step of the plan, then the outcome
    TRACKED_STEP_WORLD_MODEL = "tracked_step_world_model"  # the same, reading the plan's claimed state after each `ok`

    @property
    def judges_steps(self) -> bool:
        """Whether this role writes a verdict after each step (a step world model, tracked or not)."""
        return self in (Role.STEP_WORLD_MODEL, Role.TRACKED_STEP_WORLD_MODEL)
