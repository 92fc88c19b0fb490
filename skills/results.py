"""Typed skill outcomes: `FailureKind`, `SkillResult`, and the internal `SkillFailure` signal."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum

from skills.actions import Action


class FailureKind(StrEnum):
    """Why a skill failed. `NONE` on success."""

    NONE = "NONE"
    INVALID_ARGUMENT = "INVALID_ARGUMENT"  # unknown object, wrong arity, unknown verb
    PRECONDITION = "PRECONDITION"  # not close, hand full, not held, closed container, ...
    PATH_BLOCKED = "PATH_BLOCKED"  # no collision-free base path
    COLLISION = "COLLISION"  # hard contact with furniture while moving
    UNREACHABLE = "UNREACHABLE"  # IK does not converge from any base pose tried
    GRASP_FAILED = "GRASP_FAILED"  # fingers missed the object or it slipped during the lift
    NO_SPACE = "NO_SPACE"  # no collision-free spot in the target region
    PLACEMENT_UNSTABLE = "PLACEMENT_UNSTABLE"  # released object did not come to rest ON / INSIDE
    BLOCKED = "BLOCKED"  # door or drawer would not move through 70% of its range
    PHYSICS_UNSTABLE = "PHYSICS_UNSTABLE"  # NaN, runaway velocity or deep penetration
    TIMEOUT = "TIMEOUT"  # the skill's time budget ran out
    INTERNAL_ERROR = "INTERNAL_ERROR"  # a bug in a skill (reported, never raised)


@dataclass(frozen=True)
class SkillResult:
    """Outcome of one action. `message` is the feedback sentence a planner reads."""

    action: Action
    success: bool
    kind: FailureKind
    phase: str
    message: str
    symbolic: bool = False  # effect applied symbolically (verbs a robot cannot really do)
    sim_steps: int = 0
    sim_seconds: float = 0.0
    wall_seconds: float = 0.0
    ik_seconds: float = 0.0
    details: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {
            "action": {"verb": self.action.verb, "args": list(self.action.args), "names": list(self.action.names)},
            "success": self.success,
            "kind": self.kind.value,
            "phase": self.phase,
            "message": self.message,
            "symbolic": self.symbolic,
            "sim_steps": self.sim_steps,
            "sim_seconds": self.sim_seconds,
            "wall_seconds": self.wall_seconds,
            "ik_seconds": self.ik_seconds,
            "details": self.details,
        }


class SkillFailure(Exception):
    """Raised inside a skill to stop it; the executor turns it into a failed `SkillResult`.

    `reason` completes the sentence "<action> failed: <reason>" and names objects by node id
    placeholders `{0}`, `{1}` (the action's arguments) or `{node:ID}`, resolved by the verbaliser.
    """

    def __init__(self, kind: FailureKind, phase: str, reason: str, **details):
        super().__init__(reason)
        self.kind, self.phase, self.reason, self.details = kind, phase, reason, details
