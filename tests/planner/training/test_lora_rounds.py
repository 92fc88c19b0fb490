"""LoRA beyond the supervised stage: the equilibrium rounds on a supervised adapter, and the world
model (tiny random Hugging Face models, two training houses)."""

import json

import pytest
import torch
from transformers.utils import logging as hf_logging

from embodied.errors import UsageError
from embodied.state.declared import declared_state
from planner.base import PlannerInput, PlannerOptions
from planner.lm.hf_world_model import HFWorldModel, world_model_ids
from planner.lm.planners import EquilibriumPlanner
from planner.lm.prompt_frame import chat_frame
from planner.lm.roles import Role
from planner.training.examples import IGNORE, Example
from planner.training.lora import LoraTrainConfig, example_tokens, train_lora
from planner.training.lora_rounds import LoraRoundsConfig, train_lora_rounds
from planner.training.procedural_tasks import TrainingData
from planner.training.world_model import WorldModelConfig, outcome_example, train_world_model_lora
from planner.world_models import make_world_model
from tests.support.kitchen import SPEC, kitchen_task
from tests.support.tiny_hf import save_tiny_model

hf_logging.disable_progress_bar()


@pytest.fixture(scope="module")
def base(tmp_path_factory):
    return str(save_tiny_model(tmp_path_factory.mktemp("llama"), "llama"))


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    return TrainingData(scenes=(0,), validation_scenes=(1,), tasks_per_pair=1, curriculum_per_house=0,
                        cache_dir=str(tmp_path_factory.mktemp("data")))  # fmt: skip


def _kitchen_example() -> Example:
    task = kitchen_task()
    return Example(task.id, task.title, task.description, declared_state(SPEC).to_graph(), tuple(task.expert_plan),
                   goal=tuple((g.relation, g.node, g.target) for g in task.goal))  # fmt: skip


def test_the_rounds_train_the_supervised_adapter_on_the_planners_own_equilibria(base, data, tmp_path):
    init = train_lora(LoraTrainConfig(model=base, out=str(tmp_path / "sup"), max_examples=4, epochs=1, batch_size=2, data=data),
                      progress=False)  # fmt: skip
    cfg = LoraRoundsConfig(model=base, init=str(init), out=str(tmp_path / "eq"), data=data, rounds=2, tasks_per_round=2, max_iters=2,
                           depth=2, batch_size=2)  # fmt: skip
    out = train_lora_rounds(cfg, progress=False)
    rounds = json.loads((out / "rounds.json").read_text())
    assert [r["round"] for r in rounds] == [0, 1] and all(r["solved"] == 2 and r["trained_on"] >= r["examples"] for r in rounds)
    assert all(1 <= r["mean_iterations"] <= 2 for r in rounds)
    examples = {e.task_id: e for e in data.examples("train")}
    pairs = [json.loads(line) for line in (out / "world_model_pairs.jsonl").read_text().splitlines()]
    assert len(pairs) >= 4 and all(p["feedback"] == examples[p["task_id"]].outcome(p["plan"]).sentence for p in pairs if p["depth"] == 0)
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["stage"] == "equilibrium" and manifest["init"] == str(init) and manifest["base_model"] == base
    assert manifest["steps"] == sum(int(torch.tensor(r["trained_on"] / 2).ceil()) for r in rounds)
    # the rounds went on training the supervised adapter, and the planner loads what they wrote
    assert (out / "adapter_model.safetensors").read_bytes() != (init / "adapter_model.safetensors").read_bytes()
    task = kitchen_task()
    state = declared_state(SPEC)
    planner = EquilibriumPlanner(PlannerOptions(model=base, lora=str(out), max_iters=3))
    assert isinstance(planner.plan(PlannerInput(task.id, task.title, task.description, state.describe(), state.to_graph())), list)


def test_the_rounds_refuse_an_adapter_of_another_model(base, data, tmp_path):
    other = str(save_tiny_model(tmp_path / "other", "gpt2"))
    init = train_lora(LoraTrainConfig(model=other, out=str(tmp_path / "sup"), epochs=1), [_kitchen_example()], progress=False)
    with pytest.raises(UsageError, match="adapts"):
        train_lora_rounds(LoraRoundsConfig(model=base, init=str(init), out=str(tmp_path / "eq"), data=data), progress=False)
    with pytest.raises(UsageError, match="not an adapter folder"):
        train_lora_rounds(LoraRoundsConfig(model=base, init=str(tmp_path), out=str(tmp_path / "eq"), data=data), progress=False)


