"""Draft examples for the supervised stage: the expert plan, or a corruption of it, as the draft.

The paper starts its rounds from a pretrained language model, which can already copy and edit a
draft it is shown. A model trained from scratch on `Null` drafts alone cannot: shown its own plan
as the draft, it answers with something else (often an empty plan), so the inner loop alternates
and never reaches a fixed point for the rounds to learn from. `DraftMix` gives a share of the
supervised examples a draft, drawn afresh each epoch:

- `IDENTITY`: the expert plan itself -> the expert plan, so the expert plan is a fixed point;
- `REPAIR`: a corruption of it that fails (`embodied.tasks.corrupt`: a step dropped, two swapped,
  an object replaced) -> the expert plan, without feedback (what the inner loop sees);
- `REPAIR_WITH_FEEDBACK`: the same corruption and the symbolic executor's sentence for it -> the
  expert plan (what the outer loop sees after an execution).

Nothing here reads more than a training example already holds: the expert plan is its target.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from enum import StrEnum

import numpy as np

from embodied.state.symbolic import SymbolicState
from embodied.tasks.corrupt import DEFAULT_CORRUPTIONS, Corruption, corrupt
from planner.lm.roles import Role
from planner.training.examples import Example


class DraftKind(StrEnum):
    IDENTITY = "identity"
    REPAIR = "repair"
    REPAIR_WITH_FEEDBACK = "repair_with_feedback"


@dataclass(frozen=True)
class DraftMix:
    """With probability `share`, an example gets a draft of one of `kinds` (drawn uniformly)."""

    share: float = 0.5
    kinds: tuple[DraftKind, ...] = (DraftKind.IDENTITY, DraftKind.REPAIR, DraftKind.REPAIR_WITH_FEEDBACK)
    corruptions: tuple[Corruption, ...] = DEFAULT_CORRUPTIONS  # how a repair draft is broken (drawn uniformly)

    def __post_init__(self):
        if not 0.0 <= self.share <= 1.0:
            raise ValueError(f"DraftMix.share must be in [0, 1], not {self.share}")
        if self.share > 0 and not self.kinds:
            raise ValueError(f"DraftMix.kinds is empty; valid kinds: {', '.join(k.value for k in DraftKind)}")
        if self.share > 0 and not self.corruptions:
            raise ValueError(f"DraftMix.corruptions is empty; valid: {', '.join(c.value for c in Corruption)}")

    def __call__(self, example: Example, rng: np.random.Generator) -> Example:
        """`example` as drawn for one epoch: unchanged, or with a draft (and maybe feedback)."""
        if example.role is not Role.PLANNER or example.draft is not None or rng.random() >= self.share:
            return example
        kind = DraftKind(self.kinds[int(rng.integers(len(self.kinds)))])
        return with_draft(example, kind, rng, self.corruptions)


def with_draft(example: Example, kind: DraftKind, rng: np.random.Generator,
               corruptions: tuple[Corruption, ...] = DEFAULT_CORRUPTIONS) -> Example:  # fmt: skip
    """`example` (a Null-draft planner example) given a draft of `kind`; its target is unchanged.
    A plan too short to corrupt, or a corruption that still reaches the goal (two independent steps
    swapped), becomes an identity draft: a draft that works is to be kept, not rewritten."""
    plan = example.target
    if kind is DraftKind.IDENTITY or len(plan) < 2:
        return replace(example, draft=plan)
    corruption = corruptions[int(rng.integers(len(corruptions)))]
    draft = corrupt(plan, corruption, SymbolicState.from_graph(example.graph), rng)
    sentence = example.outcome(draft).sentence
    if sentence is None:
        return replace(example, draft=plan)
    if kind is DraftKind.REPAIR:
        return replace(example, draft=draft)
    return replace(example, draft=draft, feedback=(*example.feedback, sentence))
