"""The hand-built kitchen most tests share: one room with a representative piece of everything,
its canonical skill set-ups (one per registered verb, with the check of what it must do), a task
in it with its expert plan, and a planner that returns given plans in turn."""

import math

import numpy as np

from embodied.scene.draft import FACING, SceneDraft
from embodied.scene.spec import SceneKind
from embodied.state.declared import declared_state
from embodied.state.goals import GoalCondition
from embodied.tasks.pddl import expert_plan
from embodied.tasks.spec import SceneRef, TaskSpec
from planner.base import PlannerInput
from skills.actions import Action
from skills.postconditions import FACING_TOLERANCE, POINTING_TOLERANCE, SHOVE_MIN, MotionLog, base_xy, heading_error


def kitchen():
    """One 6 x 5 m room with a representative piece of everything."""
    d = SceneDraft("skills_kitchen", rooms=[("kitchen", 6.0, 5.0)])
    ids = {"room": d.room_id(0)}
    ids["table"] = d.add_fixture("kitchentable", 3.0, 2.6)
    ids["counter"] = d.add_fixture("kitchencounter", 1.2, 0.36, FACING["+y"])
    ids["microwave"] = d.add_fixture("microwave", 1.0, 0.32, FACING["+y"], mounted_on=ids["counter"], states={"CLOSED", "OFF"})
    ids["fridge"] = d.add_fixture("fridge", 2.6, 0.41, FACING["+y"], states={"CLOSED"})
    ids["cabinet"] = d.add_fixture("kitchencabinet", 4.0, 0.34, FACING["+y"], states={"OPEN"})
    ids["nightstand"] = d.add_fixture("nightstand", 5.3, 0.27, FACING["+y"], states={"CLOSED"})
    ids["sofa"] = d.add_fixture("sofa", 3.0, 4.5, FACING["-y"])
    ids["tvstand"] = d.add_fixture("tvstand", 5.55, 2.6, FACING["-x"])
    ids["tv"] = d.add_fixture("tv", 5.55, 2.6, FACING["-x"], mounted_on=ids["tvstand"], states={"OFF"})
    ids["cup"] = d.add_prop("cup", on=ids["table"], at=(-0.2, -0.25))
    ids["apple"] = d.add_prop("apple", on=ids["table"], at=(0.25, -0.25))
    ids["book"] = d.add_prop("book", on=ids["table"], at=(0.0, -0.18))
    ids["milk"] = d.add_prop("milk", inside=ids["fridge"], region="interior1")
    ids["towel"] = d.add_prop("towel", on=ids["counter"], at=(0.35, 0.1))
    d.place_robot(3.0, 1.4, math.pi / 2)
    return d.finish(), ids


SPEC, IDS = kitchen()


ROBOT = 1


class Watch:
    """What a check may look at besides the world after the action: the object watched through it,
    and the facts and base pose from just before it."""

    def __init__(self, world, motion: MotionLog | None):
        self.motion, self.facts, self.base = motion, world.state().facts(), base_xy(world)


# verb -> (setup actions, action, check(world, watch) -> bool)
def has_state(world, node, state):
    return state in world.state().states_of(node)


def faces_and_changes_nothing(world, watch) -> bool:
    """Symbolic verbs without an effect: the robot turned to the object, and no fact changed."""
    return heading_error(world, watch.motion.node) <= FACING_TOLERANCE and world.state().facts() == watch.facts


def still_and_changes_nothing(world, watch) -> bool:
    """Symbolic verbs on the held object: the base did not move, and no fact changed."""
    return float(np.linalg.norm(base_xy(world) - watch.base)) < 0.01 and world.state().facts() == watch.facts


