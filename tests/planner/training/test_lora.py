"""LoRA training of a local Hugging Face model as the supervised planner (tiny random Llama and GPT-2)."""

import json

import pytest
import torch
from transformers.utils import logging as hf_logging

from embodied.state.declared import declared_state
from planner.base import PlannerInput, PlannerOptions
from planner.lm.planners import SupervisedPlanner
from planner.lm.text import draft_text
from planner.training.examples import IGNORE, Example
from planner.training.lora import LoraTrainConfig, example_tokens, train_lora
from tests.support.kitchen import SPEC, kitchen_task
from tests.support.tiny_hf import ARCHITECTURES, save_tiny_model

hf_logging.disable_progress_bar()


def _example() -> Example:
    task = kitchen_task()
    return Example(task.id, task.title, task.description, declared_state(SPEC).to_graph(), tuple(task.expert_plan))


def _input() -> PlannerInput:
    task, state = kitchen_task(), declared_state(SPEC)
    return PlannerInput(task.id, task.title, task.description, state.describe(), state.to_graph())


@pytest.fixture(scope="module", params=ARCHITECTURES)
def base(request, tmp_path_factory):
    return str(save_tiny_model(tmp_path_factory.mktemp(request.param), request.param))


def test_training_tokens_are_what_the_planner_reads_at_inference(base):
    planner = SupervisedPlanner(PlannerOptions(model=base))
    ctx = planner.prefix(_input())
    prefix = planner.tok.prefix_ids(planner.frame.before + _prompt_head(planner))
    read = prefix + ctx.header + planner.tok.encode(draft_text(None)) + ctx.suffix
    ids, labels = example_tokens(_example(), planner.tok, planner.frame, 3)
    assert ids[: len(read)] == read and all(x == IGNORE for x in labels[: len(read)])
    assert ctx.cache.length == len(planner.tok.prefix_ids(planner.frame.before + _prompt_head(planner)))
    target = planner.tok.text(ids[len(read) :])
    assert target.startswith(_example().target[0]) and labels[-1] == planner.tok.eos_id


def _prompt_head(planner) -> str:
    from planner.lm.text import prompt_parts

    inp = _input()
    return prompt_parts(inp.title, inp.description, inp.scene_graph, (), 3)[0]


def test_lora_training_lowers_the_loss_and_the_adapter_reloads(base, tmp_path):
    out = tmp_path / "adapter"
    cfg = LoraTrainConfig(model=base, out=str(out), epochs=40, batch_size=2, lr=3e-2, warmup_steps=2)
    train_lora(cfg, [_example()] * 2, progress=False)
    manifest = json.loads((out / "manifest.json").read_text())
    # the first step's loss is the base model's (the adapters start at zero); 40 steps of rank 8 on a 32-wide random model take
    # about 0.5 nats off it
    assert manifest["final_loss"] < manifest["first_loss"] - 0.3, (manifest["first_loss"], manifest["final_loss"])
    assert (out / "adapter_config.json").is_file() and (out / "adapter_model.safetensors").is_file() and (out / "loss.png").is_file()
    assert manifest["trainable_parameters"] > 0 and manifest["seed"] == 0 and manifest["base_model"] == base
    plain, tuned = SupervisedPlanner(PlannerOptions(model=base)), SupervisedPlanner(PlannerOptions(model=base, lora=str(out)))
    ids, _ = example_tokens(_example(), plain.tok, plain.frame, 3)
    with torch.no_grad():
        assert not torch.allclose(plain.model(torch.tensor([ids])).logits, tuned.model(torch.tensor([ids])).logits)
    assert tuned.checkpoint_hash != plain.checkpoint_hash
    assert isinstance(tuned.plan(_input()), list)


def test_the_same_seed_gives_the_same_adapter(base, tmp_path):
    for name in ("a", "b"):
        train_lora(LoraTrainConfig(model=base, out=str(tmp_path / name), epochs=2, batch_size=1), [_example()], progress=False)
    assert (tmp_path / "a" / "adapter_model.safetensors").read_bytes() == (tmp_path / "b" / "adapter_model.safetensors").read_bytes()


def test_qlora_without_cuda_is_refused_in_one_line(base, tmp_path):
    with pytest.raises(ValueError, match="needs a CUDA device"):
        train_lora(LoraTrainConfig(model=base, out=str(tmp_path / "q"), qlora=True), [_example()], progress=False)
