"""The language-model planner's parts on tiny configs: the prompt, the tokenizer, relabelling,
batches, a model whose loss falls on a tiny batch, checkpoints, constrained decoding, and the
`supervised` planner end to end (never the default model: that one is trained by its command)."""

import re
from dataclasses import replace as replace_

import numpy as np
import pytest
import torch

from embodied.state.declared import declared_state
from embodied.state.symbolic import SymbolicState
from planner.base import PlannerInput, PlannerOptions, PlanTrace
from planner.lm.decoding import PrefixCache, decode
from planner.lm.grammar import PlanGrammar
from planner.lm.id_schemes import ID_CLASSES, LABELS, PER_CLASS, IdScheme, class_ids, classes_of, mentioned, model_ids
from planner.lm.model import ModelConfig, build_model, checkpoint_hash, load_checkpoint, save_checkpoint
from planner.lm.text import END, NULL, prompt_text, scene_text, target_text
from planner.lm.tokenizer import NUMBER_TOKENS, PlanTokenizer
from planner.registry import make_planner
from planner.training.examples import IGNORE, Batcher, Example, collate, encode, relabel
from planner.training.supervised import train_step
from tests.test_episodes import kitchen_task
from tests.test_skills import IDS, SPEC

TINY = ModelConfig(hidden=32, layers=2, heads=2, intermediate=64, max_positions=512)
GRAPH = declared_state(SPEC).to_graph()
PLAN = tuple(kitchen_task().expert_plan)


def _example(**kw) -> Example:
    task = kitchen_task()
    return Example(task.id, task.title, task.description, GRAPH, PLAN, **kw)


def _fit(model, batch, steps: int) -> None:
    """`steps` optimiser steps on one batch (the production step, unclipped)."""
    opt = torch.optim.AdamW(model.parameters(), lr=3e-3)
    for _ in range(steps):
        train_step(model, opt, batch, lr=3e-3, grad_clip=float("inf"))


@pytest.fixture(scope="module")
def tokenizer() -> PlanTokenizer:
    return PlanTokenizer.train([_example().prompt(3) + _example().target_text()], min_frequency=1)


def test_the_prompt_lists_every_object_under_its_room_with_states_and_hosts():
    text = scene_text(GRAPH)
    assert text.startswith("The robot is in kitchen ")
    lines = text.splitlines()
    assert f"{IDS['fridge']} fridge [CLOSED]" in lines and f"{IDS['milk']} milk in {IDS['fridge']}" in lines
    assert lines.index(f"{IDS['cup']} cup on {IDS['table']}") > lines.index(f"{IDS['table']} kitchentable")  # host first
    prompt = prompt_text("t", "d", GRAPH, feedback=("one", "two", "three", "four"), history=2, draft=PLAN)
    assert "three\nfour\nThe draft plan:\n" + "\n".join(PLAN) in prompt and "two" not in prompt
    assert prompt_text("t", "d", GRAPH).endswith(f"Feedback from past executions:\n{NULL}\nThe draft plan:\n{NULL}\n")
    assert target_text(PLAN).endswith(f"\n{END}")


def test_tokenizer_round_trips_plans_and_never_fails_on_unknown_text(tokenizer):
    ids = tokenizer.encode(target_text(PLAN))
    assert tokenizer.decode_lines(ids) == (list(PLAN), True)
    line = f"[PUTIN] <apple> ({IDS['apple']}) <kitchencabinet> ({IDS['cabinet']})"
    assert len(tokenizer.encode(line)) == 13  # a two-object line: a handful of tokens per object
    far = "[GRAB] <cup> (123456)"  # an id past the number tokens is spelled digit by digit
    assert tokenizer.decode_lines(tokenizer.encode(far))[0] == [far]
    assert tokenizer.unk_id in tokenizer.encode("Zebras juggle quietly")
    assert tokenizer.tokens("a\nb").count("\n") == 1


def test_relabelling_renames_ids_consistently():
    rng = np.random.default_rng(0)
    ex = relabel(_example(feedback=(f"[OPEN] <kitchencabinet> ({IDS['cabinet']}) failed.",)), rng)
    names = {int(n["id"]): n["class_name"] for n in ex.graph["nodes"]}
    assert set(names) != {int(n["id"]) for n in GRAPH["nodes"]} and max(names) < NUMBER_TOKENS
    for line in (*ex.target, *ex.feedback):
        for name, ident in re.findall(r"<(\w+)> \((\d+)\)", line):
            assert names[int(ident)] == name  # every id still names an object of the class written
    state = SymbolicState.from_graph(ex.graph)
    assert len(state.edges) == len(SymbolicState.from_graph(GRAPH).edges)


