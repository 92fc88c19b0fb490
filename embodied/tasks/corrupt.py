"""Seeded corruptions of an expert plan, to compare where two executors first fail.

- `DROP_STEP`: one step left out;
- `SWAP_STEPS`: two steps (any two, not only neighbours) exchanged;
- `REPLACE_OBJECT`: one object of one step replaced by another node of the scene (a room, a floor,
  a door, a fixture or a prop; never the robot), named by its class so the line stays well-formed;
- `REPLACE_SAME_CLASS`: one object replaced by another of its class (the other of two cabinets),
  the error a planner that grounds ids badly makes; `REPLACE_OBJECT` where no step has one;
- `REPEAT_STEP`: one step written twice in a row (opening what is open, grabbing what is held).

`DEFAULT_CORRUPTIONS` are the first three: the committed checkpoints and the benches drew from
them, and drawing from more would change every later draw.
"""

from __future__ import annotations

from enum import StrEnum

import numpy as np

from embodied.script.actions import to_action
from embodied.script.parser import ScriptLine, parse_line
from embodied.state.symbolic import SymbolicState
from skills.actions import Action


class Corruption(StrEnum):
    DROP_STEP = "drop_step"
    SWAP_STEPS = "swap_steps"
    REPLACE_OBJECT = "replace_object"
    REPLACE_SAME_CLASS = "replace_same_class"
    REPEAT_STEP = "repeat_step"

    @classmethod
    def parse(cls, name: str) -> Corruption:
        try:
            return cls(name)
        except ValueError:
            raise ValueError(f"unknown corruption {name!r}; valid: {', '.join(c.value for c in cls)}") from None


DEFAULT_CORRUPTIONS = (Corruption.DROP_STEP, Corruption.SWAP_STEPS, Corruption.REPLACE_OBJECT)


def expert_action(line: str) -> Action:
    """The typed action of a line of an expert plan (a ValueError when it does not parse)."""
    parsed = parse_line(line)
    action = to_action(parsed) if isinstance(parsed, ScriptLine) else parsed
    if not isinstance(action, Action):
        raise ValueError(f"expert plan line {line!r} does not parse: {action.message}")
    return action


def replace_object(plan: tuple[str, ...], state: SymbolicState, rng: np.random.Generator) -> tuple[str, ...]:
    """`plan` with one argument of one step (both drawn from `rng`) replaced by another node."""
    steps = [i for i, line in enumerate(plan) if expert_action(line).args]
    i = steps[int(rng.integers(len(steps)))]
    action = expert_action(plan[i])
    k = int(rng.integers(len(action.args)))
    others = sorted(n for n in state.nodes if n not in (state.robot_id, action.args[k]))
    new = others[int(rng.integers(len(others)))]
    args = action.args[:k] + (new,) + action.args[k + 1 :]
    names = tuple(state.nodes[a].class_name for a in args)
    return plan[:i] + (Action(action.verb, args, names).script(),) + plan[i + 1 :]


def replace_same_class(plan: tuple[str, ...], state: SymbolicState, rng: np.random.Generator) -> tuple[str, ...]:
    """`plan` with one argument of one step replaced by another object of its class (`replace_object` where none has one)."""
    by_class: dict[str, list[int]] = {}
    for n in sorted(state.nodes):
        if n != state.robot_id:
            by_class.setdefault(state.nodes[n].class_name, []).append(n)
    steps = [(i, k, a) for i, line in enumerate(plan) for k, a in enumerate(expert_action(line).args)]
    slots = [(i, k, a) for i, k, a in steps if len(by_class[state.nodes[a].class_name]) > 1]
    if not slots:
        return replace_object(plan, state, rng)
    i, k, old = slots[int(rng.integers(len(slots)))]
    others = [n for n in by_class[state.nodes[old].class_name] if n != old]
    action = expert_action(plan[i])
    args = action.args[:k] + (others[int(rng.integers(len(others)))],) + action.args[k + 1 :]
    return plan[:i] + (Action(action.verb, args, action.names).script(),) + plan[i + 1 :]


def corrupt(plan: tuple[str, ...], kind: Corruption, state: SymbolicState, rng: np.random.Generator) -> tuple[str, ...]:
    """One corrupted copy of `plan` (at least 2 steps) drawn with `rng`; `state` is the plan's
    initial state (its nodes are the replacements)."""
    if len(plan) < 2:
        raise ValueError(f"a plan to corrupt needs at least 2 steps, not {len(plan)}")
    if kind is Corruption.DROP_STEP:
        i = int(rng.integers(len(plan)))
        return plan[:i] + plan[i + 1 :]
    if kind is Corruption.SWAP_STEPS:
        i, j = sorted(int(x) for x in rng.choice(len(plan), size=2, replace=False))
        out = list(plan)
        out[i], out[j] = out[j], out[i]
        return tuple(out)
    if kind is Corruption.REPEAT_STEP:
        i = int(rng.integers(len(plan)))
        return plan[: i + 1] + plan[i:]
    if kind is Corruption.REPLACE_SAME_CLASS:
        return replace_same_class(plan, state, rng)
    return replace_object(plan, state, rng)
