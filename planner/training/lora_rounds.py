"""The equilibrium training rounds over LoRA adapters of any local Hugging Face causal LM.

    embodied train planner --model PATH --init runs/train/lora --out runs/train/lora-equilibrium

The default models' recipe (`equilibrium_rounds`), on adapters: each round draws training tasks,
solves each with the `equilibrium` planner over the model being trained (as evaluation runs it:
its chat frame, its grammar over the model's tokenizer, its sampled first draft and fixed-point
loop, `max_iters` drafts), executes the equilibria symbolically and turns them into examples as
the default recipe does (`equilibrium_rounds.round_examples`: a working equilibrium kept, a failed
one taught the expert plan with the executor's sentence, a share of failures re-solved with their
feedback up to `depth` outer rounds), replays the earlier rounds' examples with decay, mixes in
supervised ones, and trains the adapters one epoch on them (`lora.fit_adapter`), continuing from
the last round. `init` is a supervised adapter of the same model (`embodied train supervised
--model PATH --lora-r N`), trained on; without one the rounds start from new adapters of rank
`r`, which only a model that already plans can use. Solving is one task at a time; under
`accelerate launch` every process solves the whole round (the same seeds give the same examples)
and the training steps are shared. Written to `out` after every round: the adapter, its
manifest, `rounds.json` / `rounds.png`, `loss.json` / `loss.png` and `world_model_pairs.jsonl`
(every plan judged, for `embodied train world-model --pairs`).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from embodied.errors import UsageError
from planner.base import PlannerInput, PlannerOptions
from planner.lm.hf import HFCodec
from planner.lm.planners import EquilibriumPlanner
from planner.lm.prompt_frame import chat_frame
from planner.training.equilibria import Solution
from planner.training.equilibrium_rounds import EquilibriumConfig, RoundRecord, plot_rounds, replayed, round_examples
from planner.training.examples import Example
from planner.training.lora import LoraTrainConfig, adapted_model, fit_adapter, new_log, save_adapter, token_rows
from planner.training.procedural_tasks import TrainingData

RECIPE = EquilibriumConfig  # the defaults below are the default models' recipe, read from its one place


@dataclass(frozen=True)
class LoraRoundsConfig:
    model: str = ""  # the base model's folder
    init: str | None = None  # a supervised adapter of `model` to go on training; None: new adapters of rank `r`
    out: str = "runs/train/lora-equilibrium"
    data: TrainingData = field(default_factory=TrainingData)
    rounds: int = RECIPE.rounds
    tasks_per_round: int = RECIPE.tasks_per_round
    max_iters: int = RECIPE.max_iters
    depth: int = RECIPE.depth
    keep: tuple[float, ...] = RECIPE.keep
    replay_decay: float = RECIPE.replay_decay
    supervised_mix: float = RECIPE.supervised_mix
    keep_working: bool = RECIPE.keep_working
    blind_repairs: bool = RECIPE.blind_repairs
    history: int = RECIPE.history
    r: int = LoraTrainConfig.r
    batch_size: int = LoraTrainConfig.batch_size
    lr: float = LoraTrainConfig.lr
    warmup_steps: int = LoraTrainConfig.warmup_steps
    max_tokens: int = LoraTrainConfig.max_tokens
    qlora: bool = False  # the base in 4 bits (bitsandbytes; CUDA only)
    device: str = "cpu"
    seed: int = 0

    def epoch(self) -> LoraTrainConfig:
        """One round's training: one epoch at a constant rate after warm-up (each round continues the last)."""
        return LoraTrainConfig(model=self.model, r=self.r, epochs=1.0, batch_size=self.batch_size, lr=self.lr, min_lr_fraction=1.0,
                               warmup_steps=self.warmup_steps, history=self.history, max_tokens=self.max_tokens, qlora=self.qlora,
                               device=self.device, seed=self.seed)  # fmt: skip


