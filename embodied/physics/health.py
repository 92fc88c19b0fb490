"""Physics health: detect blow-ups (NaN, runaway velocity, deep penetration) as data, not hangs.

MuJoCo checks the state itself at every step: on a NaN, an infinity or a value past its limits in
qpos, qvel or qacc it warns and *resets* the data to the model's defaults (time near zero, the
robot at the origin, doors shut), so the state looks finite and calm afterwards. A health check
that only looks at the state would read a reset house as a healthy one. `StepMark` records the
simulation time and MuJoCo's blow-up warning counters before stepping; `check_health` with that
mark reports a reset (the counters went up, or time went backwards) as `was_reset`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

# MuJoCo's warnings that come with an automatic reset of the simulation state.
RESET_WARNINGS: tuple[mujoco.mjtWarning, ...] = (
    mujoco.mjtWarning.mjWARN_BADQPOS,
    mujoco.mjtWarning.mjWARN_BADQVEL,
    mujoco.mjtWarning.mjWARN_BADQACC,
)
_RESET_INDICES = np.array([int(w) for w in RESET_WARNINGS])


@dataclass(frozen=True)
class HealthLimits:
    max_penetration: float = 0.05  # m (brief impacts of falling props reach ~2 cm; blow-ups go far deeper)
    max_speed: float = 60.0  # m/s or rad/s, any degree of freedom (a blow-up runs far past this)


@dataclass(frozen=True)
class StepMark:
    """What the state was before a step: simulation time (s) and MuJoCo's reset-warning count."""

    time: float
    resets: int

    @classmethod
    def of(cls, data: mujoco.MjData) -> StepMark:
        return cls(float(data.time), reset_warnings(data))


def reset_warnings(data: mujoco.MjData) -> int:
    """How many times MuJoCo has reset this data after a bad qpos, qvel or qacc."""
    return int(data.warning.number[_RESET_INDICES].sum())


@dataclass(frozen=True)
class PhysicsHealth:
    finite: bool
    max_penetration: float  # m, deepest contact at this step (0 when none)
    max_speed: float  # largest |qvel| entry
    was_reset: bool = False  # MuJoCo reset the state since the `StepMark` the check was given

    def problem(self, limits: HealthLimits | None = None) -> str | None:
        """A sentence describing what is wrong, or None when healthy."""
        lim = limits or HealthLimits()
        if self.was_reset:
            return "a NaN or a runaway value appeared and MuJoCo reset the simulation"
        if not self.finite:
            return "the simulation state became NaN or infinite"
        if self.max_penetration > lim.max_penetration:
            return f"a contact penetrates {self.max_penetration * 1000:.0f} mm (limit {lim.max_penetration * 1000:.0f} mm)"
        if self.max_speed > lim.max_speed:
            return f"a joint moves at {self.max_speed:.1f} per second (limit {lim.max_speed:.0f})"
        return None


def max_penetration(data: mujoco.MjData) -> float:
    """Depth (m, >= 0) of the deepest active contact."""
    if data.ncon == 0:
        return 0.0
    return float(max(0.0, -data.contact.dist[: data.ncon].min()))


def check_health(data: mujoco.MjData, since: StepMark | None = None) -> PhysicsHealth:
    """The state's health now; with `since`, also whether MuJoCo reset it after that mark."""
    # It runs after every control step, so as few array passes as will do: a NaN or an infinity
    # anywhere makes the sum (qpos) or the largest magnitude (qvel) non-finite.
    speed = float(np.abs(data.qvel).max()) if data.qvel.size else 0.0
    finite = math.isfinite(float(data.qpos.sum())) and math.isfinite(speed)
    speed = speed if finite else 0.0
    was_reset = since is not None and (reset_warnings(data) > since.resets or float(data.time) < since.time)
    return PhysicsHealth(finite, max_penetration(data) if finite else float("inf"), speed, was_reset)