CANONICAL = {
    "WALK": ([], Action("WALK", (IDS["fridge"],)), lambda w, o: w.state().has(ROBOT, "CLOSE", IDS["fridge"])),
    "RUN": ([], Action("RUN", (IDS["sofa"],)), lambda w, o: w.state().has(ROBOT, "CLOSE", IDS["sofa"])),
    "FIND": ([], Action("FIND", (IDS["towel"],)), lambda w, o: w.state().has(ROBOT, "CLOSE", IDS["towel"])),
    "TURNTO": ([], Action("TURNTO", (IDS["tv"],)), lambda w, o: heading_error(w, IDS["tv"]) <= FACING_TOLERANCE),
    "LOOKAT": ([], Action("LOOKAT", (IDS["fridge"],)), lambda w, o: heading_error(w, IDS["fridge"]) <= FACING_TOLERANCE),
    "POINTAT": ([], Action("POINTAT", (IDS["cup"],)), lambda w, o: o.motion.min_pointing_error <= POINTING_TOLERANCE),
    "GRAB": ([], Action("GRAB", (IDS["cup"],)), lambda w, o: w.state().held() == [IDS["cup"]]),
    "PUTBACK": (
        [Action("GRAB", (IDS["cup"],)), Action("WALK", (IDS["counter"],))],
        Action("PUTBACK", (IDS["cup"], IDS["counter"])),
        lambda w, o: w.state().has(IDS["cup"], "ON", IDS["counter"]),
    ),
    "PUTIN": (
        [Action("GRAB", (IDS["apple"],)), Action("WALK", (IDS["cabinet"],))],
        Action("PUTIN", (IDS["apple"], IDS["cabinet"])),
        lambda w, o: w.state().has(IDS["apple"], "INSIDE", IDS["cabinet"]),
    ),
    "PUTOBJBACK": (
        [Action("GRAB", (IDS["cup"],))],
        Action("PUTOBJBACK", (IDS["cup"],)),
        lambda w, o: w.state().has(IDS["cup"], "ON", IDS["table"]),
    ),
    "DROP": ([Action("GRAB", (IDS["cup"],))], Action("DROP", (IDS["cup"],)), lambda w, o: not w.state().held()),
    "RELEASE": ([Action("GRAB", (IDS["apple"],))], Action("RELEASE", (IDS["apple"],)), lambda w, o: not w.state().held()),
    "OPEN": ([Action("WALK", (IDS["fridge"],))], Action("OPEN", (IDS["fridge"],)), lambda w, o: has_state(w, IDS["fridge"], "OPEN")),
    "CLOSE": ([Action("WALK", (IDS["cabinet"],))], Action("CLOSE", (IDS["cabinet"],)), lambda w, o: has_state(w, IDS["cabinet"], "CLOSED")),
    "SWITCHON": ([Action("WALK", (IDS["tv"],))], Action("SWITCHON", (IDS["tv"],)), lambda w, o: has_state(w, IDS["tv"], "ON")),
    "SWITCHOFF": (
        [Action("WALK", (IDS["tv"],)), Action("SWITCHON", (IDS["tv"],))],
        Action("SWITCHOFF", (IDS["tv"],)),
        lambda w, o: has_state(w, IDS["tv"], "OFF"),
    ),
    "TOUCH": ([], Action("TOUCH", (IDS["apple"],)), lambda w, o: o.motion.touched),
    "PUSH": ([], Action("PUSH", (IDS["book"],)), lambda w, o: o.motion.radial_shift() >= SHOVE_MIN),
    "PULL": ([], Action("PULL", (IDS["book"],)), lambda w, o: o.motion.radial_shift() <= -SHOVE_MIN),
    "WIPE": ([Action("GRAB", (IDS["cup"],))], Action("WIPE", (IDS["table"],)), lambda w, o: has_state(w, IDS["table"], "CLEAN")),
    "SIT": ([Action("WALK", (IDS["sofa"],))], Action("SIT", (IDS["sofa"],)), lambda w, o: has_state(w, ROBOT, "SITTING")),
    "LIE": ([Action("WALK", (IDS["sofa"],))], Action("LIE", (IDS["sofa"],)), lambda w, o: has_state(w, ROBOT, "LYING")),
    "STANDUP": (
        [Action("WALK", (IDS["sofa"],)), Action("SIT", (IDS["sofa"],))],
        Action("STANDUP", ()),
        lambda w, o: not has_state(w, ROBOT, "SITTING"),
    ),
    "SLEEP": (
        [Action("WALK", (IDS["sofa"],)), Action("LIE", (IDS["sofa"],))],
        Action("SLEEP", ()),
        lambda w, o: has_state(w, ROBOT, "SLEEPING"),
    ),
    "WAKEUP": (
        [Action("WALK", (IDS["sofa"],)), Action("LIE", (IDS["sofa"],)), Action("SLEEP", ())],
        Action("WAKEUP", ()),
        lambda w, o: not has_state(w, ROBOT, "SLEEPING"),
    ),
    "WASH": ([Action("GRAB", (IDS["cup"],))], Action("WASH", (IDS["cup"],)), lambda w, o: has_state(w, IDS["cup"], "CLEAN")),
    "RINSE": ([Action("GRAB", (IDS["cup"],))], Action("RINSE", (IDS["cup"],)), lambda w, o: has_state(w, IDS["cup"], "CLEAN")),
    "SCRUB": ([], Action("SCRUB", (IDS["cup"],)), lambda w, o: has_state(w, IDS["cup"], "CLEAN")),
    "DRINK": (
        [Action("WALK", (IDS["fridge"],)), Action("OPEN", (IDS["fridge"],))],
        Action("DRINK", (IDS["milk"],)),
        faces_and_changes_nothing,
    ),
    "EAT": ([], Action("EAT", (IDS["apple"],)), faces_and_changes_nothing),
    "READ": ([Action("GRAB", (IDS["book"],))], Action("READ", (IDS["book"],)), still_and_changes_nothing),
    "TYPE": ([], Action("TYPE", (IDS["table"],)), faces_and_changes_nothing),
    "WATCH": ([Action("WALK", (IDS["tv"],))], Action("WATCH", (IDS["tv"],)), faces_and_changes_nothing),
    "SQUEEZE": ([Action("GRAB", (IDS["apple"],))], Action("SQUEEZE", (IDS["apple"],)), still_and_changes_nothing),
    "CUT": None,  # nothing in the catalog is CUTTABLE: see test_symbolic_verb_preconditions
    "PLUGIN": ([Action("WALK", (IDS["tv"],))], Action("PLUGIN", (IDS["tv"],)), lambda w, o: has_state(w, IDS["tv"], "PLUGGED_IN")),
    "PLUGOUT": ([Action("WALK", (IDS["tv"],))], Action("PLUGOUT", (IDS["tv"],)), lambda w, o: has_state(w, IDS["tv"], "PLUGGED_OUT")),
    "POUR": ([Action("GRAB", (IDS["cup"],))], Action("POUR", (IDS["cup"], IDS["fridge"])), faces_and_changes_nothing),
    "GREET": None,  # no people in the scenes: see test_symbolic_verb_preconditions
    "PUTON": None,  # no clothes in the catalog
    "PUTOFF": None,
}