def test_class_ids_are_a_bijection_that_names_classes_the_same_in_every_scene():
    shifted = {**GRAPH, "nodes": [{**n, "id": int(n["id"]) + 500} for n in GRAPH["nodes"]],
               "edges": [{**e, "from_id": int(e["from_id"]) + 500, "to_id": int(e["to_id"]) + 500} for e in GRAPH["edges"]],
               "robot_id": int(GRAPH["robot_id"]) + 500}  # the same house under other ids  # fmt: skip
    a, b = class_ids(GRAPH), class_ids(shifted)
    assert sorted(a.forward) == sorted(int(n["id"]) for n in GRAPH["nodes"])
    assert len(set(a.forward.values())) == len(a.forward) and max(a.forward.values()) < NUMBER_TOKENS
    assert a.forward[IDS["fridge"]] == b.forward[IDS["fridge"] + 500]  # a class's first object: one token in every house
    line = f"[PUTIN] <milk> ({IDS['milk']}) <fridge> ({IDS['fridge']})"
    assert a.back(a.text(line)) == line and a.text(line) != line
    shuffled = {class_ids(GRAPH, np.random.default_rng(s)).forward[IDS["fridge"]] for s in range(5)}
    assert shuffled == {a.forward[IDS["fridge"]]}  # one fridge: shuffling ranks cannot move it


def test_every_class_a_scene_can_hold_has_an_id_block_below_the_single_tokens():
    from embodied.scene.catalog import FIXTURE_CLASSES, PROP_CLASSES
    from embodied.scene.spec import ROOM_CLASSES

    missing = {*FIXTURE_CLASSES, *PROP_CLASSES, *ROOM_CLASSES, "floor", "door", "character"} - set(ID_CLASSES)
    assert not missing, f"append {sorted(missing)} to planner.lm.id_schemes.ID_CLASSES (never insert: trained models know the blocks)"
    assert len(set(ID_CLASSES)) == len(ID_CLASSES) and 1 + len(ID_CLASSES) * PER_CLASS <= LABELS


def test_a_checkpoint_reads_ids_through_the_class_table_it_records():
    table = tuple(reversed(ID_CLASSES))
    ours, theirs = class_ids(GRAPH), class_ids(GRAPH, classes=classes_of({"id_classes": list(table)}))
    assert ours.forward[IDS["fridge"]] != theirs.forward[IDS["fridge"]]
    assert classes_of({}) == ID_CLASSES  # checkpoints from before the table was recorded: the order they were trained with


def _with_second_cup_in_second_cabinet(graph: dict) -> tuple[dict, int, int]:
    """`graph` plus a cup inside a second kitchen cabinet, both with ids above every other node's."""
    cup, cabinet = 900, 901
    nodes = {n["class_name"]: n for n in graph["nodes"]}
    extra = [{**nodes["cup"], "id": cup}, {**nodes["kitchencabinet"], "id": cabinet}]
    edges = [{"from_id": cup, "to_id": cabinet, "relation_type": "INSIDE"},
             {"from_id": cup, "to_id": IDS["room"], "relation_type": "INSIDE"},  # after its host: the room is no host
             {"from_id": cabinet, "to_id": IDS["room"], "relation_type": "INSIDE"}]  # fmt: skip
    return {**graph, "nodes": [*graph["nodes"], *extra], "edges": [*graph["edges"], *edges]}, cup, cabinet


def test_mention_ids_rank_the_named_object_and_its_host_first_in_their_class():
    graph, cup, cabinet = _with_second_cup_in_second_cabinet(GRAPH)
    words = ("Tidy up", f"Put the cup ({cup}) on the table.")
    assert mentioned(graph, *words) == (cup, cabinet)  # the named cup, then what it is inside
    by_class = class_ids(graph)  # id order: the other cup and cabinet come first
    for rng in (None, *(np.random.default_rng(s) for s in range(4))):
        ids = model_ids(IdScheme.MENTION, graph, rng, words)
        assert ids.forward[cup] == by_class.forward[IDS["cup"]] and ids.forward[cabinet] == by_class.forward[IDS["cabinet"]]
        assert sorted(ids.forward.values()) == sorted(by_class.forward.values())  # the same ids, only the ranks moved
    line = f"[GRAB] <cup> ({cup})"
    assert ids.back(ids.text(line)) == line
    assert model_ids(IdScheme.MENTION, graph, None, ("no ids here",)).forward == by_class.forward
    assert model_ids(IdScheme.RAW, graph) is None


