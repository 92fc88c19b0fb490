"""The script vocabulary as data: every verb's arity, preconditions, time budget and symbolic effect.

This module imports no physics, so the parser, the symbolic executor and planners can use it
without MuJoCo. `skills.registry` pairs each verb with the skill that executes it physically.

Physical verbs move the robot under physics. Verbs a robot cannot really do (SIT, EAT, ...) are
`symbolic`: the robot faces the object physically, then `effect` is applied to the world's
attributes; their results carry `symbolic=True` so reports can tell the two apart.
"""

from __future__ import annotations

from dataclasses import dataclass

from embodied.scene.spec import Relation
from skills import preconditions as pre


@dataclass(frozen=True)
class StateEffect:
    """A non-physical state change: states added to / removed from the object (or the robot).

    The physical executor applies it to the world's attributes after the skill's motion; the
    symbolic executor applies the same object to the symbolic state, so both agree by design.
    """

    add: tuple[str, ...] = ()
    remove: tuple[str, ...] = ()
    on_robot: bool = False

    def target(self, robot: int, args: tuple[int, ...]) -> int:
        return robot if self.on_robot or not args else args[0]


@dataclass(frozen=True)
class VerbSpec:
    verb: str
    arity: int
    precondition: pre.Check
    budget: str  # key into SkillConfig.budgets
    symbolic: bool = False
    doc: str = ""
    effect: StateEffect | None = None  # applied after the physical part succeeds
    turn: bool = True  # symbolic verbs: face the object first


CLEANS = StateEffect(("CLEAN",), ("DIRTY",))


def _sym(verb: str, check: pre.Check, effect: StateEffect | None = None, turn: bool = True, doc: str = "", arity: int = 1) -> VerbSpec:
    return VerbSpec(verb, arity, check, "default", True, doc, effect, turn)


_ROBOT = dict(on_robot=True)
VERBS: dict[str, VerbSpec] = {v.verb: v for v in [
    VerbSpec("WALK", 1, pre.anything, "navigate", doc="drive to a room, or next to an object"),
    VerbSpec("RUN", 1, pre.anything, "navigate", doc="WALK at a higher speed"),
    VerbSpec("FIND", 1, pre.anything, "navigate", doc="drive next to an object"),
    VerbSpec("TURNTO", 1, pre.anything, "default", doc="turn the base to face an object"),
    VerbSpec("LOOKAT", 1, pre.anything, "default", doc="turn the head camera (base) to face an object"),
    VerbSpec("POINTAT", 1, pre.anything, "default", doc="point the arm at an object"),
    VerbSpec("GRAB", 1, pre.grab, "grab", doc="grasp and lift a prop"),
    VerbSpec("PUTBACK", 2, pre.put(Relation.ON), "place", doc="place the held prop on a surface"),
    VerbSpec("PUTIN", 2, pre.put(Relation.INSIDE), "place", doc="place the held prop inside a container"),
    VerbSpec("PUTOBJBACK", 1, pre.putobjback, "place", doc="put the held prop back where it was taken from"),
    VerbSpec("DROP", 1, pre.drop, "default", doc="open the hand and let the prop fall"),
    VerbSpec("RELEASE", 1, pre.drop, "default", doc="same as DROP"),
    VerbSpec("OPEN", 1, pre.open_, "articulate", doc="pull a door or drawer open by its handle"),
    VerbSpec("CLOSE", 1, pre.close_, "articulate", doc="move a door or drawer shut by its handle"),
    VerbSpec("SWITCHON", 1, pre.switch(True), "switch", doc="press the rocker switch on"),
    VerbSpec("SWITCHOFF", 1, pre.switch(False), "switch", doc="press the rocker switch off"),
    VerbSpec("TOUCH", 1, pre.free_and_close, "default", doc="touch an object with the fingertips"),
    VerbSpec("PUSH", 1, pre.free_and_close, "default", doc="push an object 8 cm away"),
    VerbSpec("PULL", 1, pre.free_and_close, "default", doc="pull an object 8 cm closer"),
    VerbSpec("WIPE", 1, pre.wipe, "place", doc="rub the held object across a surface; it becomes CLEAN", effect=CLEANS),
    # Verbs a robot cannot really do: face the object physically, then apply the symbolic effect.
    _sym("SIT", pre.sit, StateEffect(("SITTING",), **_ROBOT)),
    _sym("LIE", pre.lie, StateEffect(("LYING",), **_ROBOT)),
    _sym("STANDUP", pre.standup, StateEffect(remove=("SITTING", "LYING"), **_ROBOT), arity=0),
    _sym("SLEEP", pre.sleep, StateEffect(("SLEEPING",), **_ROBOT), arity=0),
    _sym("WAKEUP", pre.wakeup, StateEffect(remove=("SLEEPING",), **_ROBOT), arity=0),
    _sym("WASH", pre.held_or_close(None, ""), CLEANS, doc="the object becomes CLEAN"),
    _sym("RINSE", pre.held_or_close(None, ""), CLEANS, doc="the object becomes CLEAN"),
    _sym("SCRUB", pre.held_or_close(None, ""), CLEANS, doc="the object becomes CLEAN"),
    _sym("DRINK", pre.held_or_close("DRINKABLE", "drinkable")),
    _sym("EAT", pre.held_or_close("EATABLE", "edible")),
    _sym("READ", pre.needs("READABLE", "readable", held=True), turn=False),
    _sym("TYPE", pre.held_or_close(None, "")),
    _sym("WATCH", pre.needs("LOOKABLE", "something to watch")),
    _sym("SQUEEZE", pre.held_or_close(None, ""), turn=False),
    _sym("CUT", pre.needs("CUTTABLE", "cuttable")),
    _sym("PLUGIN", pre.needs("HAS_PLUG", "pluggable"), StateEffect(("PLUGGED_IN",), ("PLUGGED_OUT",))),
    _sym("PLUGOUT", pre.needs("HAS_PLUG", "pluggable"), StateEffect(("PLUGGED_OUT",), ("PLUGGED_IN",))),
    _sym("POUR", pre.pour, arity=2),
    _sym("GREET", pre.greet),
    _sym("PUTON", pre.clothes(True), StateEffect(("WORN",))),
    _sym("PUTOFF", pre.clothes(False), StateEffect(remove=("WORN",))),
]}  # fmt: skip
PHYSICAL_VERBS = tuple(v for v, s in VERBS.items() if not s.symbolic)
SYMBOLIC_VERBS = tuple(v for v, s in VERBS.items() if s.symbolic)
