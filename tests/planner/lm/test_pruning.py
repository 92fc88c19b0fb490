"""Pruning plans that begin as a failed plan did (`planner.lm.pruning`), under the grammar and in the planner."""

import torch

from planner.base import PlannerInput, PlannerOptions
from planner.lm.grammar import PlanGrammar
from planner.lm.model import build_model, save_checkpoint
from planner.lm.pruning import PrunedGrammar, failed_prefix_ban, failed_prefix_bans, plan_tokens
from planner.registry import make_planner
from planner.training.examples import Batcher
from tests.support.kitchen import kitchen_task
from tests.support.tiny_lm import GRAPH, PLAN, TINY, fit_steps, tiny_example


def _allowed_along(grammar, tokens: list[int]) -> list[torch.Tensor]:
    """The allowed-token mask before each of `tokens`, writing them one by one."""
    state, masks = grammar.start(), []
    for t in tokens:
        masks.append(grammar.allowed(state))
        state = grammar.advance(state, t)
    return masks


def test_the_failing_line_is_forbidden_only_after_the_lines_before_it(tokenizer):
    """PLAN failed at step 1 (`[GRAB] <apple> (14)`): after its first line the grammar no longer lets the
    model finish that line (the kitchen has one apple, so its id is forced and the class is what is
    banned); every other token of PLAN stays allowed, and the same line after another first line too."""
    grammar = PlanGrammar(tokenizer, GRAPH)
    ban = failed_prefix_ban(grammar, tokenizer.vocab_size, tokenizer.encode, PLAN, 1)
    tokens = plan_tokens(tokenizer.encode, PLAN)
    assert ban is not None and tokenizer.tokens(PLAN[1])[:4] == ["[grab]", "<", "apple", ">"]
    at = len(plan_tokens(tokenizer.encode, PLAN[:1])) + 2  # `[grab]`, `<`, then the class
    assert ban.prefix == tuple(tokens[:at]) and ban.token == tokens[at]
    pruned = PrunedGrammar(grammar, [ban], tokenizer.vocab_size)
    for i, (mask, inner) in enumerate(zip(_allowed_along(pruned, tokens), _allowed_along(grammar, tokens), strict=True)):
        assert bool(mask[tokens[i]]) == (i != at) and int((inner & ~mask).sum()) == (i == at)
    other = plan_tokens(tokenizer.encode, ("[WALK] <cup> (13)", PLAN[1]))
    assert all(bool(m[t]) for m, t in zip(_allowed_along(pruned, other), other, strict=True))


def test_without_a_grammar_the_failing_lines_newline_is_banned(tokenizer):
    vocab = tokenizer.vocab_size
    ban = failed_prefix_ban(None, vocab, tokenizer.encode, PLAN, 2)
    through = plan_tokens(tokenizer.encode, PLAN[:3])
    assert ban.prefix == tuple(through[:-1]) and ban.token == through[-1] == tokenizer.newline_id
    pruned = PrunedGrammar(None, [ban], vocab)
    assert int(_allowed_along(pruned, through)[-1].sum()) == vocab - 1


def test_a_plan_the_grammar_cannot_write_or_a_step_that_did_not_fail_gives_no_ban(tokenizer):
    grammar = PlanGrammar(tokenizer, GRAPH)
    elsewhere = ("[WALK] <apple> (99)", PLAN[1])  # no object 99 in this scene
    assert failed_prefix_ban(grammar, tokenizer.vocab_size, tokenizer.encode, elsewhere, 1) is None
    bans = failed_prefix_bans(grammar, tokenizer.vocab_size, tokenizer.encode, [PLAN, PLAN, PLAN, elsewhere], [None, 7, 3, 1])
    assert bans == [failed_prefix_ban(grammar, tokenizer.vocab_size, tokenizer.encode, PLAN, 3)]


def test_a_pruning_planner_never_writes_the_failed_prefix_it_would_write_without(tokenizer, tmp_path):
    """A model trained to write PLAN writes it again; told that PLAN failed at step 1, none of its drafts
    begins with PLAN's first two lines, while a failure only the world model predicted (None) prunes nothing."""
    model = build_model(TINY, tokenizer, seed=0)
    examples = [tiny_example(feedback=("failed",), draft=d) for d in (PLAN, None, PLAN[:2], PLAN[:1])]
    fit_steps(model, next(Batcher(examples, tokenizer, 4, relabel_p=0.0, history=3, seed=0).epoch()), steps=200)
    save_checkpoint(tmp_path, model.eval(), tokenizer, {"stage": "test"})
    task = kitchen_task()

    def plan(prune: bool, failed: int | None) -> tuple[list[str], tuple]:
        planner = make_planner("equilibrium", PlannerOptions(checkpoint=str(tmp_path), prune_failed=prune, max_iters=4))
        inp = PlannerInput(task.id, task.title, task.description, "", GRAPH, ("failed",), (PLAN,), failed_steps=(failed,))
        return planner.plan(inp), planner.last_trace.drafts

    assert plan(False, 1)[0] == list(PLAN) and plan(True, None)[0] == list(PLAN)
    lines, drafts = plan(True, 1)
    assert drafts[0] == PLAN and len(drafts) > 1  # the inner loop's start, the plan that failed
    assert all(d[:2] != PLAN[:2] for d in drafts[1:]) and drafts[1][:1] == PLAN[:1]  # written up to the banned token as before
