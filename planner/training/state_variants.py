"""More training tasks from the same house and words: the start states of the task's objects flipped.

Half the supervised planner's failures were plans that ignore a state the scene lists: opening a
fridge that is already open, switching off a lamp that is already off, grabbing from a closed
cabinet without opening it. In the generated tasks those states are whatever the house drew, so a
model sees few pairs that differ in one state and nothing else. A state variant is such a pair:
the same house, title and description, with the OPEN/CLOSED and ON/OFF states of the objects the
task involves (`pddl.relevant_objects`: goal objects, tools and their hosts; room doors and the
states the template itself sets left as they are) drawn afresh, and the expert plan the classical
planner gives for that start. Variants whose goal already holds, or that have no plan, are dropped.
They are training data only, drawn from training houses and templates, never from a held-out split.
"""

from __future__ import annotations

import zlib
from dataclasses import replace

import numpy as np

from embodied.state.declared import declared_state
from embodied.tasks.pddl import NoPlanError, expert_plan, relevant_objects
from embodied.tasks.spec import OPPOSITE, StateEdit, TaskSpec, apply_edits
from planner.training.examples import house

FLIPPABLE = ("OPEN", "CLOSED", "ON", "OFF")  # states a plan acts on (CLEAN / DIRTY only WIPE changes, rarely)
FLIP_P = 0.5  # chance that each flippable state of a task's object is flipped in a variant
_SUFFIX = "-v"  # a variant's id: its task's id, this, and the draw


def is_variant(task_id: str) -> bool:
    return _SUFFIX in task_id  # task ids are template-s<seed>-<k>; template names have no hyphen


def state_variants(task: TaskSpec, count: int, seed: int = 0) -> list[TaskSpec]:
    """Up to `count` variants of `task` (fewer when a draw repeats the task, meets its goal or has no plan)."""
    scene = apply_edits(house(task.scene), task.initial_edits)
    start = declared_state(scene)
    tools = tuple(task.metadata.get("tools", ()))
    set_by_task = {e.node for e in task.initial_edits if isinstance(e, StateEdit)}  # the template's own set-up stays as it is
    objects = [n for n in relevant_objects(start, task.goal, tools) if start.nodes[n].kind != "door" and n not in set_by_task]
    flippable = [(n, s) for n in objects for s in sorted(start.states_of(n)) if s in FLIPPABLE]
    if not flippable:
        return []
    rng = np.random.default_rng([seed, zlib.crc32(task.id.encode())])
    names = {n: s.class_name for n, s in start.nodes.items()}
    out: list[TaskSpec] = []
    seen = {frozenset()}
    for k in range(count):
        flips = frozenset((n, OPPOSITE[s]) for n, s in flippable if rng.random() < FLIP_P)
        if flips in seen:
            continue
        seen.add(flips)
        edits = tuple(StateEdit(n, s) for n, s in sorted(flips))
        state = declared_state(apply_edits(scene, edits))
        if all(g.holds(state) for g in task.goal):
            continue
        try:
            plan = expert_plan(state, task.goal, tools)
        except NoPlanError:
            continue
        out.append(replace(task, id=f"{task.id}{_SUFFIX}{k}", initial_edits=task.initial_edits + edits,
                           expert_plan=tuple(a.script(names) for a in plan)))  # fmt: skip
    return out
