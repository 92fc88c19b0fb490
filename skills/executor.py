"""`SkillExecutor`: runs one typed action in a world and returns a `SkillResult`, never raising.

Order: verb and arguments are checked (INVALID_ARGUMENT), then preconditions are read from the
physical state (PRECONDITION), then the skill runs under its time budget. Any failure, expected
or not, becomes a result with a kind and a feedback sentence; an unexpected exception is
reported as INTERNAL_ERROR with its traceback in `details`, so a benchmark run never dies.
"""

from __future__ import annotations

import time
import traceback

from embodied.physics.world import World
from skills.actions import Action
from skills.arguments import check_arguments
from skills.context import SkillConfig, SkillContext
from skills.grasping import drop_held
from skills.motion import fold_arm
from skills.registry import SKILLS
from skills.results import FailureKind, SkillFailure, SkillResult
from skills.verbalize import failure_sentence, success_sentence

ENDS_EPISODE = frozenset({FailureKind.PHYSICS_UNSTABLE, FailureKind.INTERNAL_ERROR})


class SkillExecutor:
    def __init__(self, world: World, config: SkillConfig | None = None):
        self.world = world
        self.ctx = SkillContext(world, config)

    @property
    def frame_hooks(self):
        return self.ctx.controller.frame_hooks

    def execute(self, action: Action) -> SkillResult:
        c = self.ctx.controller
        steps0, ik0, t_sim0, t0 = c.sim_steps, c.ik_seconds, self.world.time, time.perf_counter()
        names = self.ctx.class_names()
        spec = SKILLS.get(action.verb.upper())
        symbolic = bool(spec and spec.symbolic)
        c.caption = action.script(names)
        self.ctx.forget_grid()
        try:
            check_arguments(action, self.ctx.class_names())
            assert spec is not None
            action = Action(spec.verb, action.args, action.names)
            reason = spec.precondition(self.ctx.state(), action.args)
            if reason:
                raise SkillFailure(FailureKind.PRECONDITION, "precondition", reason)
            c.deadline = self.world.time + self.ctx.config.budget(spec.budget)
            spec.run(self.ctx, action)
            if spec.effect is not None:
                node = spec.effect.target(self.world.scene.index.robot.node_id, action.args)
                attrs = self.world.attributes.setdefault(node, set())
                attrs.difference_update(spec.effect.remove)
                attrs.update(spec.effect.add)
            kind, phase, message, details = FailureKind.NONE, "done", success_sentence(action, names), {}
        except SkillFailure as f:
            kind, phase, message, details = f.kind, f.phase, failure_sentence(action, f.reason, names), dict(f.details)
            self._recover(kind)
        except Exception as e:  # a bug: report it, keep the episode's bookkeeping intact
            kind, phase = FailureKind.INTERNAL_ERROR, "internal"
            message = failure_sentence(action, f"an internal error occurred ({type(e).__name__}: {e})", names)
            details = {"traceback": traceback.format_exc()}
        finally:
            c.deadline = float("inf")
            c.monitor_collisions = False
        return SkillResult(
            action=action, success=kind is FailureKind.NONE, kind=kind, phase=phase, message=message, symbolic=symbolic,
            sim_steps=c.sim_steps - steps0, sim_seconds=self.world.time - t_sim0, wall_seconds=time.perf_counter() - t0,
            ik_seconds=c.ik_seconds - ik0, details=details,
        )  # fmt: skip

    def _recover(self, kind: FailureKind) -> None:
        """After a failure, put the arm back in a safe posture (best effort, untimed)."""
        if kind in ENDS_EPISODE or kind in (FailureKind.INVALID_ARGUMENT, FailureKind.PRECONDITION):
            return
        c = self.ctx.controller
        c.deadline = self.world.time + 10.0
        try:
            if self.ctx.held is not None and self.ctx.held.node_id not in self.ctx.state().held():
                drop_held(self.ctx)
            fold_arm(self.ctx, "recover")
        except SkillFailure:
            pass
