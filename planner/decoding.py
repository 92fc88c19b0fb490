"""Decoding plans: greedy or top-k, optionally constrained by the script grammar and the scene.

`PlanGrammar` is a small state machine over one script line (`[verb] < name > ( id )`, one or two
objects as the verb takes, then a newline; `END` at a line start ends the plan). Constrained, the
only tokens allowed are the ones the grammar allows next, object names of this scene, and after
`< name > (` only the ids of the scene's objects of that class: a model that has the right class
cannot write an id the scene does not have. Unconstrained decoding writes what the model likes,
and malformed lines come back from the executor as feedback.

`decode` continues a prompt whose prefix may already be in a key-value cache (`PrefixCache`):
the inner loop of the equilibrium planner computes its fixed prefix once and only feeds each new
draft, cropping the cache back to the prefix between iterations.
"""

from __future__ import annotations

import inspect
from collections import defaultdict
from dataclasses import dataclass
from enum import Enum, auto

import numpy as np
import torch
from transformers import DynamicCache

from planner.tokenizer import PlanTokenizer
from skills.verbs import VERBS


class Slot(Enum):
    """Where in a line the next token goes."""

    LINE = auto()  # a verb, or END
    OPEN_NAME = auto()  # `<`
    NAME = auto()  # an object class of the scene
    CLOSE_NAME = auto()  # `>`
    OPEN_ID = auto()  # `(`
    ID = auto()  # an id of an object of the named class
    CLOSE_ID = auto()  # `)`
    NEWLINE = auto()


@dataclass
class LineState:
    slot: Slot = Slot.LINE
    args_left: int = 0
    name: int = -1  # token of the class just named


class PlanGrammar:
    """Allowed next tokens (boolean masks over the vocabulary) for plans in one scene."""

    def __init__(self, tokenizer: PlanTokenizer, graph: dict):
        self.tok = tokenizer
        v = tokenizer.vocab_size
        self.arity: dict[int, int] = {}
        for verb, spec in VERBS.items():
            i = tokenizer.id_of(f"[{verb.lower()}]")
            if i is not None:
                self.arity[i] = spec.arity
        ids_of: dict[int, list[int]] = defaultdict(list)
        for n in graph["nodes"]:
            if n.get("kind") == "robot":
                continue
            name, ident = tokenizer.id_of(n["class_name"].lower()), tokenizer.id_of(str(int(n["id"])))
            if name is not None and ident is not None:
                ids_of[name].append(ident)
        self.masks = {slot: torch.zeros(v, dtype=torch.bool) for slot in Slot}
        self.masks[Slot.LINE][[*self.arity, tokenizer.end_id]] = True
        self.masks[Slot.OPEN_NAME][tokenizer.id_of("<")] = True
        self.masks[Slot.NAME][list(ids_of)] = True
        self.masks[Slot.CLOSE_NAME][tokenizer.id_of(">")] = True
        self.masks[Slot.OPEN_ID][tokenizer.id_of("(")] = True
        self.masks[Slot.CLOSE_ID][tokenizer.id_of(")")] = True
        self.masks[Slot.NEWLINE][tokenizer.newline_id] = True
        self.id_masks: dict[int, torch.Tensor] = {}
        for name, idents in ids_of.items():
            self.id_masks[name] = torch.zeros(v, dtype=torch.bool)
            self.id_masks[name][idents] = True

    def allowed(self, state: LineState) -> torch.Tensor:
        return self.id_masks[state.name] if state.slot is Slot.ID else self.masks[state.slot]

    def advance(self, state: LineState, token: int) -> LineState:
        s = state.slot
        if s is Slot.LINE:
            n = self.arity.get(token, 0)
            return LineState(Slot.OPEN_NAME if n else Slot.NEWLINE, n)
        if s is Slot.OPEN_NAME:
            return LineState(Slot.NAME, state.args_left)
        if s is Slot.NAME:
            return LineState(Slot.CLOSE_NAME, state.args_left, token)
        if s is Slot.CLOSE_NAME:
            return LineState(Slot.OPEN_ID, state.args_left, state.name)
        if s is Slot.OPEN_ID:
            return LineState(Slot.ID, state.args_left, state.name)
        if s is Slot.ID:
            return LineState(Slot.CLOSE_ID, state.args_left)
        if s is Slot.CLOSE_ID:
            left = state.args_left - 1
            return LineState(Slot.OPEN_NAME if left else Slot.NEWLINE, left)
        return LineState()  # after the newline: a new line


