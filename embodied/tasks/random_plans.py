"""Seeded plans drawn from the steps a symbolic state allows, so a world model learns the rules, not the templates.

Every expert plan of a template takes its steps in that template's order (a CLOSE only ever follows
a PUTIN, a SWITCHON only a WALK to a device that is off), so a model trained on expert plans and
their corruptions learns which sequences are usual rather than which steps may run, and on a
template it never saw it rejects steps that are fine. These plans break that link; the symbolic
executor labels them like any other plan:

- `with_inserted_steps`: an expert plan with a few steps inserted, each one that may run where it
  stands (a walk elsewhere, a door opened, a device switched); a later step may then fail (after a
  walk elsewhere the robot is no longer close), or the plan still reaches its goal;
- `random_plan`: steps drawn one at a time from those that may run in the state so far, ending,
  for a share of plans, with one that may not (opening what is open, putting down what is not held).

Steps use the verbs expert plans are written in (`pddl.EXPERT_VERBS`) on the objects the robot is
close to or holds, or walk to any object; the verb is drawn first, so that walks (always possible)
and the few verbs that apply do not crowd each other out.
"""

from __future__ import annotations

import numpy as np

from embodied.execution.symbolic import SymbolicExecutor
from embodied.scene.spec import Relation
from embodied.state.symbolic import SymbolicState
from embodied.tasks.corrupt import expert_action
from embodied.tasks.pddl import EXPERT_VERBS
from skills.actions import Action
from skills.verbs import VERBS

WALK_SHARE = 0.35  # chance that a drawn step is a walk (when other verbs apply too)
FAILING_SHARE = 0.5  # share of random plans that end with a step that may not run
FAR_OBJECTS = 4  # objects away from the robot offered to a failing step (grabbing what is out of reach)
LENGTHS = (2, 12)  # a random plan's number of steps, drawn uniformly in [low, high]


def _may_run(state: SymbolicState, action: Action) -> bool:
    return VERBS[action.verb].precondition(state, action.args) is None


def step_candidates(state: SymbolicState, rng: np.random.Generator) -> list[Action]:
    """Actions with the expert plans' verbs on what the robot is close to or holds (and on a few
    objects it is not close to), and a walk to every object or room."""
    nodes = state.nodes
    targets = sorted(n for n, s in nodes.items() if n != state.robot_id and s.kind != "floor")
    held = state.held()
    near = sorted(set(state.targets(state.robot_id, Relation.CLOSE)) | set(held))
    away = [n for n in targets if n not in near and nodes[n].kind != "room"]
    reach = near + [int(n) for n in rng.choice(away, size=min(FAR_OBJECTS, len(away)), replace=False)]
    movable = held or [n for n in near if "GRABBABLE" in nodes[n].properties][:1]
    out = [Action("WALK", (n,)) for n in targets]
    for verb in sorted(EXPERT_VERBS - {"WALK"}):
        if VERBS[verb].arity == 1:
            out += [Action(verb, (n,)) for n in reach]
        else:
            out += [Action(verb, (o, n)) for o in movable for n in reach if n != o]
    return out


def draw_step(candidates: list[Action], runs: bool, state: SymbolicState, rng: np.random.Generator) -> Action | None:
    """One candidate that may run (`runs`) or may not, its verb drawn first; None when there is none."""
    pool = [a for a in candidates if _may_run(state, a) == runs]
    verbs = sorted({a.verb for a in pool})
    if not verbs:
        return None
    others = [v for v in verbs if v != "WALK"]
    if "WALK" in verbs and (not others or rng.random() < WALK_SHARE):
        verb = "WALK"
    else:
        verb = others[int(rng.integers(len(others)))]
    options = [a for a in pool if a.verb == verb]
    return options[int(rng.integers(len(options)))]


def random_plan(state: SymbolicState, rng: np.random.Generator) -> tuple[str, ...]:
    """A plan of `LENGTHS` steps that may each run in turn from `state`; for `FAILING_SHARE` of
    plans the last one may not. Shorter when no step of the kind wanted applies."""
    length = int(rng.integers(LENGTHS[0], LENGTHS[1] + 1))
    failing = rng.random() < FAILING_SHARE
    executor, lines = SymbolicExecutor(state), []
    for i in range(length):
        last = failing and i == length - 1
        action = draw_step(step_candidates(executor.state, rng), not last, executor.state, rng)
        if action is None:
            break
        lines.append(action.script(executor.class_names()))
        if not executor.execute(action).success:
            break
    return tuple(lines)


def with_inserted_steps(plan: tuple[str, ...], state: SymbolicState, rng: np.random.Generator, count: int = 2) -> tuple[str, ...]:
    """`plan` with `count` steps inserted at drawn places, each one that may run where it stands
    (once a step of the plan fails, the rest is kept as it is)."""
    places = sorted(int(p) for p in rng.integers(0, len(plan) + 1, size=count))
    executor, out, running = SymbolicExecutor(state), [], True
    for i in range(len(plan) + 1):
        while running and places and places[0] == i:
            places.pop(0)
            action = draw_step(step_candidates(executor.state, rng), True, executor.state, rng)
            if action is not None:
                out.append(action.script(executor.class_names()))
                running = executor.execute(action).success
        if i < len(plan):
            out.append(plan[i])
            running = running and executor.execute(expert_action(plan[i])).success
    return tuple(out)