# Verbs whose canonical check reads physics (a heading, a pointing, a contact, a shove) rather than
# the symbolic state: in symbols these change no fact, and that is what the symbolic executor is held to.
MOTION_CHECKED = frozenset({"TURNTO", "LOOKAT", "POINTAT", "TOUCH", "PUSH", "PULL", "DRINK", "EAT", "READ", "TYPE", "WATCH", "SQUEEZE",
                            "POUR"})  # fmt: skip


def kitchen_task() -> TaskSpec:
    goal = (GoalCondition("INSIDE", IDS["apple"], IDS["cabinet"]),)
    state = declared_state(SPEC)
    names = {n: s.class_name for n, s in state.nodes.items()}
    plan = tuple(a.script(names) for a in expert_plan(state, goal))
    scene = SceneRef(SceneKind.MANUAL, 0, SPEC.name)
    return TaskSpec("apple_to_cabinet", "Put the apple away", "Put the apple in the kitchen cabinet.", "manual", scene, goal,
                    expert_plan=plan, split="test")  # fmt: skip


class ScriptedPlanner:
    """Returns the given plans in turn, recording what it was shown."""

    name = "scripted"

    def __init__(self, *plans):
        self.plans, self.inputs = list(plans), []

    def plan(self, inp: PlannerInput) -> list[str]:
        self.inputs.append(inp)
        return self.plans[min(len(self.inputs) - 1, len(self.plans) - 1)]