def test_a_class_scheme_planner_learns_in_class_ids_and_writes_the_scenes_own(tokenizer, tmp_path):
    """Trained only on the plan in class ids, the planner gives back the expert plan in scene ids."""
    model = build_model(TINY, tokenizer, seed=0)
    batch = next(Batcher([_example()] * 4, tokenizer, 4, relabel_p=0.0, history=3, seed=0, scheme=IdScheme.CLASS).epoch())
    _fit(model, batch, steps=200)
    save_checkpoint(tmp_path, model.eval(), tokenizer, {"stage": "test", "ids": IdScheme.CLASS.value})
    planner = make_planner("supervised", PlannerOptions(checkpoint=str(tmp_path)))
    task = kitchen_task()
    assert planner.scheme is IdScheme.CLASS
    assert planner.plan(PlannerInput(task.id, task.title, task.description, "", GRAPH)) == list(PLAN)


def test_batches_put_the_loss_on_the_target_only(tokenizer):
    enc = encode(_example(), tokenizer, history=3)
    batch = collate([enc, encode(_example(draft=PLAN), tokenizer, 3)], tokenizer.pad_id)
    labels = batch["labels"][0]
    assert (labels[: enc.prompt_length] == IGNORE).all() and (labels[enc.prompt_length : len(enc.ids)] != IGNORE).all()
    assert batch["attention_mask"][0].sum() == len(enc.ids) and (batch["labels"][0, len(enc.ids) :] == IGNORE).all()


def test_a_tiny_model_learns_a_tiny_batch_and_the_same_seed_gives_the_same_weights(tokenizer):
    a, b = build_model(TINY, tokenizer, seed=3), build_model(TINY, tokenizer, seed=3)
    assert all(torch.equal(p, q) for p, q in zip(a.parameters(), b.parameters(), strict=True))
    batch = next(Batcher([_example()] * 4, tokenizer, 4, relabel_p=0.0, history=3, seed=0).epoch())
    first = float(a(**batch).loss.detach())
    _fit(a, batch, steps=40)
    assert float(a(**batch).loss.detach()) < 0.3 * first


def test_id_accuracy_counts_the_ids_a_model_gets_right_after_their_class(tokenizer):
    """`validate`'s id accuracy: near chance for a fresh model, 1.0 once it has learnt the plan."""
    from planner.training.supervised import TrainConfig, validate

    cfg = TrainConfig(relabel=0.0, ids=IdScheme.RAW, batch_size=4)
    model = build_model(TINY, tokenizer, seed=0)
    before = validate(model, [_example()] * 4, tokenizer, cfg)
    _fit(model, next(Batcher([_example()] * 4, tokenizer, 4, relabel_p=0.0, history=3, seed=0).epoch()), steps=200)
    after = validate(model, [_example()] * 4, tokenizer, cfg)
    assert before.id_accuracy < 0.5 and after.id_accuracy == 1.0 and after.loss < before.loss


def test_checkpoints_round_trip(tokenizer, tmp_path):
    model = build_model(TINY, tokenizer, seed=0).eval()
    save_checkpoint(tmp_path, model, tokenizer, {"stage": "test"})
    loaded, tok, manifest = load_checkpoint(tmp_path)
    ids = torch.tensor([tokenizer.encode(target_text(PLAN))])
    before, after = model(input_ids=ids).logits, loaded(input_ids=ids).logits
    assert torch.allclose(before, after, atol=1e-2) and not torch.equal(before, after)  # stored in float16, run in float32
    assert next(loaded.parameters()).dtype == torch.float32 and (before.argmax(-1) == after.argmax(-1)).all()
    assert tok.vocab_size == tokenizer.vocab_size and manifest["stage"] == "test" and len(checkpoint_hash(tmp_path)) == 16
    with pytest.raises(ValueError, match="not a checkpoint"):
        load_checkpoint(tmp_path / "nowhere")


