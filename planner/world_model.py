"""The learned world model: for a scene and a plan, the feedback the executor would give.

    embodied train world-model --out runs/train/world-model

It is the planner's kind of model (a small Llama, its own tokenizer), reading the task, the scene
with states and hosts, and a plan (`text.world_model_prompt`), and writing the outcome's kind
(a `FailureKind`, `goal_unmet` or `success`) on one line and the executor's sentence on the next.
Its training pairs come from the training houses only: expert plans (success), seeded
corruptions of them (a step dropped, two swapped, an object replaced), and the planner's own
equilibria from its training rounds, every one labelled by the symbolic executor. `LearnedWorldModel`
is what `--world-model DIR` loads; `evaluate_world_model` scores it on held-out tasks.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from embodied.state.symbolic import SymbolicState
from embodied.tasks.corrupt import Corruption, corrupt
from planner.base import PlannerInput
from planner.data import Example, Role
from planner.equilibria import SUCCESS, symbolic_outcome
from planner.labels import IdScheme, model_ids, scheme_of
from planner.train import TrainConfig, fit
from planner.train_data import TrainingData
from planner.train_data_virtualhome import VirtualHomeTrainingData

MAX_OUTCOME_TOKENS = 96


@dataclass(frozen=True)
class WorldModelConfig:
    # 3 epochs: success/failure 0.72 and first failing step 0.17 on held-out plans (1 epoch: 0.67, 0.07). The committed
    # world model reads class ids and was trained without state variants; these defaults reproduce it.
    train: TrainConfig = field(default_factory=lambda: TrainConfig(out="runs/train/world-model", epochs=3.0, ids=IdScheme.CLASS))
    data: TrainingData | VirtualHomeTrainingData = field(default_factory=lambda: TrainingData(state_variants=0))
    corruptions: int = 2  # corrupted copies of each expert plan (kinds in turn)
    pairs: str | None = None  # a planner's rounds' world_model_pairs.jsonl: its equilibria, labelled too
    seed: int = 0


def outcome_example(example: Example, plan: tuple[str, ...], kind: str, sentence: str | None) -> Example:
    """A world-model example: judge `plan` from the example's start; write (kind, sentence)."""
    return replace(example, role=Role.WORLD_MODEL, draft=tuple(plan), feedback=(), target=(kind, sentence or "Success."))


def world_model_examples(planner_examples: list[Example], corruptions: int, pairs: list[dict], seed: int) -> list[Example]:
    """Expert plans, their corruptions and the planner's equilibria, each labelled symbolically."""
    rng = np.random.default_rng(seed)
    kinds = list(Corruption)
    out: list[Example] = []
    by_task = {e.task_id: e for e in planner_examples}
    for e in planner_examples:
        plans = [e.target]
        if len(e.target) >= 2:
            state = SymbolicState.from_graph(e.graph)
            plans += [corrupt(e.target, kinds[k % len(kinds)], state, rng) for k in range(corruptions)]
        out += [outcome_example(e, p, *symbolic_outcome(e, p)) for p in plans]
    for pair in pairs:
        e = by_task.get(pair["task_id"])
        if e is not None and pair.get("depth", 0) == 0:  # only plans judged from the start, where the example's graph is
            out.append(outcome_example(e, tuple(pair["plan"]), *symbolic_outcome(e, tuple(pair["plan"]))))
    return out


def train_world_model(cfg: WorldModelConfig, progress: bool = True) -> Path:
    train, validation = cfg.data.examples("train"), cfg.data.examples("validation")
    pairs = [json.loads(line) for line in Path(cfg.pairs).read_text().splitlines()] if cfg.pairs and Path(cfg.pairs).is_file() else []
    wm_train = world_model_examples(train, cfg.corruptions, pairs, cfg.seed)
    wm_val = world_model_examples(validation, cfg.corruptions, [], cfg.seed + 1)
    about = {"kind": "world_model", "stage": "world-model", "data": {**cfg.data.card(train, validation), "examples": len(wm_train),
             "equilibrium_pairs": len(pairs), "corruptions_per_plan": cfg.corruptions}}  # fmt: skip
    return fit(wm_train, wm_val, replace(cfg.train, seed=cfg.seed), about, progress)


class LearnedWorldModel:
    """A trained world model, loaded from its checkpoint folder (`--world-model DIR`)."""

    name = "learned"

    def __init__(self, folder: Path):
        from planner.model import checkpoint_hash, load_checkpoint

        self.model, self.tok, self.manifest = load_checkpoint(Path(folder), made_by="embodied train world-model")
        self.checkpoint_hash = checkpoint_hash(Path(folder))
        self.scheme = scheme_of(self.manifest)

    def outcome(self, title: str, description: str, graph: dict, plan: list[str]) -> tuple[str, str | None]:
        """(kind, sentence | None) it predicts for `plan`; the sentence's ids are the scene's."""
        from planner.decoding import PrefixCache, decode
        from planner.text import world_model_prompt

        ids = model_ids(self.scheme, graph, words=(title, description))
        if ids is not None:
            title, description, graph, plan = ids.text(title), ids.text(description), ids.graph(graph), list(ids.lines(plan))
        prompt = [self.tok.bos_id, *self.tok.encode(world_model_prompt(title, description, graph, plan))]
        out = decode(PrefixCache(self.model, prompt), [], self.tok, None, MAX_OUTCOME_TOKENS)
        lines, _ = self.tok.decode_lines(out.tokens)
        kind = lines[0].lower() if lines else SUCCESS
        sentence = None if kind == SUCCESS or len(lines) < 2 else lines[1]
        return kind, (ids.back(sentence) if ids is not None and sentence else sentence)

    def predict(self, inp: PlannerInput, plan: list[str]) -> str | None:
        return self.outcome(inp.title, inp.description, inp.scene_graph, plan)[1]
