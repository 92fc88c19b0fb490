"""Known failures as a logits processor: a plan may not begin with a prefix that has already failed.

With `--replan-from reset` every plan runs from the task's start, and the symbolic executor is
deterministic, so a plan whose first k + 1 lines are those of a tried plan that failed at step k
fails there again, the same way (in physics it almost always does; a step that failed by bad luck
is then forbidden too). `PrunedGrammar` wraps the plan grammar (`PlanGrammar`, `LineGrammar`) and
forbids the token that would complete such a prefix (the failing line's newline). A prefix after
which nothing is left to write is dead, and the token that led to it is forbidden in turn: so a
ban passes back over forced tokens (`)`, the only id of a class) to the last choice the model
made, and when every id of a class has failed at one step, that class is forbidden there. A line
start always allows `END`, so no ban reaches back past the failing line. Every other plan stays
allowed, the failing line too, after other lines or at another step. Like the grammar, this is
decoding only: the model's weights and prompt are unchanged, and what it writes instead is its
own choice. Without the grammar a model could end the failing line another way, so pruning needs
constrained decoding (`PlannerOptions`).
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import torch


class SpelledGrammar(Protocol):
    """What pruning needs of a grammar: its state machine, and how it lets the model write lines."""

    def start(self) -> object: ...
    def allowed(self, state) -> torch.Tensor: ...
    def advance(self, state, token: int) -> object: ...
    def spell(self, lines: Sequence[str]) -> list[int] | None: ...


@dataclass(frozen=True)
class Ban:
    """`token` may not follow `prefix` (token ids from the plan's first token)."""

    prefix: tuple[int, ...]
    token: int


@dataclass(frozen=True)
class PrunedState:
    inner: object  # the wrapped grammar's state
    written: tuple[int, ...]  # every token of the plan so far


class PrunedGrammar:
    """A grammar less the `bans`, and less every prefix they leave dead; its `start` / `allowed` / `advance`."""

    def __init__(self, grammar: SpelledGrammar, bans: Sequence[Ban]):
        self.grammar = grammar
        self.banned: dict[tuple[int, ...], set[int]] = defaultdict(set)
        for ban in bans:
            self._ban(ban)

    def _ban(self, ban: Ban) -> None:
        """Forbid `ban`, and, where that leaves its prefix nothing to write, the token that led there, and so on back."""
        pending = [ban]
        while pending:
            ban = pending.pop()
            if ban.token in self.banned[ban.prefix]:
                continue
            self.banned[ban.prefix].add(ban.token)
            if ban.prefix and not bool(self.allowed(self.replay(ban.prefix)).any()):
                pending.append(Ban(ban.prefix[:-1], ban.prefix[-1]))

    def replay(self, tokens: Sequence[int]) -> PrunedState:
        """The state after writing `tokens` from the start."""
        state = self.start()
        for t in tokens:
            state = self.advance(state, t)
        return state

    def start(self) -> PrunedState:
        return PrunedState(self.grammar.start(), ())

    def allowed(self, state: PrunedState) -> torch.Tensor:
        mask = self.grammar.allowed(state.inner)
        banned = self.banned.get(state.written)
        if banned:
            mask = mask.clone()
            mask[list(banned)] = False
        return mask

    def advance(self, state: PrunedState, token: int) -> PrunedState:
        return PrunedState(self.grammar.advance(state.inner, token), (*state.written, token))


def failed_prefix_ban(grammar: SpelledGrammar, plan: Sequence[str], step: int) -> Ban | None:
    """The ban that keeps a plan from repeating `plan`'s first `step` + 1 lines (it failed at `step`):
    the failing line's last token after everything before it, spelled as the grammar lets the model
    write them. None where the grammar would not let the model write those lines (another scene)."""
    before, through = grammar.spell(plan[:step]), grammar.spell(plan[: step + 1])
    if before is None or through is None or through[: len(before)] != before or len(through) == len(before):
        return None
    state = grammar.start()
    for token in through:
        if not bool(grammar.allowed(state)[token]):
            return None
        state = grammar.advance(state, token)
    return Ban(tuple(through[:-1]), through[-1])


def failed_prefix_bans(grammar: SpelledGrammar, plans: Sequence[Sequence[str]], failed_steps: Sequence[int | None]) -> list[Ban]:
    """One ban for each plan that failed at a step (`failed_steps[i]`, None: it did not, or only a world model said so)."""
    bans = (failed_prefix_ban(grammar, plan, step)
            for plan, step in zip(plans, failed_steps, strict=False) if step is not None and 0 <= step < len(plan))  # fmt: skip
    return [b for b in bans if b is not None]