@dataclass
class Decoded:
    tokens: list[int]
    forward_passes: int
    ended: bool  # END (or [eos]) was written before the token budget ran out


class PrefixCache:
    """A key-value cache of a fixed prompt prefix, reused by every continuation decoded after it."""

    def __init__(self, model, prefix: list[int], device: str = "cpu"):
        self.model, self.length, self.device = model, len(prefix), device
        self.cache = DynamicCache()
        # transformers renamed the forward argument `past_key_values` to `cache` (5.x); take either.
        self.cache_arg = "cache" if "cache" in inspect.signature(model.forward).parameters else "past_key_values"
        self.prefix_logits = self._forward(prefix)  # (T, V): the logits after each prefix token (the model computes them all)
        self.last_logits = self.prefix_logits[-1]

    @torch.no_grad()
    def _forward(self, tokens: list[int]) -> torch.Tensor:
        ids = torch.tensor([tokens], device=self.device)
        return self.model(input_ids=ids, use_cache=True, **{self.cache_arg: self.cache}).logits[0]

    def feed(self, tokens: list[int]) -> torch.Tensor:
        """Append `tokens` to the cache; the logits (V,) after the last one."""
        return self._forward(tokens)[-1]

    def reset(self) -> None:
        """Back to the prefix alone (a negative crop removes that many tokens, in every transformers version)."""
        extra = self.cache.get_seq_length() - self.length
        if extra > 0:
            self.cache.crop(-extra)

    def shorten(self, length: int) -> None:
        """Keep only the first `length` prefix tokens as the prefix (a judged plan cut at the step
        that fails), without computing them again."""
        self.reset()
        if 0 < length < self.length:
            self.cache.crop(length - self.length)
            self.length, self.prefix_logits = length, self.prefix_logits[:length]
            self.last_logits = self.prefix_logits[-1]


@torch.no_grad()
def decode(
    prefix: PrefixCache, continuation: list[int], tokenizer: PlanTokenizer, grammar: PlanGrammar | None, max_new: int,
    top_k: int | None = None, rng: np.random.Generator | None = None,
) -> Decoded:  # fmt: skip
    """Feed `continuation` after the cached prefix, then write up to `max_new` tokens: greedy, or
    sampled from the `top_k` most likely (with `rng`), stopping at END or [eos]. The cache is cropped
    back to the prefix first, so one prefix serves any number of continuations."""
    prefix.reset()
    passes, logits = 0, prefix.last_logits
    if continuation:
        logits, passes = prefix.feed(continuation), 1
    state, written, ends = LineState(), [], {tokenizer.end_id, tokenizer.eos_id}
    for _ in range(max_new):
        if grammar is not None:
            logits = logits.masked_fill(~grammar.allowed(state).to(prefix.device), float("-inf"))
        token = _choose(logits, top_k, rng)
        written.append(token)
        if token in ends:
            return Decoded(written, passes, True)
        if grammar is not None:
            state = grammar.advance(state, token)
        logits, passes = prefix.feed([token]), passes + 1
    return Decoded(written, passes, False)


def _choose(logits: torch.Tensor, top_k: int | None, rng: np.random.Generator | None) -> int:
    if not top_k or rng is None:
        return int(torch.argmax(logits))
    values, indices = torch.topk(logits, min(top_k, int(torch.isfinite(logits).sum())))
    p = torch.softmax(values.double(), dim=0).cpu().numpy()
    return int(indices[int(rng.choice(len(p), p=p / p.sum()))])
