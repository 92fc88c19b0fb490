"""Checkpoints: a tiny model saved and loaded back is the same model; the committed ones load and say how they were made."""

import pytest
import torch

from embodied.errors import UsageError
from planner.lm.id_schemes import IdScheme
from planner.lm.model import CheckpointKind, build_model, checkpoint_hash, load_checkpoint, save_checkpoint
from planner.lm.text import target_text
from tests.support.tiny_lm import PLAN, TINY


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


def test_the_committed_checkpoints_load_fit_their_budget_and_say_how_they_were_made():
    from planner.lm.id_schemes import scheme_of
    from planner.lm.planners import CHECKPOINTS

    folders = {name: CHECKPOINTS / name for name in ("planner-supervised", "planner-equilibrium", "world-model")}
    assert sum(f.stat().st_size for d in folders.values() for f in d.iterdir()) <= 20_000_000
    manifests = {}
    for name, folder in folders.items():
        kind = CheckpointKind.WORLD_MODEL if name == "world-model" else CheckpointKind.PLANNER
        model, tok, manifests[name] = load_checkpoint(folder, kind=kind)
        assert scheme_of(manifests[name]) is not IdScheme.RAW and manifests[name]["versions"]["torch"] and "seed" in manifests[name]
    # the rounds keep the ids they start from
    assert scheme_of(manifests["planner-equilibrium"]) is scheme_of(manifests["planner-supervised"])
    assert manifests["planner-equilibrium"]["init"]["manifest"]["stage"] == "supervised"
    assert manifests["world-model"]["kind"] == "world_model" and manifests["planner-supervised"]["stage"] == "supervised"


def test_a_checkpoint_of_the_other_kind_is_refused_by_name_and_told_where_it_goes(tokenizer, tmp_path):
    save_checkpoint(tmp_path, build_model(TINY, tokenizer, seed=0), tokenizer, {"kind": "world_model"})
    with pytest.raises(UsageError, match="holds a world_model checkpoint, not a planner one; give it to --world-model"):
        load_checkpoint(tmp_path)
    assert load_checkpoint(tmp_path, kind=CheckpointKind.WORLD_MODEL)[2]["kind"] == "world_model"
    (tmp_path / "manifest.json").write_text("{}")  # a Hugging Face checkpoint made elsewhere says no kind: taken as it is
    assert load_checkpoint(tmp_path, kind=CheckpointKind.WORLD_MODEL)[2] == {}


@pytest.mark.parametrize("damage", ["truncated weights", "invalid config", "invalid manifest"])
def test_a_damaged_checkpoint_is_refused_in_one_line(damage, tokenizer, tmp_path):
    save_checkpoint(tmp_path, build_model(TINY, tokenizer, seed=0), tokenizer, {"kind": "planner"})
    if damage == "truncated weights":
        weights = tmp_path / "model.safetensors"
        weights.write_bytes(weights.read_bytes()[:100])
    else:
        (tmp_path / ("config.json" if damage == "invalid config" else "manifest.json")).write_text("{not json")
    with pytest.raises(UsageError, match="damaged checkpoint") as refused:
        load_checkpoint(tmp_path)
    assert "\n" not in str(refused.value) and "embodied train supervised" in str(refused.value)
