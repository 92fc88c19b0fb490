"""What a plan claims about the robot after each of its steps, read from the plan's text alone.

A step world model judges step k from the scene, steps 1..k-1 and step k itself, so to judge a `[CLOSE]` it has to
work out, over the whole plan so far, what the robot holds and what it last walked to. Trained on
expert plans, whose steps come in each template's order, it learns those orders instead: on a
template it never saw (doors closed one after another) it rejects steps that run. A tracked step
world model (`Role.TRACKED_STEP_WORLD_MODEL`) reads, after each step's verdict, the line this
module writes: where the robot is and what it holds *if every step so far ran*
(`now near <fridge> (30), holding <cup> (3)`), so that each verdict can be judged from the scene, the
last such line and the step itself, whatever the template.

This is bookkeeping over the plan's words, not an executor: no precondition is checked, no scene
read, and it is the same at training and at inference (where the verdicts read are all `ok`).
"""

from __future__ import annotations

from embodied.script.parser import ScriptArg, ScriptLine, parse_line

MOVES = frozenset({"WALK", "RUN", "FIND"})  # verbs after which the robot is next to their object
TAKES = frozenset({"GRAB"})  # verbs after which the robot holds their object
RELEASES = frozenset({"PUTBACK", "PUTIN", "PUTOBJBACK", "DROP", "RELEASE"})  # verbs after which it holds nothing
# Verbs that leave the place and the hand as they were; every verb of `skills.verbs.VERBS` is in one of
# the four sets (a test holds it), so a verb added there has to be placed here too.
KEEPS = frozenset({"CLOSE", "CUT", "DRINK", "EAT", "GREET", "LIE", "LOOKAT", "OPEN", "PLUGIN", "PLUGOUT", "POINTAT", "POUR",
                   "PULL", "PUSH", "PUTOFF", "PUTON", "READ", "RINSE", "SCRUB", "SIT", "SLEEP", "SQUEEZE", "STANDUP",
                   "SWITCHOFF", "SWITCHON", "TOUCH", "TURNTO", "TYPE", "WAKEUP", "WASH", "WATCH", "WIPE"})  # fmt: skip


def claimed_states(plan: list[str] | tuple[str, ...]) -> list[str]:
    """One line per step of `plan`: the robot's place and hand after that step, if it and every
    step before it ran. A line that does not parse changes nothing."""
    near: ScriptArg | None = None
    held: ScriptArg | None = None
    lines = []
    for text in plan:
        step = parse_line(text)
        if isinstance(step, ScriptLine) and step.args:
            if step.verb in MOVES:
                near = step.args[0]
            elif step.verb in TAKES:
                held = step.args[0]
            elif step.verb in RELEASES:
                held = None
        lines.append(state_line(near, held))
    return lines


def state_line(near: ScriptArg | None, held: ScriptArg | None) -> str:
    """`now near <fridge> (30), holding <cup> (3)`; `nowhere yet` before any walk, `hands free`."""
    place = f"near {near}" if near is not None else "nowhere yet"
    hand = f"holding {held}" if held is not None else "hands free"
    return f"now {place}, {hand}"
