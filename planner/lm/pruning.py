"""Known failures as a logits processor: a plan may not begin with a prefix that has already failed.

With `--replan-from reset` every plan runs from the task's start, and the symbolic executor is
deterministic, so a plan whose first k + 1 lines are those of a tried plan that failed at step k
fails there again, the same way. `PrunedGrammar` wraps a grammar (`PlanGrammar`, `LineGrammar`,
or none) and forbids the token that would complete such a prefix (the failing line's newline). A
prefix after which nothing is left to write is dead, and the token that led to it is forbidden in
turn: so a ban passes back over forced tokens (`)`, the only id of a class) to the last choice the
model made, and when every id of a class has failed at one step, that class is forbidden there.
Every other plan stays allowed, the failing line too, after other lines or at another step. Like
the grammar, this is decoding only: the model's weights and prompt are unchanged, and what it
writes instead is its own choice.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import torch


@dataclass(frozen=True)
class Ban:
    """`token` may not follow `prefix` (token ids from the plan's first token)."""

    prefix: tuple[int, ...]
    token: int


@dataclass(frozen=True)
class PrunedState:
    inner: object  # the wrapped grammar's state (None: unconstrained)
    written: tuple[int, ...]  # every token of the plan so far


class PrunedGrammar:
    """A grammar (`PlanGrammar`, `LineGrammar`; None: any token) less the `bans`; the `start` / `allowed` / `advance` of
    `PlanGrammar`."""

    def __init__(self, grammar, bans: Sequence[Ban], vocab_size: int):
        self.grammar, self.vocab_size = grammar, vocab_size
        self.banned: dict[tuple[int, ...], set[int]] = defaultdict(set)
        pending = list(bans)
        while pending:
            ban = pending.pop()
            if ban.token in self.banned[ban.prefix]:
                continue
            self.banned[ban.prefix].add(ban.token)
            if ban.prefix and not bool(self.allowed(self.replay(ban.prefix)).any()):  # a dead prefix: ban the token that led to it
                pending.append(Ban(ban.prefix[:-1], ban.prefix[-1]))

    def replay(self, tokens: Sequence[int]) -> PrunedState:
        """The state after writing `tokens` from the start."""
        state = self.start()
        for t in tokens:
            state = self.advance(state, t)
        return state

    def start(self) -> PrunedState:
        return PrunedState(self.grammar.start() if self.grammar is not None else None, ())

    def allowed(self, state: PrunedState) -> torch.Tensor:
        mask = self.grammar.allowed(state.inner) if self.grammar is not None else torch.ones(self.vocab_size, dtype=torch.bool)
        banned = self.banned.get(state.written)
        if banned:
            mask = mask.clone()
            mask[list(banned)] = False
        return mask

    def advance(self, state: PrunedState, token: int) -> PrunedState:
        inner = self.grammar.advance(state.inner, token) if self.grammar is not None else None
        return PrunedState(inner, (*state.written, token))


def plan_tokens(encode: Callable[[str], list[int]], lines: Sequence[str]) -> list[int]:
    """The tokens of `lines` as their text encodes, each line ended by a newline: what an unconstrained model writes."""
    return encode("".join(f"{line}\n" for line in lines)) if lines else []


def failed_prefix_ban(grammar, encode: Callable[[str], list[int]], plan: Sequence[str], step: int) -> Ban | None:
    """The ban that keeps a plan from repeating `plan`'s first `step` + 1 lines (it failed at `step`):
    the failing line's last token after everything before it, spelled as the grammar lets the model
    write them (`spell`; without a grammar, as their text encodes). None where the grammar would not
    let the model write those lines (another scene)."""
    spell = grammar.spell if grammar is not None else (lambda lines: plan_tokens(encode, lines))
    before, through = spell(plan[:step]), spell(plan[: step + 1])
    if before is None or through is None or through[: len(before)] != before or len(through) == len(before):
        return None
    if grammar is not None:
        state = grammar.start()
        for token in through:
            if not bool(grammar.allowed(state)[token]):
                return None
            state = grammar.advance(state, token)
    return Ban(tuple(through[:-1]), through[-1])


def failed_prefix_bans(grammar, encode: Callable[[str], list[int]], plans: Sequence[Sequence[str]],
                       failed_steps: Sequence[int | None]) -> list[Ban]:  # fmt: skip
    """One ban for each plan that failed at a step (`failed_steps[i]`, None: it did not, or only a world model said so)."""
    bans = (failed_prefix_ban(grammar, encode, plan, step)
            for plan, step in zip(plans, failed_steps, strict=False) if step is not None and 0 <= step < len(plan))  # fmt: skip
    return [b for b in bans if b is not None]
