"""One order for the objects an expert plan moves: ascending id, as the model reads ids.

The PDDL expert moves the objects of a task in whatever order its search found: "Shelve the
book (313) and the book (311)" may take either book first, and about a quarter of the training
plans take the higher id first. A model shown both orders learns neither: it writes the first book
twice and never the second (0 of 29 shelving tasks in the houses it was trained on). `in_id_order`
rewrites a plan that moves its objects one at a time so that it moves them in ascending id (in the
ids the model reads, so under the class schemes: the objects the words name first, in the order
named, then by rank), and keeps the expert's plan wherever the reordered one would not reach the
goal (a container opened in the first block only, say). The rule is one the model can follow at
inference: after moving (71), move the next id of what is left.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from embodied.script.actions import parse_action
from embodied.script.parser import ParseIssue
from planner.lm.roles import Role
from planner.training.examples import Augment, Example

PUT_VERBS = ("PUTIN", "PUTBACK")


@dataclass(frozen=True)
class Block:
    """The lines that move one object: from the walk that leads to it to the line that puts it down."""

    start: int  # index of the first line (inclusive)
    end: int  # index of the put line (inclusive)
    object_id: int


def blocks(plan: tuple[str, ...]) -> list[Block] | None:
    """The plan's object blocks, back to back, or None where the plan does not move its objects one
    at a time (a second grab before the first put, a grab never put down, a line that does not parse)."""
    actions = [parse_action(line) for line in plan]
    if any(isinstance(a, ParseIssue) for a in actions):
        return None
    out: list[Block] = []
    held: tuple[int, int] | None = None  # (object, index of its grab)
    for i, a in enumerate(actions):
        if a.verb == "GRAB":
            if held is not None:
                return None
            held = (a.args[0], i)
        elif a.verb in PUT_VERBS:
            if held is None or a.args[0] != held[0]:
                return None
            grab = held[1]
            walked = grab > 0 and actions[grab - 1].verb == "WALK"
            start = out[-1].end + 1 if out else grab - walked  # the first block starts at the walk to its object
            out.append(Block(start, i, held[0]))
            held = None
    return None if held is not None else out


def in_id_order(example: Example) -> Example:
    """`example` with its target's object blocks in ascending id, where that still reaches the goal."""
    if example.role is not Role.PLANNER or not example.goal:
        return example
    plan = example.target
    found = blocks(plan)
    if not found or len(found) < 2:
        return example
    ordered = sorted(found, key=lambda b: b.object_id)
    if ordered == found:
        return example
    head, tail = plan[: found[0].start], plan[found[-1].end + 1 :]
    new = head + tuple(line for b in ordered for line in plan[b.start : b.end + 1]) + tail
    return example if example.outcome(new).sentence is not None else replace(example, target=new)


@dataclass(frozen=True)
class OrderedTargets:
    """A batcher's augment: the target in id order (`in_id_order`), then `then` (e.g. `DraftMix`,
    whose drafts are then corruptions of the ordered plan)."""

    then: Augment | None = None

    def __call__(self, example: Example, rng: np.random.Generator) -> Example:
        example = in_id_order(example)
        return example if self.then is None else self.then(example, rng)
