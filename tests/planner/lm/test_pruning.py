"""Pruning plans that begin as a failed plan did (`planner.lm.pruning`), under the grammar and in the planner."""

import pytest
import torch

from planner.base import PlannerInput, PlannerOptions
from planner.lm.grammar import PlanGrammar
from planner.lm.id_schemes import IdScheme
from planner.lm.model import build_model, save_checkpoint
from planner.lm.pruning import PrunedGrammar, failed_prefix_ban, failed_prefix_bans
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


def _pruned(tokenizer, graph, failures) -> tuple[PlanGrammar, PrunedGrammar]:
    grammar = PlanGrammar(tokenizer, graph)
    bans = failed_prefix_bans(grammar, [plan for plan, _ in failures], [step for _, step in failures])
    return grammar, PrunedGrammar(grammar, bans)


def test_the_ban_passes_back_over_forced_tokens_to_the_last_choice_after_the_lines_before_it(tokenizer):
    """PLAN failed at step 1 (`[GRAB] <apple> (14)`). The kitchen has one apple, so its id, `)` and the
    newline are forced and the class is the last choice: after PLAN's first line and `[grab] <`, apple is
    forbidden and nothing else is; every token before it stays allowed, and the same line after another first line too."""
    grammar, pruned = _pruned(tokenizer, GRAPH, [(PLAN, 1)])
    tokens = grammar.spell(PLAN)
    at = len(grammar.spell(PLAN[:1])) + 2  # `[grab]`, `<`, then the class
    assert tokenizer.tokens(PLAN[1])[:4] == ["[grab]", "<", "apple", ">"]
    for i, (mask, inner) in enumerate(
        zip(_allowed_along(pruned, tokens[: at + 1]), _allowed_along(grammar, tokens[: at + 1]), strict=True)
    ):
        assert bool(mask[tokens[i]]) == (i != at) and int((inner & ~mask).sum()) == (i == at)
    other = grammar.spell(("[WALK] <cup> (13)", PLAN[1]))
    assert all(bool(m[t]) for m, t in zip(_allowed_along(pruned, other), other, strict=True))


def test_a_class_whose_every_id_failed_at_a_step_is_forbidden_there(tokenizer):
    """With a second apple (18), GRAB of apple 14 failing at step 1 forbids id 14 there, and 18 is left;
    once 18 has failed there too, the class itself is forbidden at that step."""
    node = next(n for n in GRAPH["nodes"] if n["id"] == 14)
    graph = {**GRAPH, "nodes": [*GRAPH["nodes"], {**node, "id": 18}]}
    first = ("[WALK] <apple> (14)", "[GRAB] <apple> (14)")
    second = ("[WALK] <apple> (14)", "[GRAB] <apple> (18)")
    fourteen, eighteen = tokenizer.id_of("14"), tokenizer.id_of("18")
    grammar, pruned = _pruned(tokenizer, graph, [(first, 1)])
    at_class = len(grammar.spell(first[:1])) + 2
    at_id = _allowed_along(pruned, grammar.spell(first))[at_class + 3]  # after `apple`, `>`, `(`
    assert not bool(at_id[fourteen]) and bool(at_id[eighteen])
    _, pruned = _pruned(tokenizer, graph, [(first, 1), (second, 1)])
    assert not bool(_allowed_along(pruned, grammar.spell(first))[at_class][tokenizer.id_of("apple")])


def test_pruning_without_the_grammar_is_refused():
    """Unconstrained, a model could end the failing line another way (END right after it), so the ban would not hold."""
    with pytest.raises(ValueError, match="needs constrained decoding"):
        PlannerOptions(prune_failed=True, constrained=False)


def test_a_plan_the_grammar_cannot_write_or_a_step_that_did_not_fail_gives_no_ban(tokenizer):
    grammar = PlanGrammar(tokenizer, GRAPH)
    elsewhere = ("[WALK] <apple> (99)", PLAN[1])  # no object 99 in this scene
    assert failed_prefix_ban(grammar, elsewhere, 1) is None
    bans = failed_prefix_bans(grammar, [PLAN, PLAN, PLAN, elsewhere], [None, 7, 3, 1])
    assert bans == [failed_prefix_ban(grammar, PLAN, 3)]


@pytest.mark.parametrize("scheme", [IdScheme.RAW, IdScheme.CLASS])
def test_a_pruning_planner_never_writes_the_failed_prefix_it_would_write_without(scheme, tokenizer, tmp_path):
    """A model trained to write PLAN writes it again; told that PLAN failed at step 1, none of its drafts
    begins with PLAN's first two lines, while a failure only the world model predicted (None) prunes nothing.
    The bans are built in the ids the model reads (`scheme`)."""
    model = build_model(TINY, tokenizer, seed=0)
    examples = [tiny_example(feedback=("failed",), draft=d) for d in (PLAN, None, PLAN[:2], PLAN[:1])]
    fit_steps(model, next(Batcher(examples, tokenizer, 4, relabel_p=0.0, history=3, seed=0, scheme=scheme).epoch()), steps=200)
    save_checkpoint(tmp_path, model.eval(), tokenizer, {"stage": "test", "ids": scheme.value})
    task = kitchen_task()

    def plan(prune: bool, failed: int | None) -> tuple[list[str], tuple]:
        planner = make_planner("equilibrium", PlannerOptions(checkpoint=str(tmp_path), prune_failed=prune, max_iters=4))
        inp = PlannerInput(task.id, task.title, task.description, "", GRAPH, ("failed",), (PLAN,), failed_steps=(failed,))
        return planner.plan(inp), planner.last_trace.drafts

    assert plan(False, 1)[0] == list(PLAN) and plan(True, None)[0] == list(PLAN)
    lines, drafts = plan(True, 1)
    assert drafts[0] == PLAN and len(drafts) > 1  # the inner loop's start, the plan that failed
    assert all(d[:2] != PLAN[:2] for d in drafts[1:]) and drafts[1][:1] == PLAN[:1]  # written up to the banned token as before