def test_constrained_decoding_writes_only_the_scenes_objects(tokenizer):
    model = build_model(TINY, tokenizer, seed=1).eval()  # untrained: it would write anything
    grammar = PlanGrammar(tokenizer, GRAPH)
    prefix = PrefixCache(model, [tokenizer.bos_id, *tokenizer.encode(_example().prompt(3))])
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
    tokens = [tokenizer.bos_id, *tokenizer.encode(_example().prompt(3))]
    cut = len(tokens) // 2
    short, whole = PrefixCache(model, tokens[:cut]), PrefixCache(model, tokens)
    assert torch.allclose(whole.prefix_logits[:cut], short.prefix_logits, atol=1e-4)  # causal: the head does not see the tail
    decode(whole, tokenizer.encode("[walk]"), tokenizer, None, max_new=5)  # a continuation, which shorten drops too
    whole.shorten(cut)
    assert whole.length == cut and whole.cache.get_seq_length() == cut and torch.allclose(whole.last_logits, short.last_logits, atol=1e-4)
    assert decode(whole, [], tokenizer, None, max_new=30).tokens == decode(short, [], tokenizer, None, max_new=30).tokens


def test_the_supervised_planner_plans_from_a_checkpoint(tokenizer, tmp_path):
    model = build_model(TINY, tokenizer, seed=0)
    save_checkpoint(tmp_path, model, tokenizer, {"stage": "test"})
    planner = make_planner("supervised", PlannerOptions(checkpoint=str(tmp_path)))
    task = kitchen_task()
    inp = PlannerInput(task.id, task.title, task.description, "", GRAPH)
    lines = planner.plan(inp)
    assert isinstance(lines, list) and planner.last_trace.inner_iterations == 1
    assert planner.last_trace.generated_tokens > 0 and planner.checkpoint_hash == checkpoint_hash(tmp_path)


def test_training_runs_end_to_end_and_repeats_itself(tmp_path):
    """`train_supervised` on one house: a checkpoint with manifest and loss curve, loss falling,
    and the same seed giving the same weights."""
    from planner.training.procedural_tasks import TrainingData
    from planner.training.supervised import TrainConfig, train_supervised

    data = TrainingData(scenes=(0,), validation_scenes=(1,), tasks_per_pair=1, cache_dir=str(tmp_path / "data"))
    cfg = TrainConfig(out=str(tmp_path / "a"), data=data, model=TINY, epochs=3, batch_size=4, warmup_steps=2, eval_every=5, threads=1)
    out = train_supervised(cfg, progress=False)
    for name in ("model.safetensors", "tokenizer.json", "manifest.json", "loss.png", "loss.json"):
        assert (out / name).is_file(), name
    import json

    log, manifest = json.loads((out / "loss.json").read_text()), json.loads((out / "manifest.json").read_text())
    assert np.mean(log["loss"][-3:]) < np.mean(log["loss"][:3])
    assert len(log["val_id_accuracy"]) == len(log["val_loss"]) and all(0 <= a <= 1 for a in log["val_id_accuracy"])
    assert manifest["data"]["held_out_houses_excluded"] and manifest["config"]["seed"] == 0
    again = train_supervised(TrainConfig(**{**cfg.__dict__, "out": str(tmp_path / "b")}), progress=False)
    assert checkpoint_hash(out) == checkpoint_hash(again)
    from dataclasses import replace

    from planner.training.supervised import continued

    more = train_supervised(replace(continued(cfg, str(out)), out=str(tmp_path / "c"), epochs=1, warmup_steps=1), progress=False)
    second = json.loads((more / "manifest.json").read_text())
    assert second["init"]["path"] == str(out) and second["config"]["object_order"] and manifest["id_classes"] == second["id_classes"]
    assert (more / "tokenizer.json").read_text() == (out / "tokenizer.json").read_text()  # the first stage's tokenizer goes on
    assert checkpoint_hash(more) != checkpoint_hash(out)


def test_training_refuses_held_out_houses():
    from planner.training.procedural_tasks import TrainingData

    with pytest.raises(ValueError, match="held out"):
        TrainingData(scenes=(0, 101)).check()


