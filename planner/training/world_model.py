"""Training the learned world model: plans labelled by the symbolic executor.

    embodied train world-model --out runs/train/world-model

Its training pairs come from the training houses only: expert plans (success), seeded
corruptions of them (`Corruption`: a step dropped, two swapped, an object replaced, ...), on
request expert plans with steps inserted and plans drawn step by step from what the state allows
(`embodied.tasks.random_plans`, `WorldModelConfig.inserted` / `random_plans`: off in the committed
model, which they did not improve), and the planner's own equilibria from its training rounds,
every one labelled by the symbolic executor (`Example.outcome`). The model it trains is read by
`planner.lm.world_model.LearnedWorldModel`.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from embodied.execution.outcome import Outcome
from embodied.state.symbolic import SymbolicState
from embodied.tasks.corrupt import Corruption, corrupt
from embodied.tasks.random_plans import random_plan, with_inserted_steps
from planner.lm.id_schemes import IdScheme
from planner.lm.roles import Role
from planner.lm.text import STEP_OK
from planner.training.examples import Example
from planner.training.procedural_tasks import TrainingData
from planner.training.supervised import TrainConfig, fit
from planner.training.virtualhome_tasks import VirtualHomeTrainingData

if TYPE_CHECKING:
    from planner.training.lora import LoraTrainConfig


@dataclass(frozen=True)
class WorldModelConfig:
    # The committed world model: a step world model, class ids, no state variants, 3 epochs, expert plans and two
    # corruptions each (a step dropped, two swapped), nothing inserted or random (`embodied train world-model`).
    # Its tokenizer is word level and its data the templates' alone, as committed: a world model trained on the curriculum too
    # (`TrainingData.curriculum_per_house`) with the planner's WordPiece tokenizer has not been trained and measured yet.
    train: TrainConfig = field(default_factory=lambda: TrainConfig(out="runs/train/world-model", epochs=3.0, ids=IdScheme.CLASS,
                                                                   subwords=0))  # fmt: skip
    # state_variants=1 (the planner's flipped start states) scored higher on seen templates, lower on unseen ones (BENCHMARKS.md).
    data: TrainingData | VirtualHomeTrainingData = field(default_factory=lambda: TrainingData(state_variants=0, curriculum_per_house=0))
    # STEP_WORLD_MODEL: a verdict after each step (TRACKED_STEP_WORLD_MODEL: reading the plan's claimed place and
    # hand too); WORLD_MODEL: the outcome after the whole plan.
    role: Role = Role.STEP_WORLD_MODEL
    corruptions: int = 2  # corrupted copies of each expert plan
    corruption_kinds: tuple[Corruption, ...] = (Corruption.DROP_STEP, Corruption.SWAP_STEPS)  # taken in turn over all the copies
    # Template-free plans: 1 and 1 (with all five corruption kinds, 2 epochs) scored lower on held-out plans (BENCHMARKS.md).
    inserted: int = 0  # copies of each expert plan with steps inserted (`random_plans.with_inserted_steps`)
    random_plans: int = 0  # plans drawn step by step from each task's start (`random_plans.random_plan`)
    pairs: str | None = None  # a planner's rounds' world_model_pairs.jsonl: its equilibria, labelled too
    # A planner checkpoint whose equilibria (from Null, greedy, `planner_equilibria`) on `pair_tasks` training tasks are
    # labelled too: the plans a world model is asked about at test time are the planner's, not corrupted expert plans.
    pairs_from: str | None = None
    pair_tasks: int = 1024
    seed: int = 0


def outcome_example(example: Example, plan: tuple[str, ...], outcome: Outcome, role: Role = Role.WORLD_MODEL) -> Example:
    """A world-model example: judge `plan` from the example's start. WORLD_MODEL writes (kind,
    sentence); a step world model (tracked or not) writes `ok` for each step that runs, then the kind and sentence."""
    lines = (outcome.kind, outcome.sentence or "Success.")
    if role.judges_steps:
        lines = (STEP_OK,) * (len(plan) if outcome.step is None else outcome.step) + lines
    elif role is not Role.WORLD_MODEL:
        valid = ", ".join(r.value for r in Role if r is not Role.PLANNER)
        raise ValueError(f"a world-model example's role is one of {valid}, not {role.value}")
    return replace(example, role=role, draft=tuple(plan), feedback=(), target=lines)


def world_model_examples(planner_examples: list[Example], cfg: WorldModelConfig, pairs: list[dict], seed: int) -> list[Example]:
    """Expert plans, their corruptions, inserted-step and random plans (`cfg` says how many of each)
    and the planner's equilibria, each labelled symbolically."""
    rng = np.random.default_rng(seed)
    kinds, drawn = cfg.corruption_kinds, 0
    if cfg.corruptions and not kinds:
        raise ValueError(f"WorldModelConfig.corruption_kinds is empty; valid: {', '.join(c.value for c in Corruption)}")
    out: list[Example] = []
    by_task = {e.task_id: e for e in planner_examples}
    for e in planner_examples:
        plans, state = [e.target], SymbolicState.from_graph(e.graph)
        if len(e.target) >= 2:
            plans += [corrupt(e.target, kinds[(drawn + k) % len(kinds)], state, rng) for k in range(cfg.corruptions)]
            drawn += cfg.corruptions
        plans += [with_inserted_steps(e.target, state, rng) for _ in range(cfg.inserted)]
        plans += [p for p in (random_plan(state, rng) for _ in range(cfg.random_plans)) if p]
        out += [outcome_example(e, p, e.outcome(p), cfg.role) for p in plans]
    for pair in pairs:
        e = by_task.get(pair["task_id"])
        if e is not None and pair.get("depth", 0) == 0:  # only plans judged from the start, where the example's graph is
            plan = tuple(pair["plan"])
            out.append(outcome_example(e, plan, e.outcome(plan), cfg.role))
    return out


