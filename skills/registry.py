"""The skill registry: each verb of `skills.verbs` paired with the skill that executes it physically.

`SKILLS[verb]` is a `SkillSpec`: the verb's data (arity, preconditions, budget, effect) plus `run`,
which moves the robot. Symbolic verbs only face their object (see `skills.verbs`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from embodied.scene.spec import Relation
from skills.actions import Action
from skills.articulation import articulate
from skills.context import SkillContext
from skills.grasping import grab
from skills.locomotion import face, point_at, walk_to_object, walk_to_room
from skills.placing import drop, place, put_back, wipe
from skills.pressing import press_switch, touch
from skills.verbs import PHYSICAL_VERBS, SYMBOLIC_VERBS, VERBS, StateEffect, VerbSpec

Run = Callable[[SkillContext, Action], None]
__all__ = ["PHYSICAL_VERBS", "SKILLS", "SYMBOLIC_VERBS", "SkillSpec", "StateEffect"]


@dataclass(frozen=True)
class SkillSpec:
    """A verb and its physical skill. Attribute access falls through to the `VerbSpec`."""

    spec: VerbSpec
    run: Run

    def __getattr__(self, name: str):
        if name in ("spec", "run") or name.startswith("__"):  # not yet set (copy, pickle)
            raise AttributeError(name)
        return getattr(self.spec, name)


def _walk(ctx: SkillContext, a: Action, run: bool = False) -> None:
    target = a.args[0]
    if ctx.world.scene.index.nodes[target].kind == "room":
        walk_to_room(ctx, target, run)
    else:
        walk_to_object(ctx, target, run)


def _face_last(ctx: SkillContext, a: Action) -> None:
    """Symbolic verbs: face the object physically (unless it is in the hand)."""
    if a.args and a.args[-1] not in ctx.state().held():
        face(ctx, a.args[-1])


def _no_motion(ctx: SkillContext, a: Action) -> None:
    """Symbolic verbs on the robot itself or on the held object: nothing moves."""


RUNS: dict[str, Run] = {
    "WALK": _walk,
    "RUN": lambda c, a: _walk(c, a, run=True),
    "FIND": _walk,
    "TURNTO": lambda c, a: face(c, a.args[0]),
    "LOOKAT": lambda c, a: face(c, a.args[0]),
    "POINTAT": lambda c, a: point_at(c, a.args[0]),
    "GRAB": lambda c, a: grab(c, a.args[0]),
    "PUTBACK": lambda c, a: place(c, a.args[1], Relation.ON),
    "PUTIN": lambda c, a: place(c, a.args[1], Relation.INSIDE),
    "PUTOBJBACK": lambda c, a: put_back(c),
    "DROP": lambda c, a: drop(c) and None,
    "RELEASE": lambda c, a: drop(c) and None,
    "OPEN": lambda c, a: articulate(c, a.args[0], 0.9, "OPEN"),
    "CLOSE": lambda c, a: articulate(c, a.args[0], 0.0, "CLOSE"),
    "SWITCHON": lambda c, a: press_switch(c, a.args[0], True),
    "SWITCHOFF": lambda c, a: press_switch(c, a.args[0], False),
    "TOUCH": lambda c, a: touch(c, a.args[0]),
    "PUSH": lambda c, a: touch(c, a.args[0], shove=0.08),
    "PULL": lambda c, a: touch(c, a.args[0], shove=-0.08),
    "WIPE": lambda c, a: wipe(c, a.args[0]),
}
for _verb in SYMBOLIC_VERBS:
    RUNS[_verb] = _face_last if VERBS[_verb].turn else _no_motion
if set(RUNS) != set(VERBS):  # pragma: no cover - a registry edit without its skill
    raise RuntimeError(f"verbs without a skill: {sorted(set(VERBS) - set(RUNS))}; skills without a verb: {sorted(set(RUNS) - set(VERBS))}")
SKILLS: dict[str, SkillSpec] = {v: SkillSpec(VERBS[v], RUNS[v]) for v in VERBS}
assert set(PHYSICAL_VERBS) | set(SYMBOLIC_VERBS) == set(SKILLS)