def test_the_equilibrium_planner_iterates_to_a_fixed_point_or_its_cap(tokenizer, tmp_path):
    """Trained to copy its draft (target = the draft it is given), the model's map has the draft as
    a fixed point: the inner loop stops after the draft repeats. Re-solving starts from the last
    equilibrium, and `max_iters` caps an inner loop that does not settle."""
    model = build_model(TINY, tokenizer, seed=0)
    examples = [_example(draft=PLAN, feedback=("it failed",))] * 8  # draft -> the same plan: x* = PLAN is a fixed point
    batch = next(Batcher(examples, tokenizer, 8, relabel_p=0.0, history=3, seed=0).epoch())
    _fit(model, batch, steps=200)  # 100 were enough only by luck of the vocabulary (the catalog's class names are in it)
    save_checkpoint(tmp_path, model, tokenizer, {"stage": "test"})
    task = kitchen_task()
    inp = PlannerInput(task.id, task.title, task.description, "", GRAPH, previous_plans=(PLAN,), feedback=("it failed",))
    planner = make_planner("equilibrium", PlannerOptions(checkpoint=str(tmp_path), max_iters=5))
    assert planner.plan(inp) == list(PLAN)
    trace = planner.last_trace
    assert trace.converged and trace.drafts[-1] == trace.drafts[-2] == PLAN and trace.inner_iterations <= 5
    capped = make_planner("equilibrium", PlannerOptions(checkpoint=str(tmp_path), max_iters=1))
    capped.plan(inp)
    assert capped.last_trace.inner_iterations == 1 and not capped.last_trace.converged


def test_a_cycling_inner_loop_stops_at_the_repeat_and_returns_the_plan_the_cap_would_end_on(tokenizer, tmp_path):
    """Greedy drafts are a function of the draft before them, so a draft seen before means a cycle:
    the solve stops there, having decoded less, with the plan that iterating to `max_iters` gives."""
    save_checkpoint(tmp_path, build_model(TINY, tokenizer, seed=0), tokenizer, {"stage": "test"})
    task = kitchen_task()
    plans = [PLAN[:k] for k in range(1, len(PLAN) + 1)]
    maps = ({0: 1, 1: 2, 2: 1}, {0: 1, 1: 2, 2: 3, 3: 1}, {0: 0}, {0: 1, 1: 0}, {0: 1, 1: 2, 2: 2})  # cycles of 2, 3; fixed points
    for step in maps:
        for cap in (2, 3, 4, 7, 20):
            planner = make_planner("equilibrium", PlannerOptions(checkpoint=str(tmp_path), max_iters=cap))
            decoded = []

            def draft(ctx, previous, top_k=None, rng=None, step=step, decoded=decoded):
                decoded.append(previous)
                return plans[step[plans.index(previous)]], 1, 1

            planner.draft = draft
            inp = PlannerInput(task.id, task.title, task.description, "", GRAPH, previous_plans=(plans[0],), feedback=("a",))
            brute, x = [plans[0]], plans[0]
            for _ in range(cap - 1):  # the loop without the shortcut
                x = plans[step[plans.index(x)]]
                brute.append(x)
                if brute[-1] == brute[-2]:
                    break
            assert planner.plan(inp) == list(brute[-1]), (step, cap)
            trace = planner.last_trace
            repeat = next((i for i in range(1, len(brute)) if brute[i] in brute[: i - 1]), None)  # a cycle longer than 1
            assert trace.converged == (len(brute) > 1 and brute[-1] == brute[-2])
            assert len(decoded) == (repeat if repeat is not None else len(brute) - 1)
            assert trace.cycle == (0 if repeat is None else repeat - brute.index(brute[repeat]))


@pytest.mark.parametrize("name", ["supervised", "self-refine", "equilibrium"])
def test_a_plan_already_tried_is_solved_again_from_a_sampled_draft_up_to_restarts(name, tokenizer, tmp_path):
    """With `restarts`, a solution that repeats a tried plan (or is empty) is solved again from a sampled `Null` draft until
    it is new or the restarts run out; the trace keeps every draft and counts the restarts; a new plan is never re-solved."""
    save_checkpoint(tmp_path, build_model(TINY, tokenizer, seed=0), tokenizer, {"stage": "test"})
    task = kitchen_task()
    other = PLAN[:-1]
    inp = PlannerInput(task.id, task.title, task.description, "", GRAPH, previous_plans=(other, PLAN), feedback=("a", "b"))
    cases = ((3, (PLAN, other, PLAN[:1]), PLAN[:1], 2), (1, (PLAN, other), other, 1), (0, (PLAN,), PLAN, 0),
             (3, (PLAN[:2],), PLAN[:2], 0), (3, ((), PLAN[:2]), PLAN[:2], 1))  # fmt: skip
    for restarts, answers, want, restarted in cases:
        planner = make_planner(name, PlannerOptions(checkpoint=str(tmp_path), restarts=restarts))
        calls = []

        def solve(ctx, start, sampled, answers=answers, calls=calls):
            calls.append((start, sampled))
            return PlanTrace((answers[len(calls) - 1],), True, 2, 5)

        planner.solve = solve
        assert planner.plan(inp) == list(want)
        assert calls[0] == (PLAN, False) and all(c == (None, True) for c in calls[1:]) and len(calls) == restarted + 1
        trace = planner.last_trace
        assert trace.restarts == restarted and trace.drafts == answers[: restarted + 1] and trace.forward_passes == 2 * (restarted + 1)
        assert trace.to_json()["restarts"] == restarted


