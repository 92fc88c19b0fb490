"""Any local Hugging Face causal LM as the planners' model: tiny random Llama and GPT-2 folders
with tokenizers of their own (`tests/support/tiny_hf.py`)."""

import json
from dataclasses import replace

import pytest
import torch
from transformers.utils import logging as hf_logging

from embodied.episodes.config import EpisodeConfig
from embodied.errors import UsageError
from embodied.evaluation.evaluate import EvalConfig, evaluate
from embodied.script.actions import parse_action
from embodied.script.parser import ParseIssue
from embodied.state.declared import declared_state
from planner.base import PlannerInput, PlannerOptions
from planner.lm.decoding import decode
from planner.lm.planners import EquilibriumPlanner, SupervisedPlanner
from tests.support.kitchen import SPEC, kitchen_task
from tests.support.tiny_hf import ARCHITECTURES, save_tiny_model

hf_logging.disable_progress_bar()


@pytest.fixture(scope="module", params=ARCHITECTURES)
def model_folder(request, tmp_path_factory):
    return str(save_tiny_model(tmp_path_factory.mktemp(request.param), request.param))


def _input(feedback=(), previous=()) -> PlannerInput:
    task, state = kitchen_task(), declared_state(SPEC)
    return PlannerInput(task.id, task.title, task.description, state.describe(), state.to_graph(), tuple(feedback), tuple(previous))


def test_constrained_plans_are_well_formed_lines_over_the_scenes_objects(model_folder):
    inp = _input()
    ids = {int(n["id"]) for n in inp.scene_graph["nodes"]}
    for cls in (SupervisedPlanner, EquilibriumPlanner):
        lines = cls(PlannerOptions(model=model_folder, max_iters=3)).plan(inp)
        assert lines, cls.name
        for line in lines:
            action = parse_action(line)
            assert not isinstance(action, ParseIssue), line
            assert set(action.args) <= ids, line


def test_unconstrained_decoding_writes_what_the_model_likes(model_folder):
    planner, inp = SupervisedPlanner(PlannerOptions(model=model_folder, constrained=False)), _input()
    assert all(isinstance(x, str) for x in planner.plan(inp))
    ctx = planner.prefix(inp)
    assert ctx.grammar is None
    written = decode(ctx.cache, ctx.header + planner.tok.encode("Null\n") + ctx.suffix, planner.tok, None, 40).tokens
    grammar = planner.grammar(inp.scene_graph)
    state, forbidden = grammar.start(), 0
    for token in written:  # a random model soon writes a token the grammar would have masked
        forbidden += not bool(grammar.allowed(state)[token])
        state = grammar.advance(state, token)
    assert forbidden > 0


def test_the_chat_template_frames_the_prompt_where_the_tokenizer_has_one(model_folder):
    planner = SupervisedPlanner(PlannerOptions(model=model_folder))
    ctx = planner.prefix(_input())
    has_template = bool(planner.tok.hf.chat_template)
    assert planner.frame.chat == has_template
    assert bool(ctx.suffix) == has_template
    if has_template:
        assert "<|assistant|>" in planner.tok.hf.decode(ctx.suffix)


def test_the_inner_loop_reuses_the_prefix_cache_and_decodes_as_a_fresh_one_would(model_folder):
    planner = EquilibriumPlanner(PlannerOptions(model=model_folder))
    inp = _input(feedback=("The cup is not within reach.",))
    ctx = planner.prefix(inp)
    first, _, _ = planner.draft(ctx, None)
    cache = ctx.cache.cache
    second, passes, written = planner.draft(ctx, first)  # the cache is cropped back to the prefix, not recomputed
    assert ctx.cache.cache is cache  # the library's cache object, kept
    fresh, _, _ = planner.draft(planner.prefix(inp), first)
    assert second == fresh
    assert passes <= written + 1  # one pass feeds the draft, one each written token: the prefix is not run again
    ctx.cache.reset()
    assert ctx.cache.cache.get_seq_length() == ctx.cache.length
    planner.plan(inp)  # the trace counts what the model read: the prefix once, then each draft fed after it
    trace = planner.last_trace
    assert trace.prompt_tokens > ctx.cache.length + trace.inner_iterations * len(ctx.header)


def test_few_shot_examples_are_training_tasks_before_the_task(model_folder):
    planner = SupervisedPlanner(PlannerOptions(model=model_folder, few_shot=2))
    assert planner.few_shot.count("Example task:") == 2 and planner.few_shot.count("\nEND") == 2
    assert "Put the apple away" not in planner.few_shot


def test_symbolic_episodes_through_evaluate(model_folder, small_dataset, tmp_path):
    cfg = EvalConfig(planner="equilibrium", split="novel_scene", episodes=2, dataset=small_dataset,
                     planner_options=PlannerOptions(model=model_folder, max_iters=2),
                     episode=EpisodeConfig(symbolic=True, feedback="env", max_corrections=1))  # fmt: skip
    summary = evaluate(cfg, tmp_path / "hf.json", progress=False)
    assert summary["episodes"] == 2 and summary["errored_episodes"] == 0
    assert summary["generated_tokens_per_episode"] > 0 and summary["mean_inner_iterations"] >= 1
    run = json.loads((tmp_path / "hf.json").read_text())["run"]
    assert run["planner_checkpoint"] and run["planner_options"]["model"] == model_folder