def planner_solver(model, codec: HFCodec, cfg: LoraRoundsConfig) -> Callable[[list[Example]], list[Solution]]:
    """Each example's equilibrium from its draft (None: from a sampled Null draft), by the
    `equilibrium` planner over `model` as it is now; one planner, so its seeded sampling runs on across rounds."""
    options = PlannerOptions(model=cfg.model, max_iters=cfg.max_iters, history=cfg.history, seed=cfg.seed, device=cfg.device)
    planner = EquilibriumPlanner(options, loaded=(model, codec))

    def solve(examples: list[Example]) -> list[Solution]:
        out = []
        for e in tqdm(examples, desc="solve", unit="task", leave=False):
            inp = PlannerInput(e.task_id, e.title, e.description, "", e.graph, feedback=e.feedback,
                               previous_plans=(e.draft,) if e.draft is not None else ())  # fmt: skip
            planner.plan(inp)
            out.append(Solution(e, planner.last_trace.drafts, planner.last_trace.converged))
        return out

    return solve


def _check(cfg: LoraRoundsConfig) -> None:
    if cfg.init is None:
        return
    manifest = Path(cfg.init) / "manifest.json"
    if not (Path(cfg.init) / "adapter_config.json").is_file() or not manifest.is_file():
        raise UsageError(f"--init {cfg.init} is not an adapter folder; "
                         f"`embodied train supervised --model {cfg.model} --lora-r N` writes one")  # fmt: skip
    base = json.loads(manifest.read_text()).get("base_model")
    if base is not None and Path(base).resolve() != Path(cfg.model).resolve():
        raise UsageError(f"--init {cfg.init} adapts {base}, not --model {cfg.model}")


def train_lora_rounds(cfg: LoraRoundsConfig, progress: bool = True) -> Path:
    """Run the rounds; the adapter folder."""
    from accelerate import Accelerator

    _check(cfg)
    torch.manual_seed(cfg.seed)
    rng = np.random.default_rng(cfg.seed)
    train_cfg = cfg.epoch()
    model, codec = adapted_model(train_cfg, cfg.init)
    accelerator = Accelerator(cpu=cfg.device == "cpu")
    model = accelerator.prepare(model)
    model.eval()
    frame, solver = chat_frame(codec.hf), planner_solver(accelerator.unwrap_model(model), codec, cfg)
    train = cfg.data.examples("train")
    memory: list[list[Example]] = []
    records: list[RoundRecord] = []
    pairs: list[dict] = []
    log = new_log()
    for r in tqdm(range(cfg.rounds), desc="equilibrium rounds (LoRA)", unit="round", disable=not progress):
        t0 = time.perf_counter()
        tasks = [train[int(i)] for i in rng.permutation(len(train))[: cfg.tasks_per_round]]
        examples, first = round_examples(solver, tasks, cfg, pairs)
        mix = [train[int(i)] for i in rng.permutation(len(train))[: int(cfg.supervised_mix * len(examples))]]
        rows, _ = token_rows(examples + replayed(memory, cfg.replay_decay, rng) + mix, codec, frame, train_cfg)
        steps = len(log["step"])
        fit_adapter(model, accelerator, rows, codec.pad_id, replace(train_cfg, seed=cfg.seed + r), rng, log, "train round", progress)
        memory.append(examples)
        sr = np.mean([s.example.outcome(s.equilibrium).sentence is None for s in first])
        records.append(RoundRecord(r, len(first), float(sr), float(np.mean([s.converged for s in first])),
                                   float(np.mean([len(s.drafts) for s in first])), len(examples), len(rows),
                                   float(np.mean(log["loss"][steps:])), time.perf_counter() - t0))  # fmt: skip
        manifest = {"stage": "equilibrium", "base_model": cfg.model, "init": cfg.init, "config": asdict(cfg), "seed": cfg.seed,
                    "chat_template": frame.chat, "rounds": [asdict(x) for x in records],
                    "data": {**cfg.data.card(train, []), "plans_judged": len(pairs)}}  # fmt: skip
        save_adapter(Path(cfg.out), model, accelerator, manifest, log)  # after every round: a run cut short keeps its last round
        if accelerator.is_main_process:
            (Path(cfg.out) / "rounds.json").write_text(json.dumps([asdict(x) for x in records], indent=1) + "\n")
            (Path(cfg.out) / "world_model_pairs.jsonl").write_text("".join(json.dumps(p) + "\n" for p in pairs))
            plot_rounds(records, Path(cfg.out) / "rounds.png")
    return Path(cfg.out)
