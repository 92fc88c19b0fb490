"""Greedy decoding of many prompts at once, each under its own scene's grammar.

Training the equilibrium planner solves fixed points on hundreds of training tasks per round and
the world model is trained on as many plans; one prompt at a time leaves a 2-core CPU mostly
waiting on Python. Here B prompts are left-padded into one batch (positions counted from each
row's first real token), decoded together one token per step with a key-value cache, and each
row is masked by its own `PlanGrammar` state (`decoding.next_tokens`, the step `decode` takes
too). Rows that wrote END keep stepping on padding until the whole batch is done or `max_new` is
reached. Greedy, or sampled per row (top-k / top-p with one seeded generator, rows in order), as
Tree-Planner samples its N plans in batches of `PlannerOptions.batch_size`.
"""

from __future__ import annotations

import inspect

import numpy as np
import torch
from transformers import DynamicCache

from planner.lm.decoding import Decoded, next_tokens
from planner.lm.grammar import GrammarProcessor, PlanGrammar
from planner.lm.tokenizer import PlanTokenizer


@torch.no_grad()
def decode_batch(
    model, tokenizer: PlanTokenizer, prompts: list[list[int]], grammars: list[PlanGrammar | None], max_new: int, device: str = "cpu",
    top_k: int | None = None, rng: np.random.Generator | None = None, top_p: float | None = None,
) -> list[Decoded]:  # fmt: skip
    """Continuations of `prompts` (each a full token list, [bos] first), one per prompt: greedy,
    or sampled with `rng` (`decoding.next_tokens`)."""
    if not prompts:
        return []
    width = max(len(p) for p in prompts)
    ids = torch.full((len(prompts), width), tokenizer.pad_id, dtype=torch.long)
    mask = torch.zeros((len(prompts), width), dtype=torch.long)
    for row, p in enumerate(prompts):
        ids[row, width - len(p) :] = torch.tensor(p)
        mask[row, width - len(p) :] = 1
    ids, mask = ids.to(device), mask.to(device)
    cache = DynamicCache()
    arg = "cache" if "cache" in inspect.signature(model.forward).parameters else "past_key_values"
    positions = (mask.cumsum(-1) - 1).clamp(min=0)
    logits = model(input_ids=ids, attention_mask=mask, position_ids=positions, use_cache=True, **{arg: cache}).logits[:, -1]
    processor = GrammarProcessor(grammars)
    written: list[list[int]] = [[] for _ in prompts]
    done = [False] * len(prompts)
    next_position = positions[:, -1] + 1
    for _ in range(max_new):
        tokens = next_tokens(logits, processor, top_k, rng, top_p)
        for row, token in enumerate(tokens):
            if done[row]:
                continue
            written[row].append(token)
            if tokenizer.ended(written[row]):
                done[row] = True
            else:
                processor.advance(row, token)
        if all(done):
            break
        step = torch.tensor([[tokenizer.pad_id if d else t] for d, t in zip(done, tokens, strict=True)], device=device)
        mask = torch.cat([mask, torch.tensor([[0 if d else 1] for d in done], device=device)], dim=1)
        out = model(input_ids=step, attention_mask=mask, position_ids=next_position[:, None], use_cache=True, **{arg: cache})
        logits = out.logits[:, -1]
        next_position = next_position + 1
    passes = len(max(written, key=len)) + 1
    return [Decoded(w, passes, tokenizer.ended(w)) for w in written]
