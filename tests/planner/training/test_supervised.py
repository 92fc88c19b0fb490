"""Supervised training on tiny configs: batches, a loss that falls, id accuracy, the whole stage
end to end, draft examples, and the houses it refuses."""

import numpy as np
import pytest
import torch

from planner.lm.id_schemes import IdScheme
from planner.lm.model import build_model, checkpoint_hash
from planner.training.examples import IGNORE, Batcher, collate, encode
from tests.support.kitchen import kitchen_task
from tests.support.tiny_lm import PLAN, TINY, fit_steps, tiny_example


def test_batches_put_the_loss_on_the_target_only(tokenizer):
    enc = encode(tiny_example(), tokenizer, history=3)
    batch = collate([enc, encode(tiny_example(draft=PLAN), tokenizer, 3)], tokenizer.pad_id)
    labels = batch["labels"][0]
    assert (labels[: enc.prompt_length] == IGNORE).all() and (labels[enc.prompt_length : len(enc.ids)] != IGNORE).all()
    assert batch["attention_mask"][0].sum() == len(enc.ids) and (batch["labels"][0, len(enc.ids) :] == IGNORE).all()


def test_a_tiny_model_learns_a_tiny_batch_and_the_same_seed_gives_the_same_weights(tokenizer):
    a, b = build_model(TINY, tokenizer, seed=3), build_model(TINY, tokenizer, seed=3)
    assert all(torch.equal(p, q) for p, q in zip(a.parameters(), b.parameters(), strict=True))
    batch = next(Batcher([tiny_example()] * 4, tokenizer, 4, relabel_p=0.0, history=3, seed=0).epoch())
    first = float(a(**batch).loss.detach())
    fit_steps(a, batch, steps=40)
    assert float(a(**batch).loss.detach()) < 0.3 * first


def test_id_accuracy_counts_the_ids_a_model_gets_right_after_their_class(tokenizer):
    """`validate`'s id accuracy: near chance for a fresh model, 1.0 once it has learnt the plan."""
    from planner.training.supervised import TrainConfig, validate

    cfg = TrainConfig(relabel=0.0, ids=IdScheme.RAW, batch_size=4)
    model = build_model(TINY, tokenizer, seed=0)
    before = validate(model, [tiny_example()] * 4, tokenizer, cfg)
    fit_steps(model, next(Batcher([tiny_example()] * 4, tokenizer, 4, relabel_p=0.0, history=3, seed=0).epoch()), steps=200)
    after = validate(model, [tiny_example()] * 4, tokenizer, cfg)
    assert before.id_accuracy < 0.5 and after.id_accuracy == 1.0 and after.loss < before.loss


def test_training_runs_end_to_end_and_repeats_itself(tmp_path):
    """`train_supervised` on one house: a checkpoint with manifest and loss curve, loss falling,
    and the same seed giving the same weights."""
    from planner.training.procedural_tasks import TrainingData
    from planner.training.supervised import TrainConfig, train_supervised

    data = TrainingData(scenes=(0,), validation_scenes=(1,), tasks_per_pair=1, curriculum_per_house=4, cache_dir=str(tmp_path / "data"))
    cfg = TrainConfig(out=str(tmp_path / "a"), data=data, model=TINY, epochs=3, batch_size=4, warmup_steps=2, eval_every=5, threads=1,
                      subwords=50)  # fmt: skip
    out = train_supervised(cfg, progress=False)
    for name in ("model.safetensors", "tokenizer.json", "manifest.json", "loss.png", "loss.json"):
        assert (out / name).is_file(), name
    import json

    log, manifest = json.loads((out / "loss.json").read_text()), json.loads((out / "manifest.json").read_text())
    assert np.mean(log["loss"][-3:]) < np.mean(log["loss"][:3])
    assert len(log["val_id_accuracy"]) == len(log["val_loss"]) and all(0 <= a <= 1 for a in log["val_id_accuracy"])
    assert manifest["data"]["held_out_houses_excluded"] and manifest["config"]["seed"] == 0
    assert manifest["data"]["curriculum"]["tasks"] >= 1 and manifest["validation_unk_rate"] == 0.0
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


def test_draft_examples_keep_the_target_and_carry_the_executors_sentence():
    from planner.training.drafts import DraftKind, DraftMix, with_draft

    task = kitchen_task()
    ex = tiny_example(goal=tuple((g.relation, g.node, g.target) for g in task.goal))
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
    batch = next(Batcher([tiny_example()] * 8, tokenizer, 8, relabel_p=0.0, history=3, seed=0, augment=mix).epoch())
    walks = (batch["input_ids"] == tokenizer.id_of("[walk]")).sum(dim=1).tolist()
    assert len(set(walks)) == 2  # rows with the plan as their draft, and rows with a Null draft
    fit_steps(model, batch, steps=200)
    (solution,) = solve(model.eval(), tokenizer, [tiny_example(draft=PLAN)], max_iters=5, history=3, progress=False)
    assert solution.converged and solution.drafts == (PLAN, PLAN)