@pytest.mark.parametrize(("name", "from_last_plan"), [("supervised", False), ("self-refine", True)])
def test_self_refine_drafts_from_its_last_plan_and_supervised_from_null(name, from_last_plan, tokenizer, tmp_path):
    save_checkpoint(tmp_path, build_model(TINY, tokenizer, seed=0), tokenizer, {"stage": "test"})
    planner = make_planner(name, PlannerOptions(checkpoint=str(tmp_path)))
    seen = []
    planner.draft = lambda ctx, previous, top_k=None, rng=None: seen.append((previous, top_k)) or (PLAN[:1], 3, 4)
    ctx = planner.prefix(PlannerInput("t", "Put the apple away", "d", "", GRAPH))
    trace = planner.solve(ctx, PLAN, sampled=False)
    planner.solve(ctx, PLAN, sampled=True)
    assert seen == [(PLAN if from_last_plan else None, None), (None, 10)]  # a sampled draft always starts from Null
    assert trace.drafts == (PLAN[:1],) and trace.forward_passes == 4 and not trace.converged


def test_batched_decoding_writes_what_one_at_a_time_decoding_writes(tokenizer):
    """Left-padded prompts of different lengths, each under its own grammar, give token for token
    the greedy continuation `decode` gives each alone."""
    from planner.lm.batch_decoding import decode_batch

    model = build_model(TINY, tokenizer, seed=2).eval()
    prompts = [[tokenizer.bos_id, *tokenizer.encode(_example(feedback=fb).prompt(3))] for fb in ((), ("a",), ("one two three four",))]
    grammars = [PlanGrammar(tokenizer, GRAPH), None, PlanGrammar(tokenizer, GRAPH)]
    batched = decode_batch(model, tokenizer, prompts, grammars, max_new=25)
    for prompt, grammar, got in zip(prompts, grammars, batched, strict=True):
        alone = decode(PrefixCache(model, prompt), [], tokenizer, grammar, max_new=25)
        assert got.tokens == alone.tokens


def test_symbolic_feedback_is_the_executors_own_sentence():

    task = kitchen_task()
    ex = _example(goal=tuple((g.relation, g.node, g.target) for g in task.goal))
    assert ex.outcome(PLAN).sentence is None
    missing_grab = [line for line in PLAN if not line.startswith("[GRAB]")]
    assert "is not holding" in ex.outcome(missing_grab).sentence
    assert "not a script line" in ex.outcome(["grab the apple"]).sentence
    assert ex.outcome(PLAN[:-1]).sentence.startswith("The script ran to the end, but the task is not done")


