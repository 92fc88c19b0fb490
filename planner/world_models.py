"""The world-model registry: name -> factory; a checkpoint folder names a learned world model.

A world model predicts the feedback sentence executing a plan would give (`planner.base.WorldModel`)
so a closed loop (`--feedback wm`, `env+wm`) can refine a plan before it runs. Registered:

- `symbolic`: the symbolic executor run on the scene graph the planner is shown. It words its
  prediction exactly as the executor does (the first failing step's sentence, or the runner's
  unmet-goal sentence) and reads the goal from `PlannerInput.privileged`, so it is the upper
  bound a learned world model is compared with (the "oracle world model" of reports). It knows
  no physics: a skill that fails in MuJoCo (a missed grasp) is predicted to succeed.

- `learned`: the committed learned world model (`assets/checkpoints/world-model`; the name
  episode records give every learned world model). Any other is given by its checkpoint folder
  (`embodied train world-model --out DIR`), loaded by `load_checkpoint`; torch is imported only
  then. A Hugging Face model folder is any causal LM as a world model (`planner.lm.hf_world_model`),
  and a world model's LoRA adapter folder that model with its adapter (its manifest names the base).
  Nothing here imports MuJoCo.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

from embodied.errors import UsageError
from embodied.execution.outcome import plan_outcome
from embodied.paths import ASSETS_DIR
from embodied.state.goals import goal_from_rows
from embodied.state.symbolic import SymbolicState
from planner import plugins
from planner.base import PlannerInput, PlannerOptions, WorldModel
from planner.openai_compatible import OpenAICompatibleWorldModel


class SymbolicWorldModel:
    """The executor's own verdict on a plan, from the state the planner is shown."""

    name = "symbolic"
    reads_privileged = True  # the goal, for the unmet-goal sentence
    checkpoint_hash = None

    def predict(self, inp: PlannerInput, plan: list[str]) -> str | None:
        goal = goal_from_rows(inp.privileged.get("goal", ()))
        return plan_outcome(SymbolicState.from_graph(inp.scene_graph), goal, plan).sentence


def committed_world_model(verdict_bar: float | None = None) -> WorldModel:
    """The committed learned world model (`assets/checkpoints/world-model`), by the name episodes record it under."""
    return load_checkpoint(ASSETS_DIR / "checkpoints" / "world-model", verdict_bar)


WORLD_MODELS: dict[str, Callable[[], WorldModel]] = {
    "symbolic": SymbolicWorldModel,
    "learned": committed_world_model,  # what `LearnedWorldModel.name` records; any other learned one: its folder
}
# World models that read the run's planner options (the server of `--base-url` / `--api-model`).
SERVED_WORLD_MODELS: dict[str, Callable[[PlannerOptions], WorldModel]] = {"openai-compatible": OpenAICompatibleWorldModel}


def load_checkpoint(folder: Path, verdict_bar: float | None = None) -> WorldModel:
    """The learned world model saved in `folder` (`embodied train world-model`); torch is imported
    only here. A folder that holds no checkpoint is refused in one line. `verdict_bar`: the p(`ok`)
    under which it fails a step (`LearnedWorldModel`; None: its likeliest verdict)."""
    from planner.lm.world_model import LearnedWorldModel

    return LearnedWorldModel(folder, verdict_bar)


def is_hf_model_folder(folder: Path) -> bool:
    """A Hugging Face model folder (`save_pretrained` writes `tokenizer_config.json`; the project's
    checkpoints hold their own `tokenizer.json` and a manifest instead)."""
    return (folder / "config.json").is_file() and (folder / "tokenizer_config.json").is_file() and not (folder / "manifest.json").is_file()


def adapter_base(adapter: Path) -> Path:
    """The base model folder of a world model's LoRA adapter (`embodied train world-model --model PATH --lora-r N`)."""
    manifest = json.loads((adapter / "manifest.json").read_text()) if (adapter / "manifest.json").is_file() else {}
    if manifest.get("stage") != "world-model" or not manifest.get("base_model"):
        raise UsageError(f"--world-model {adapter} is an adapter but not a world model's (its manifest names no world-model stage and "
                         "base model); `embodied train world-model --model PATH --lora-r N` writes one")  # fmt: skip
    return Path(manifest["base_model"])


def make_world_model(name_or_checkpoint: str, options: PlannerOptions | None = None) -> WorldModel:
    """A registered world model by name, a learned one from its checkpoint folder, or a plug-in
    (an installed entry point or `package.module:Name`, `planner.plugins`). `options` are the
    run's planner options, which the API world model reads its server from, and a learned world
    model its verdict bar (`PlannerOptions.wm_bar`, refused for any other)."""
    bar = options.wm_bar if options else None
    if name_or_checkpoint == "learned":
        return committed_world_model(bar)
    folder = Path(name_or_checkpoint)
    registered = name_or_checkpoint in WORLD_MODELS or name_or_checkpoint in SERVED_WORLD_MODELS  # a name wins over a folder of that name
    own_checkpoint = not registered and folder.is_dir() and not (is_hf_model_folder(folder) or (folder / "adapter_config.json").is_file())
    if bar is not None and not own_checkpoint:
        raise UsageError(f"--wm-bar applies to a learned step world model (`learned` or its checkpoint folder), not {name_or_checkpoint!r}")
    if own_checkpoint:
        return load_checkpoint(folder, bar)
    if name_or_checkpoint in WORLD_MODELS:
        return WORLD_MODELS[name_or_checkpoint]()
    if name_or_checkpoint in SERVED_WORLD_MODELS:
        return SERVED_WORLD_MODELS[name_or_checkpoint](options or PlannerOptions())
    if folder.is_dir():  # a Hugging Face model folder, or a world model's adapter over one
        from planner.lm.hf_world_model import HFWorldModel

        return HFWorldModel(folder) if is_hf_model_folder(folder) else HFWorldModel(adapter_base(folder), lora=str(folder))
    factory = plugins.find(name_or_checkpoint, plugins.WORLD_MODEL_GROUP)
    if factory is not None:
        return plugins.build(factory, None, name_or_checkpoint)
    valid = sorted({*WORLD_MODELS, *SERVED_WORLD_MODELS, *plugins.installed(plugins.WORLD_MODEL_GROUP)})
    raise UsageError(f"unknown world model {name_or_checkpoint!r}; valid world models: {', '.join(valid)} "
                     "(or a checkpoint folder, or package.module:Name)")  # fmt: skip


def world_model_identity(name_or_checkpoint: str | None, options: PlannerOptions | None = None) -> dict | None:
    """What a run's identity records of its world model: its name and its weights' hash (a learned
    world model exposes `checkpoint_hash`, as learned planners do)."""
    if name_or_checkpoint is None:
        return None
    model = make_world_model(name_or_checkpoint, options)
    return {"name": model.name, "checkpoint": getattr(model, "checkpoint_hash", None)}