def test_a_folder_that_is_not_a_model_is_refused(tmp_path):
    with pytest.raises(UsageError, match="not a folder"):
        SupervisedPlanner(PlannerOptions(model=str(tmp_path / "missing")))
    with pytest.raises(UsageError, match="no config.json"):
        SupervisedPlanner(PlannerOptions(model=str(tmp_path)))


def test_the_grammar_constrains_model_generate_as_a_logits_processor(model_folder):
    from transformers import LogitsProcessorList

    from planner.lm.grammar import GenerateGrammar
    from planner.lm.text import prompt_text

    planner, inp = SupervisedPlanner(PlannerOptions(model=model_folder)), _input()
    prompt = planner.tok.prefix_ids(prompt_text(inp.title, inp.description, inp.scene_graph))
    processor = GenerateGrammar([planner.grammar(inp.scene_graph)], len(prompt))
    processors = LogitsProcessorList([processor])
    out = planner.model.generate(torch.tensor([prompt]), max_new_tokens=60, do_sample=False, logits_processor=processors,
                                 pad_token_id=planner.tok.pad_id)  # fmt: skip
    lines, _ = planner.tok.decode_lines(out[0, len(prompt) :].tolist())
    ids = {int(n["id"]) for n in inp.scene_graph["nodes"]}
    assert lines and all(not isinstance(parse_action(x), ParseIssue) and set(parse_action(x).args) <= ids for x in lines)


def test_a_model_folder_is_a_world_model_too(model_folder, small_dataset, tmp_path):
    from planner.world_models import make_world_model, world_model_identity

    wm = make_world_model(model_folder)
    assert wm.name == "hf" and world_model_identity(model_folder)["checkpoint"] == wm.checkpoint_hash
    inp = _input()
    kind, sentence = wm.outcome(inp, list(kitchen_task().expert_plan))
    assert (sentence is None) == (kind == "success") and wm.predict(inp, list(kitchen_task().expert_plan)) == sentence
    cfg = EvalConfig(planner="oracle", split="novel_scene", episodes=2, dataset=small_dataset, world_model=model_folder,
                     episode=EpisodeConfig(symbolic=True, feedback="wm", max_corrections=1))  # fmt: skip
    summary = evaluate(cfg, tmp_path / "wm.json", progress=False)
    assert summary["errored_episodes"] == 0 and summary["wm_calls_per_episode"] >= 1


def test_ended_reads_the_tail_as_reading_the_whole_text_would(model_folder):
    """At every step of writing a long plan, then END, `ended` (which reads the last few pieces) says
    what reading the whole text says: not before the END line, and at it."""
    from planner.lm.hf import HFCodec
    from planner.lm.text import END

    codec = SupervisedPlanner(PlannerOptions(model=model_folder)).tok
    assert isinstance(codec, HFCodec)
    text = "".join(f"[WALK] <kitchencabinet> ({i})\n[ENDURE] <x> (1)\n" for i in range(12)) + "ENDING\n" + END + "\n[WALK] <a> (2)\n"
    ids = codec.encode(text)
    steps = [codec.ended(ids[:n]) for n in range(1, len(ids) + 1)]
    whole = [END in (x.strip() for x in codec.text(ids[:n]).splitlines()) for n in range(1, len(ids) + 1)]
    assert steps[: whole.index(True) + 1] == whole[: whole.index(True) + 1] and steps.index(True) == whole.index(True)


def test_a_pruning_planner_forbids_a_failed_first_line_spelled_in_the_models_own_pieces(model_folder):
    """`--prune-failed` over a pretrained tokenizer: the ban is spelled segment by segment as the grammar's tries
    hold the line (tokenizing the whole text may give other pieces); told that the plan it writes failed at its
    first line, the planner writes another first line."""
    task, state = kitchen_task(), declared_state(SPEC)
    inp = PlannerInput(task.id, task.title, task.description, state.describe(), state.to_graph(), ("failed",), (tuple(task.expert_plan),),
                       failed_steps=(0,))  # fmt: skip
    written = tuple(SupervisedPlanner(PlannerOptions(model=model_folder)).plan(inp))  # the prompt shows feedback, not plans
    assert written
    failed = replace(inp, previous_plans=(written,))
    planner = SupervisedPlanner(PlannerOptions(model=model_folder, prune_failed=True))
    assert planner.prefix(failed).grammar.banned and planner.plan(failed)[:1] != list(written[:1])
    grammar = planner.grammar(inp.scene_graph)
    assert grammar.spell(["[WALK] <apple> (99)"]) is None and grammar.spell(["[FLY] <apple> (14)"]) is None  # not this scene's, no verb
    assert grammar.spell(["[WALK] <apple> (14) extra"]) is None and grammar.spell(list(task.expert_plan))