def test_equilibrium_rounds_run_end_to_end(tmp_path):
    """Two tiny rounds from a tiny supervised model: a checkpoint, a record per round, and every
    (plan, feedback) pair the rounds saw, worded as the executor words it."""
    import json

    from planner.training.equilibrium_rounds import EquilibriumConfig, train_equilibrium
    from planner.training.procedural_tasks import TrainingData
    from planner.training.supervised import TrainConfig, train_supervised

    data = TrainingData(scenes=(0,), validation_scenes=(1,), tasks_per_pair=1, cache_dir=str(tmp_path / "data"))
    init = train_supervised(TrainConfig(out=str(tmp_path / "sup"), data=data, model=TINY, epochs=1, batch_size=4, warmup_steps=2,
                                        eval_every=100, threads=1), progress=False)  # fmt: skip
    cfg = EquilibriumConfig(init=str(init), out=str(tmp_path / "eq"), data=data, rounds=2, tasks_per_round=4, max_iters=2, depth=2,
                            batch_size=4, solve_batch=4, threads=1)  # fmt: skip
    out = train_equilibrium(cfg, progress=False)
    rounds = json.loads((out / "rounds.json").read_text())
    assert [r["round"] for r in rounds] == [0, 1] and all(r["solved"] == 4 and r["trained_on"] >= r["examples"] for r in rounds)
    assert all(1 <= r["mean_iterations"] <= 2 for r in rounds)
    pairs = [json.loads(line) for line in (out / "world_model_pairs.jsonl").read_text().splitlines()]
    examples = {e.task_id: e for e in data.examples("train")}
    assert len(pairs) >= 8 and all(p["feedback"] == examples[p["task_id"]].outcome(p["plan"]).sentence for p in pairs if p["depth"] == 0)
    loaded, _, manifest = load_checkpoint(out)
    assert manifest["stage"] == "equilibrium" and manifest["init"]["path"] == str(init)


def test_round_examples_keep_a_working_equilibrium_and_teach_the_expert_plan_where_it_fails(monkeypatch):
    """A solution that reaches the goal is the target of its iterates (a working plan is kept, not rewritten
    into the expert's); a failing one is taught the expert plan, with and without the executor's sentence
    (only with it when blind repairs are off)."""
    from planner.training import equilibrium_rounds
    from planner.training.equilibria import Solution
    from planner.training.equilibrium_rounds import EquilibriumConfig, round_examples

    task = kitchen_task()
    goal = tuple((g.relation, g.node, g.target) for g in task.goal)
    working = (f"[WALK] <kitchencabinet> ({IDS['cabinet']})", *PLAN)  # another plan that reaches the goal
    failing = PLAN[:-1]  # never puts the apple in
    tasks = [_example(goal=goal), replace_(_example(goal=goal), task_id="other")]
    assert tasks[0].outcome(working).sentence is None and tasks[0].outcome(failing).sentence is not None
    answers = {tasks[0].task_id: (failing, working), tasks[1].task_id: (working, failing)}

    def solve(model, tok, examples, *args, **kw):
        return [Solution(e, answers[e.task_id], True) for e in examples]

    monkeypatch.setattr(equilibrium_rounds, "solve", solve)
    for keep in (True, False):
        examples, _ = round_examples(None, None, tasks, EquilibriumConfig(depth=1, keep_working=keep, blind_repairs=True), [])
        first = [e for e in examples if e.task_id == tasks[0].task_id]
        second = [e for e in examples if e.task_id == "other"]
        assert {e.draft for e in first} == {failing, working} and all(e.target == (working if keep else PLAN) for e in first)
        assert all(e.target == PLAN for e in second) and any(e.feedback for e in second) and not any(e.feedback for e in first)
        assert any(not e.feedback for e in second)  # the paper's blind repair: the failed iterates without the sentence
    # Without blind repairs, a failing solution teaches only (its equilibrium + the executor's sentence) -> the expert plan.
    examples, _ = round_examples(None, None, tasks, EquilibriumConfig(depth=1, keep_working=True, blind_repairs=False), [])
    second = [e for e in examples if e.task_id == "other"]
    assert [(e.draft, e.target) for e in second] == [(failing, PLAN)] and second[0].feedback == (tasks[1].outcome(failing).sentence,)
    assert {e.draft for e in examples if e.task_id == tasks[0].task_id} == {failing, working}


