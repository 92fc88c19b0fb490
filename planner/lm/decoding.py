"""Decoding plans: greedy or top-k, optionally constrained by the script grammar and the scene.

`next_tokens` is the one decoding step, shared by `decode` (one prompt, greedy or sampled) and
`batch_decoding.decode_batch` (many prompts, greedy): the grammar's logits processor
(`planner.lm.grammar`) masks each row, then each row's token is chosen.

`decode` continues a prompt whose prefix may already be in a key-value cache (`PrefixCache`):
the inner loop of the equilibrium planner computes its fixed prefix once and only feeds each new
draft, cropping the cache back to the prefix between iterations.
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass

import numpy as np
import torch
from transformers import DynamicCache

from planner.lm.grammar import GrammarProcessor, PlanGrammar
from planner.lm.line_grammar import LineGrammar
from planner.lm.pruning import PrunedGrammar
from planner.lm.tokenizer import PlanTokenizer


@dataclass
class Decoded:
    tokens: list[int]
    forward_passes: int
    ended: bool  # END (or [eos]) was written before the token budget ran out


class PrefixCache:
    """A key-value cache of a fixed prompt prefix, reused by every continuation decoded after it."""

    def __init__(self, model, prefix: list[int], device: str = "cpu"):
        self.model, self.length, self.device = model, len(prefix), device
        self.tokens = list(prefix)  # the prefix itself, for a batch that starts from the same text (`batch_decoding`)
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

    def feed_all(self, tokens: list[int]) -> torch.Tensor:
        """Append `tokens` to the cache; the logits (T, V) after each of them."""
        return self._forward(tokens)

    def rewind(self, length: int) -> None:
        """Drop every cached token after the first `length` (at least the prefix)."""
        extra = self.cache.get_seq_length() - max(length, self.length)
        if extra > 0:
            self.cache.crop(-extra)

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
            self.length, self.prefix_logits, self.tokens = length, self.prefix_logits[:length], self.tokens[:length]
            self.last_logits = self.prefix_logits[-1]


def next_tokens(logits: torch.Tensor, processor: GrammarProcessor, top_k: int | None = None,
                rng: np.random.Generator | None = None, top_p: float | None = None) -> list[int]:  # fmt: skip
    """One token per row of `logits` (B, V) after the grammar's mask: the most likely, or sampled
    with `rng` from the `top_k` most likely, or from the smallest set whose probability reaches `top_p`."""
    logits = processor(logits)
    if rng is None or not (top_k or top_p):
        return logits.argmax(-1).tolist()
    return [_sample(row, top_k, rng, top_p) for row in logits]


@torch.no_grad()
def decode(
    prefix: PrefixCache, continuation: list[int], tokenizer: PlanTokenizer, grammar: PlanGrammar | LineGrammar | PrunedGrammar | None,
    max_new: int, top_k: int | None = None, rng: np.random.Generator | None = None, top_p: float | None = None,
) -> Decoded:  # fmt: skip
    """Feed `continuation` after the cached prefix, then write up to `max_new` tokens: greedy, or
    sampled from the `top_k` most likely (with `rng`), stopping where the tokenizer says the plan
    ended (END or [eos]; `tokenizer` is a `PlanTokenizer` or a `hf.HFCodec`). The cache is cropped
    back to the prefix first, so one prefix serves any number of continuations."""
    prefix.reset()
    passes, logits = 0, prefix.last_logits
    if continuation:
        logits, passes = prefix.feed(continuation), 1
    processor, written = GrammarProcessor([grammar]), []
    for _ in range(max_new):
        token = next_tokens(logits[None], processor, top_k, rng, top_p)[0]
        written.append(token)
        if tokenizer.ended(written):
            return Decoded(written, passes, True)
        processor.advance(0, token)
        logits, passes = prefix.feed([token]), passes + 1
    return Decoded(written, passes, False)


def _sample(logits: torch.Tensor, top_k: int | None, rng: np.random.Generator, top_p: float | None = None) -> int:
    """A token of `logits` (V,) drawn from its `top_k` most likely (fewer where fewer are allowed),
    then from the fewest of those whose probability reaches `top_p` (nucleus sampling)."""
    allowed = int(torch.isfinite(logits).sum())
    values, indices = torch.topk(logits, min(top_k or allowed, allowed))
    p = torch.softmax(values.double(), dim=0).cpu().numpy()
    if top_p is not None:
        keep = int(np.searchsorted(np.cumsum(p), top_p)) + 1  # values are sorted, most likely first
        p, indices = p[:keep], indices[:keep]
    return int(indices[int(rng.choice(len(p), p=p / p.sum()))])
