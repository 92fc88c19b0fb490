"""`World`: one simulated household: compiled scene, MuJoCo data, state readout and attributes.

The world owns the only mutable simulation state. Non-physical states (CLEAN / DIRTY) live in
`attributes`, keyed by node id, because no joint or contact encodes them.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from embodied.physics.health import PhysicsHealth, StepMark, check_health, max_penetration
from embodied.scene.builder import CompiledScene, PhysicsConfig, build_scene
from embodied.scene.spec import SceneSpec
from embodied.state.readout import ReadoutConfig, StateReader
from embodied.state.symbolic import PHYSICAL_STATES, SymbolicState


@dataclass(frozen=True)
class SettleReport:
    seconds: float
    max_drift: float  # m, largest displacement of any prop from its initial position
    max_penetration: float  # m, deepest contact seen during the run
    finite: bool
    was_reset: bool = False  # MuJoCo reset the simulation after a blow-up during the run

    @property
    def stable(self) -> bool:
        return self.finite and not self.was_reset


class World:
    def __init__(self, scene: CompiledScene, readout: ReadoutConfig | None = None):
        self.scene = scene
        self.model = scene.model
        self.data = scene.make_data()
        self.reader = StateReader(scene, readout)
        self.attributes: dict[int, set[str]] = {}
        self.reset()

    @classmethod
    def from_spec(cls, spec: SceneSpec, physics: PhysicsConfig | None = None, readout: ReadoutConfig | None = None) -> World:
        return cls(build_scene(spec, physics), readout)

    def reset(self) -> None:
        """Back to the initial keyframe and the spec's non-physical states."""
        self.scene.reset(self.data)
        spec = self.scene.spec
        self.attributes = {p.id: set(p.states) - PHYSICAL_STATES for p in spec.props}
        for f in spec.fixtures:
            self.attributes[f.id] = set(f.states) - PHYSICAL_STATES

    @property
    def time(self) -> float:
        return float(self.data.time)

    def step(self, n: int = 1) -> None:
        mujoco.mj_step(self.model, self.data, nstep=n)

    def state(self) -> SymbolicState:
        return self.reader.read(self.data, self.attributes)

    def health(self, since: StepMark | None = None) -> PhysicsHealth:
        """Health now; with `since` (taken before stepping), also whether MuJoCo reset the state."""
        return check_health(self.data, since)

    def prop_positions(self) -> np.ndarray:
        """(n_props, 3) world positions of the props' body origins, in spec order."""
        return np.array([self.data.xpos[b.body_id] for b in self.scene.index.props.values()]).reshape(-1, 3)

    def settle(self, seconds: float = 2.0) -> SettleReport:
        """Simulate `seconds` from the current state and report how far props moved."""
        start = self.prop_positions()
        mark = StepMark.of(self.data)
        deepest = max_penetration(self.data)
        for _ in range(int(round(seconds / self.model.opt.timestep))):
            mujoco.mj_step(self.model, self.data)
            deepest = max(deepest, max_penetration(self.data))
        health = self.health(mark)
        drift = float(np.linalg.norm(self.prop_positions() - start, axis=1).max()) if len(start) else 0.0
        stable = health.finite and not health.was_reset
        return SettleReport(seconds, drift if stable else float("inf"), deepest, health.finite, health.was_reset)