def test_the_feedback_bench_follows_each_task_until_it_succeeds_repeats_itself_or_runs_out(monkeypatch):
    """`bench feedback`'s outer loop: solved first, solved after one correction (the sentence reached the next solve),
    a repeat after feedback, and one still failing when the corrections run out; then its figures."""
    from embodied.bench.feedback_bench import FeedbackBenchConfig, outer_loops, score
    from planner.training import equilibria
    from planner.training.equilibria import Solution

    task = kitchen_task()
    goal = tuple((g.relation, g.node, g.target) for g in task.goal)
    bad, worse = PLAN[:-1], PLAN[:-2]
    answers = {"first": (PLAN,), "fixed": (bad, PLAN), "repeats": (bad, bad), "never": (bad, worse, bad)}
    tasks = [replace_(_example(goal=goal), task_id=name) for name in answers]
    seen = []

    def solve(model, tok, examples, *args, **kw):
        seen.extend(examples)
        return [Solution(e, (answers[e.task_id][len(e.feedback)],), True) for e in examples]

    monkeypatch.setattr(equilibria, "solve", solve)
    loops = {x.task_id: x for x in outer_loops(None, None, tasks, FeedbackBenchConfig(corrections=2), IdScheme.RAW)}
    assert (loops["first"].solved_at, loops["fixed"].solved_at, loops["repeats"].solved_at, loops["never"].solved_at) == (0, 1, None, None)
    assert loops["repeats"].repeated and not loops["never"].repeated
    assert all(e.draft == bad and len(e.feedback) == 1 for e in seen if e.task_id == "fixed" and e.feedback)
    figures = score(list(loops.values()), 2)
    assert figures["sr_first_solve"] == 0.25 and figures["sr_within_corrections"] == 0.5
    assert (figures["failures_after_first_solve"], figures["ended_on_a_repeat"], figures["solved_by_feedback"]) == (3, 1, 1)


def test_the_committed_checkpoints_load_fit_their_budget_and_say_how_they_were_made():
    from planner.lm.id_schemes import scheme_of
    from planner.lm.planners import CHECKPOINTS

    folders = {name: CHECKPOINTS / name for name in ("planner-supervised", "planner-equilibrium", "world-model")}
    assert sum(f.stat().st_size for d in folders.values() for f in d.iterdir()) <= 20_000_000
    manifests = {}
    for name, folder in folders.items():
        model, tok, manifests[name] = load_checkpoint(folder)
        assert scheme_of(manifests[name]) is not IdScheme.RAW and manifests[name]["versions"]["torch"] and "seed" in manifests[name]
    # the rounds keep the ids they start from
    assert scheme_of(manifests["planner-equilibrium"]) is scheme_of(manifests["planner-supervised"])
    assert manifests["planner-equilibrium"]["init"]["manifest"]["stage"] == "supervised"
    assert manifests["world-model"]["kind"] == "world_model" and manifests["planner-supervised"]["stage"] == "supervised"


def test_draft_examples_keep_the_target_and_carry_the_executors_sentence():
    from planner.training.drafts import DraftKind, DraftMix, with_draft

    task = kitchen_task()
    ex = _example(goal=tuple((g.relation, g.node, g.target) for g in task.goal))
    rng = np.random.default_rng(0)
    assert with_draft(ex, DraftKind.IDENTITY, rng).draft == PLAN
    changed = 0
    for _ in range(10):
        repair = with_draft(ex, DraftKind.REPAIR, rng)
        assert repair.target == PLAN and repair.feedback == ()
        assert repair.draft == PLAN or ex.outcome(repair.draft).sentence is not None  # a draft that works is kept as it is
        told = with_draft(ex, DraftKind.REPAIR_WITH_FEEDBACK, rng)
        assert told.target == PLAN and (told.draft == PLAN or told.feedback == (ex.outcome(told.draft).sentence,))
        changed += (repair.draft != PLAN) + (told.draft != PLAN)
    assert changed >= 10  # most corruptions of a short plan break it
    assert all(DraftMix(share=0.0)(ex, rng) is ex for _ in range(20))
    assert all(DraftMix(share=1.0)(ex, rng).draft is not None for _ in range(20))
    with pytest.raises(ValueError, match="share"):
        DraftMix(share=1.5)


def test_a_model_trained_with_identity_drafts_has_the_expert_plan_as_a_fixed_point(tokenizer):
    """Shown the expert plan as its draft, the model writes it again: the inner loop stops at once."""
    from planner.training.drafts import DraftKind, DraftMix
    from planner.training.equilibria import solve

    model = build_model(TINY, tokenizer, seed=0)
    mix = DraftMix(share=0.5, kinds=(DraftKind.IDENTITY,))
    batch = next(Batcher([_example()] * 8, tokenizer, 8, relabel_p=0.0, history=3, seed=0, augment=mix).epoch())
    walks = (batch["input_ids"] == tokenizer.id_of("[walk]")).sum(dim=1).tolist()
    assert len(set(walks)) == 2  # rows with the plan as their draft, and rows with a Null draft
    _fit(model, batch, steps=200)
    (solution,) = solve(model.eval(), tokenizer, [_example(draft=PLAN)], max_iters=5, history=3, progress=False)
    assert solution.converged and solution.drafts == (PLAN, PLAN)
