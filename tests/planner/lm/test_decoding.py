"""Decoding: constrained to the scene's objects, from a shortened cached prefix, and batched as one at a time."""

import re

import numpy as np
import torch

from planner.lm.decoding import PrefixCache, decode
from planner.lm.grammar import PlanGrammar
from planner.lm.model import build_model
from tests.support.tiny_lm import GRAPH, TINY, tiny_example


def test_constrained_decoding_writes_only_the_scenes_objects(tokenizer):
    model = build_model(TINY, tokenizer, seed=1).eval()  # untrained: it would write anything
    grammar = PlanGrammar(tokenizer, GRAPH)
    prefix = PrefixCache(model, [tokenizer.bos_id, *tokenizer.encode(tiny_example().prompt(3))])
    rng = np.random.default_rng(0)
    classes = {int(n["id"]): n["class_name"] for n in GRAPH["nodes"]}
    for _ in range(3):  # sampled, so that several continuations share the cached prefix
        out = decode(prefix, [], tokenizer, grammar, max_new=60, top_k=20, rng=rng)
        lines, _ = tokenizer.decode_lines(out.tokens)
        for line in lines if out.ended else lines[:-1]:  # the last line may be cut by the token budget
            for name, ident in re.findall(r"<(\w+)> \((\d+)\)", line):
                assert classes[int(ident)] == name, line
            assert re.fullmatch(r"\[[A-Z]+\]( <\w+> \(\d+\)){0,2}", line), line
    unconstrained = decode(prefix, [], tokenizer, None, max_new=20)
    assert len(unconstrained.tokens) == 20 or unconstrained.ended


def test_a_shortened_prefix_decodes_as_one_cached_at_that_length(tokenizer):
    model = build_model(TINY, tokenizer, seed=1).eval()
    tokens = [tokenizer.bos_id, *tokenizer.encode(tiny_example().prompt(3))]
    cut = len(tokens) // 2
    short, whole = PrefixCache(model, tokens[:cut]), PrefixCache(model, tokens)
    assert torch.allclose(whole.prefix_logits[:cut], short.prefix_logits, atol=1e-4)  # causal: the head does not see the tail
    decode(whole, tokenizer.encode("[walk]"), tokenizer, None, max_new=5)  # a continuation, which shorten drops too
    whole.shorten(cut)
    assert whole.length == cut and whole.cache.get_seq_length() == cut and torch.allclose(whole.last_logits, short.last_logits, atol=1e-4)
    assert decode(whole, [], tokenizer, None, max_new=30).tokens == decode(short, [], tokenizer, None, max_new=30).tokens


def test_batched_decoding_writes_what_one_at_a_time_decoding_writes(tokenizer):
    """Left-padded prompts of different lengths, each under its own grammar, give token for token
    the greedy continuation `decode` gives each alone."""
    from planner.lm.batch_decoding import decode_batch

    model = build_model(TINY, tokenizer, seed=2).eval()
    prompts = [[tokenizer.bos_id, *tokenizer.encode(tiny_example(feedback=fb).prompt(3))] for fb in ((), ("a",), ("one two three four",))]
    grammars = [PlanGrammar(tokenizer, GRAPH), None, PlanGrammar(tokenizer, GRAPH)]
    batched = decode_batch(model, tokenizer, prompts, grammars, max_new=25)
    for prompt, grammar, got in zip(prompts, grammars, batched, strict=True):
        alone = decode(PrefixCache(model, prompt), [], tokenizer, grammar, max_new=25)
        assert got.tokens == alone.tokens
