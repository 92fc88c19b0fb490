"""Physics health: detect blow-ups (NaN, runaway velocity, deep penetration) as data, not hangs."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np


@dataclass(frozen=True)
class HealthLimits:
    max_penetration: float = 0.05  # m (brief impacts of falling props reach ~2 cm; blow-ups go far deeper)
    max_speed: float = 60.0  # m/s or rad/s, any degree of freedom (a blow-up runs far past this)


@dataclass(frozen=True)
class PhysicsHealth:
    finite: bool
    max_penetration: float  # m, deepest contact at this step (0 when none)
    max_speed: float  # largest |qvel| entry

    def problem(self, limits: HealthLimits | None = None) -> str | None:
        """A sentence describing what is wrong, or None when healthy."""
        lim = limits or HealthLimits()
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


def check_health(data: mujoco.MjData) -> PhysicsHealth:
    finite = bool(np.isfinite(data.qpos).all() and np.isfinite(data.qvel).all())
    speed = float(np.abs(data.qvel).max()) if finite and data.qvel.size else 0.0
    return PhysicsHealth(finite, max_penetration(data) if finite else float("inf"), speed)