def test_a_world_model_example_is_read_as_the_hf_world_model_reads_it(base):
    example = _kitchen_example()
    failing = example.target[:-1]
    wm = outcome_example(example, failing, example.outcome(failing), Role.WORLD_MODEL)
    model = HFWorldModel(base)
    prefix, after = world_model_ids(model.tok, model.frame, example.title, example.description, example.graph, failing)
    ids, labels = example_tokens(wm, model.tok, chat_frame(model.tok.hf), 3)
    assert ids[: len(prefix) + len(after)] == prefix + after and all(x == IGNORE for x in labels[: len(prefix) + len(after)])
    written, _ = model.tok.decode_lines(ids[len(prefix) + len(after) :])
    assert written == [wm.target[0], wm.target[1]] and wm.target[1] == example.outcome(failing).sentence
    with pytest.raises(ValueError, match="roles planner and world_model"):
        example_tokens(outcome_example(example, failing, example.outcome(failing), Role.STEP_WORLD_MODEL), model.tok, model.frame, 3)


def test_a_world_model_adapter_learns_an_outcome(base, tmp_path):
    example = _kitchen_example()
    # the expert plan, judged a success: a failure's sentence is a hundred characters a 32-wide model learns slowly
    wm = outcome_example(example, example.target, example.outcome(example.target), Role.WORLD_MODEL)
    cfg = LoraTrainConfig(model=base, out=str(tmp_path / "wm"), epochs=40, batch_size=2, lr=3e-2, warmup_steps=2)
    manifest = json.loads((train_lora(cfg, [wm] * 2, progress=False, stage="world-model") / "manifest.json").read_text())
    assert manifest["final_loss"] < manifest["first_loss"] - 0.3, (manifest["first_loss"], manifest["final_loss"])


def test_a_world_model_adapter_trains_on_labelled_plans_and_judges_through_its_folder(base, data, tmp_path):
    out = tmp_path / "wm"
    cfg = LoraTrainConfig(model=base, out=str(out), max_examples=4, epochs=1, batch_size=2)
    train_world_model_lora(cfg, WorldModelConfig(data=data), progress=False)
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["stage"] == "world-model" and manifest["examples"] == 4 and manifest["data"]["corruptions_per_plan"] == 2
    assert manifest["data"]["examples"] > 4  # the labelled plans the four were drawn from
    judged = make_world_model(str(out))
    assert isinstance(judged, HFWorldModel) and judged.checkpoint_hash != HFWorldModel(base).checkpoint_hash
    prefix, after = world_model_ids(judged.tok, judged.frame, "Task", "Do it.", _kitchen_example().graph, ["[WALK] <kitchen> (1)"])
    with torch.no_grad():
        assert not torch.allclose(judged.model(torch.tensor([prefix + after])).logits,
                                  HFWorldModel(base).model(torch.tensor([prefix + after])).logits)  # fmt: skip
    (out / "manifest.json").write_text(json.dumps({**manifest, "stage": "supervised"}))
    with pytest.raises(UsageError, match="not a world model's"):
        make_world_model(str(out))


@pytest.mark.parametrize(
    ("argv", "said"),
    [
        (["train", "all"], "one stage at a time"),
        (["train", "supervised", "--init", "runs/train/lora"], "and --init, except for planner"),
        (["train", "planner", "--init", "."], "is not an adapter folder"),
        (["train", "planner", "--tasks-per-round", "0"], "--tasks-per-round must be 1 or more, not 0"),
        (["train", "planner", "--max-examples", "64"], "not --epochs or --max-examples"),
    ],
)
def test_the_lora_commands_refuse_bad_input_in_one_line(base, argv, said, tmp_path, capsys):
    from embodied.cli import main

    assert main([*argv, "--model", base, "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert said in err and len(err.splitlines()) == 1 and not (tmp_path / "out").exists()