def planner_equilibria(checkpoint: str, tasks: list[Example], n: int, seed: int, max_iters: int = 10, history: int = 3) -> list[dict]:
    """The equilibria a planner checkpoint solves (from Null, greedy, batched: `equilibria.solve`)
    on a seeded draw of `n` of `tasks`, as the rounds' pairs: task id, plan, the executor's sentence, depth 0."""
    from planner.lm.id_schemes import scheme_of
    from planner.lm.model import load_checkpoint
    from planner.training.equilibria import solve

    model, tok, manifest = load_checkpoint(Path(checkpoint))
    chosen = [tasks[int(i)] for i in sorted(np.random.default_rng(seed).permutation(len(tasks))[:n])]
    solutions = solve(model, tok, [replace(t, feedback=(), draft=None) for t in chosen], max_iters, history, scheme=scheme_of(manifest))
    return [{"task_id": s.example.task_id, "plan": list(s.equilibrium), "feedback": s.example.outcome(s.equilibrium).sentence, "depth": 0}
            for s in solutions]  # fmt: skip


def labelled_examples(cfg: WorldModelConfig) -> tuple[list[Example], list[Example], dict]:
    """(training, validation world-model examples, their data card) of `cfg`."""
    train, validation = cfg.data.examples("train"), cfg.data.examples("validation")
    pairs = [json.loads(line) for line in Path(cfg.pairs).read_text().splitlines()] if cfg.pairs and Path(cfg.pairs).is_file() else []
    solved = planner_equilibria(cfg.pairs_from, train, cfg.pair_tasks, cfg.seed) if cfg.pairs_from else []
    pairs += solved
    wm_train = world_model_examples(train, cfg, pairs, cfg.seed)
    wm_val = world_model_examples(validation, cfg, [], cfg.seed + 1)
    card = {**cfg.data.card(train, validation), "examples": len(wm_train), "equilibrium_pairs": len(pairs),
            "planner_equilibria": {"checkpoint": cfg.pairs_from, "tasks": len(solved),
                                   "failing": sum(p["feedback"] is not None for p in solved)} if cfg.pairs_from else None,
            "corruptions_per_plan": cfg.corruptions, "corruption_kinds": [k.value for k in cfg.corruption_kinds],
            "inserted_step_plans_per_plan": cfg.inserted, "random_plans_per_task": cfg.random_plans}  # fmt: skip
    return wm_train, wm_val, card


def train_world_model(cfg: WorldModelConfig, progress: bool = True) -> Path:
    wm_train, wm_val, card = labelled_examples(cfg)
    about = {"kind": "world_model", "stage": "world-model", "role": cfg.role.value, "data": card}
    return fit(wm_train, wm_val, replace(cfg.train, seed=cfg.seed), about, progress)


def train_world_model_lora(lora: LoraTrainConfig, cfg: WorldModelConfig, progress: bool = True) -> Path:
    """LoRA adapters over a Hugging Face model (`lora.model`) as the WORLD_MODEL role, the whole
    plan judged at once (`planner.lm.hf_world_model` reads it), on `cfg`'s labelled plans; the adapter folder."""
    from planner.training.lora import train_lora

    wm_train, _, card = labelled_examples(replace(cfg, role=Role.WORLD_MODEL, seed=lora.seed))
    return train_lora(lora, wm_train, progress, stage="world-model", data=card)
