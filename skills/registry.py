"""The skill registry: every script verb, its arity, preconditions, time budget and executor.

Physical skills move the robot under physics. Verbs a robot cannot really do (SIT, EAT, ...) are
`symbolic`: the robot faces the object physically, then the symbolic effect is applied to the
world's attributes; their results carry `symbolic=True` so reports can tell the two apart.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from skills import preconditions as pre
from skills.actions import Action
from skills.articulation import articulate
from skills.context import SkillContext
from skills.grasping import grab
from skills.locomotion import face, point_at, walk_to_object, walk_to_room
from skills.placing import drop, place, put_back, wipe
from skills.pressing import press_switch, touch

Run = Callable[[SkillContext, Action], None]


@dataclass(frozen=True)
class SkillSpec:
    verb: str
    arity: int
    run: Run
    precondition: pre.Check
    budget: str
    symbolic: bool = False
    doc: str = ""


def _walk(ctx: SkillContext, a: Action, run: bool = False) -> None:
    target = a.args[0]
    if ctx.world.scene.index.nodes[target].kind == "room":
        walk_to_room(ctx, target, run)
    else:
        walk_to_object(ctx, target, run)


def _attr(ctx: SkillContext, node: int, add: tuple[str, ...] = (), remove: tuple[str, ...] = ()) -> None:
    attrs = ctx.world.attributes.setdefault(node, set())
    attrs.difference_update(remove)
    attrs.update(add)


def _symbolic(add: tuple[str, ...] = (), remove: tuple[str, ...] = (), on_robot: bool = False, turn: bool = True) -> Run:
    """Face the object physically, then apply a symbolic state change."""

    def run(ctx: SkillContext, a: Action) -> None:
        if turn and a.args:
            face(ctx, a.args[-1])
        node = ctx.world.scene.index.robot.node_id if on_robot or not a.args else a.args[0]
        _attr(ctx, node, add, remove)

    return run


def _clean(ctx: SkillContext, a: Action) -> None:
    if a.args[0] not in ctx.state().held():
        face(ctx, a.args[0])
    _attr(ctx, a.args[0], ("CLEAN",), ("DIRTY",))


def _wipe(ctx: SkillContext, a: Action) -> None:
    wipe(ctx, a.args[0])
    _attr(ctx, a.args[0], ("CLEAN",), ("DIRTY",))


_SPECS = [
    SkillSpec("WALK", 1, _walk, pre.anything, "navigate", doc="drive to a room, or next to an object"),
    SkillSpec("RUN", 1, lambda c, a: _walk(c, a, run=True), pre.anything, "navigate", doc="WALK at a higher speed"),
    SkillSpec("FIND", 1, _walk, pre.anything, "navigate", doc="drive next to an object"),
    SkillSpec("TURNTO", 1, lambda c, a: face(c, a.args[0]), pre.anything, "default", doc="turn the base to face an object"),
    SkillSpec("LOOKAT", 1, lambda c, a: face(c, a.args[0]), pre.anything, "default", doc="turn the head camera (base) to face an object"),
    SkillSpec("POINTAT", 1, lambda c, a: point_at(c, a.args[0]), pre.anything, "default", doc="point the arm at an object"),
    SkillSpec("GRAB", 1, lambda c, a: grab(c, a.args[0]), pre.grab, "grab", doc="grasp and lift a prop"),
    SkillSpec("PUTBACK", 2, lambda c, a: place(c, a.args[1], "ON"), pre.put("ON"), "place", doc="place the held prop on a surface"),
    SkillSpec(
        "PUTIN", 2, lambda c, a: place(c, a.args[1], "INSIDE"), pre.put("INSIDE"), "place", doc="place the held prop inside a container"
    ),
    SkillSpec("PUTOBJBACK", 1, lambda c, a: put_back(c), pre.putobjback, "place", doc="put the held prop back where it was taken from"),
    SkillSpec("DROP", 1, lambda c, a: drop(c) and None, pre.drop, "default", doc="open the hand and let the prop fall"),
    SkillSpec("RELEASE", 1, lambda c, a: drop(c) and None, pre.drop, "default", doc="same as DROP"),
    SkillSpec(
        "OPEN",
        1,
        lambda c, a: articulate(c, a.args[0], 0.9, "OPEN"),
        pre.open_,
        "articulate",
        doc="pull a door or drawer open by its handle",
    ),
    SkillSpec(
        "CLOSE",
        1,
        lambda c, a: articulate(c, a.args[0], 0.0, "CLOSE"),
        pre.close_,
        "articulate",
        doc="move a door or drawer shut by its handle",
    ),
    SkillSpec("SWITCHON", 1, lambda c, a: press_switch(c, a.args[0], True), pre.switch(True), "switch", doc="press the rocker switch on"),
    SkillSpec(
        "SWITCHOFF", 1, lambda c, a: press_switch(c, a.args[0], False), pre.switch(False), "switch", doc="press the rocker switch off"
    ),
    SkillSpec("TOUCH", 1, lambda c, a: touch(c, a.args[0]), pre.free_and_close, "default", doc="touch an object with the fingertips"),
    SkillSpec("PUSH", 1, lambda c, a: touch(c, a.args[0], shove=0.08), pre.free_and_close, "default", doc="push an object 8 cm away"),
    SkillSpec("PULL", 1, lambda c, a: touch(c, a.args[0], shove=-0.08), pre.free_and_close, "default", doc="pull an object 8 cm closer"),
    SkillSpec("WIPE", 1, _wipe, pre.wipe, "place", doc="rub the held object across a surface; the surface becomes CLEAN"),
    # Verbs a robot cannot really do: approach and orient physically, then apply the symbolic effect.
    SkillSpec("SIT", 1, _symbolic(("SITTING",), on_robot=True), pre.sit, "default", True),
    SkillSpec("LIE", 1, _symbolic(("LYING",), on_robot=True), pre.lie, "default", True),
    SkillSpec("STANDUP", 0, _symbolic(remove=("SITTING", "LYING"), on_robot=True), pre.standup, "default", True),
    SkillSpec("SLEEP", 0, _symbolic(("SLEEPING",), on_robot=True), pre.sleep, "default", True),
    SkillSpec("WAKEUP", 0, _symbolic(remove=("SLEEPING",), on_robot=True), pre.wakeup, "default", True),
    SkillSpec("WASH", 1, _clean, pre.held_or_close(None, ""), "default", True, "the object becomes CLEAN"),
    SkillSpec("RINSE", 1, _clean, pre.held_or_close(None, ""), "default", True, "the object becomes CLEAN"),
    SkillSpec("SCRUB", 1, _clean, pre.held_or_close(None, ""), "default", True, "the object becomes CLEAN"),
    SkillSpec("DRINK", 1, _symbolic(), pre.held_or_close("DRINKABLE", "drinkable"), "default", True),
    SkillSpec("EAT", 1, _symbolic(), pre.held_or_close("EATABLE", "edible"), "default", True),
    SkillSpec("READ", 1, _symbolic(turn=False), pre.needs("READABLE", "readable", held=True), "default", True),
    SkillSpec("TYPE", 1, _symbolic(), pre.held_or_close(None, ""), "default", True),
    SkillSpec("WATCH", 1, _symbolic(), pre.needs("LOOKABLE", "something to watch"), "default", True),
    SkillSpec("SQUEEZE", 1, _symbolic(turn=False), pre.held_or_close(None, ""), "default", True),
    SkillSpec("CUT", 1, _symbolic(), pre.needs("CUTTABLE", "cuttable"), "default", True),
    SkillSpec("PLUGIN", 1, _symbolic(("PLUGGED_IN",), ("PLUGGED_OUT",)), pre.needs("HAS_PLUG", "pluggable"), "default", True),
    SkillSpec("PLUGOUT", 1, _symbolic(("PLUGGED_OUT",), ("PLUGGED_IN",)), pre.needs("HAS_PLUG", "pluggable"), "default", True),
    SkillSpec("POUR", 2, _symbolic(), pre.pour, "default", True),
    SkillSpec("GREET", 1, _symbolic(), pre.greet, "default", True),
    SkillSpec("PUTON", 1, _symbolic(("WORN",)), pre.clothes(True), "default", True),
    SkillSpec("PUTOFF", 1, _symbolic(remove=("WORN",)), pre.clothes(False), "default", True),
]
SKILLS: dict[str, SkillSpec] = {s.verb: s for s in _SPECS}
PHYSICAL_VERBS = tuple(v for v, s in SKILLS.items() if not s.symbolic)
SYMBOLIC_VERBS = tuple(v for v, s in SKILLS.items() if s.symbolic)
