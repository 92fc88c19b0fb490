"""Train the equilibrium planner in rounds, starting from the supervised model (the paper's scheme).

    embodied train planner --init runs/train/supervised --out runs/train/equilibrium

Each round draws training tasks, solves their equilibria from `Null` with the current model
(`equilibria.solve`), and executes them in the symbolic executor. Every solution gives the
example (its context, its equilibrium as the draft) -> the expert plan, or, with `keep_working`,
-> the equilibrium itself where it reaches the goal; a failed one also gives (context + the
executor's sentence, its equilibrium) -> the expert plan (with `blind_repairs` off, only that), and a share of the failures
(`keep`, per depth) is re-solved with that feedback, up to `depth` outer rounds deep. The model
then trains one epoch on the round's examples, the earlier rounds' replayed with geometric decay
(`replay_decay`), and a share of supervised examples (`supervised_mix`), continuing from where
the last round left it. Every (plan, feedback) pair seen is kept for the world model
(`world_model_pairs.jsonl`). The run writes the checkpoint, `rounds.json` and `rounds.png`.

Two defaults depart from the paper: a working equilibrium is kept (`keep_working`), and a failed
one is taught only together with its sentence (`blind_repairs` off). With the paper's settings the
rounds lowered SR here and the model wrote the same equilibrium again after most failures.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, replace
from functools import partial
from pathlib import Path
from typing import Protocol

import numpy as np
import torch
from tqdm import tqdm

from embodied.errors import UsageError
from embodied.manifest import versions
from planner.lm.id_schemes import ID_CLASSES, IdScheme, classes_of, scheme_of
from planner.lm.model import load_checkpoint, parameter_count, save_checkpoint, set_threads
from planner.training.equilibria import Solution, continued, solve
from planner.training.examples import Batcher, Example
from planner.training.plan_order import OrderedTargets
from planner.training.procedural_tasks import TrainingData
from planner.training.supervised import lr_at, train_step
from planner.training.virtualhome_tasks import VirtualHomeTrainingData


@dataclass(frozen=True)
class EquilibriumConfig:
    init: str = "runs/train/supervised"  # the supervised checkpoint the rounds start from
    out: str = "runs/train/equilibrium"
    data: TrainingData | VirtualHomeTrainingData = field(default_factory=TrainingData)
    rounds: int = 6  # the paper's; about 8 minutes each on this CPU
    tasks_per_round: int = 512
    max_iters: int = 10  # inner-loop cap while training (the paper's)
    depth: int = 3  # outer rounds a failure is re-solved with its feedback
    keep: tuple[float, ...] = (0.3, 0.4, 0.5)  # at most this share of the failures goes one round deeper, per depth
    replay_decay: float = 0.5  # an earlier round's examples are replayed with weight decay**age
    supervised_mix: float = 0.5  # supervised (Null draft) examples added, as a share of the round's own
    # A solution that reaches the goal as the target of its own iterates, not the expert plan, so that a working draft is kept
    # and only feedback says when to change one.
    keep_working: bool = True
    # A failed solution's iterates, without feedback, -> the expert plan (the paper's). Off, a draft is rewritten only where the
    # executor's sentence says why: the model can always rewrite its own plan from the prompt alone, so without the sentence
    # such an example teaches it to edit a draft blindly, and with it, the examples the sentence is needed for are a small share.
    # Why both depart from the paper: the module's docstring; BENCHMARKS.md, "Planners", has the figures.
    blind_repairs: bool = False
    batch_size: int = 8
    solve_batch: int = 16
    # The supervised stage's final rate. At 5e-4 the rounds cut single-pass SR on the validation houses 0.45 -> 0.34 (2e-4: 0.41).
    lr: float = 2e-4
    warmup_steps: int = 20
    min_lr_fraction: float = 1.0  # constant after warm-up: each round continues the last
    weight_decay: float = 0.01
    grad_clip: float = 1.0
    relabel: float = 1.0
    history: int = 3
    threads: int | None = None
    seed: int = 0


@dataclass
class RoundRecord:
    round: int
    solved: int
    equilibrium_sr: float  # share of the depth-0 equilibria that reach the goal symbolically
    converged: float  # share of depth-0 inner loops that reached a fixed point before the cap
    mean_iterations: float
    examples: int
    trained_on: int
    loss: float
    wall_s: float


class RoundRecipe(Protocol):
    """What `round_examples` reads of a rounds config (`EquilibriumConfig`, `lora_rounds.LoraRoundsConfig`)."""

    depth: int
    keep: tuple[float, ...]
    keep_working: bool
    blind_repairs: bool
    seed: int


def round_examples(solver: Callable[[list[Example]], list[Solution]], tasks: list[Example], cfg: RoundRecipe,
                   pairs: list[dict]) -> tuple[list[Example], list[Solution]]:  # fmt: skip
    """Solve (`solver`: the equilibrium of each example from its draft), execute and re-solve; the
    examples this round trains on and its depth-0 solutions."""
    rng = np.random.default_rng([cfg.seed, len(pairs)])
    examples: list[Example] = []
    frontier, first = [replace(t, feedback=(), draft=None) for t in tasks], None
    for depth in range(cfg.depth):
        solutions = solver(frontier)
        first = first or solutions
        failed: list[tuple[Solution, str]] = []
        for s in solutions:
            fb = s.example.outcome(s.equilibrium).sentence
            pairs.append({"task_id": s.example.task_id, "plan": list(s.equilibrium), "feedback": fb, "depth": depth})
            # The equilibrium in its own context, and every other non-empty iterate the inner loop visited: a model
            # trained from scratch has never seen a draft, answers one with an empty plan and alternates between the
            # two, so the last iterate alone would teach it nothing but `Null` -> plan.
            if fb is None or cfg.blind_repairs:
                target = s.equilibrium if fb is None and cfg.keep_working else s.example.target
                examples += [replace(s.example, draft=d, target=target) for d in dict.fromkeys((s.equilibrium, *s.drafts)) if d]
            if fb is not None:
                examples.append(continued(s, fb))  # and with the executor's sentence
                failed.append((s, fb))
        if not failed or depth == cfg.depth - 1:
            break
        share = cfg.keep[min(depth, len(cfg.keep) - 1)]
        chosen = rng.permutation(len(failed))[: int(np.ceil(share * len(failed)))]
        frontier = [continued(*failed[int(i)]) for i in chosen]
    return examples, first or []


def replayed(memory: list[list[Example]], decay: float, rng: np.random.Generator) -> list[Example]:
    """Earlier rounds' examples, the round `age` rounds back sampled with probability decay**age."""
    out: list[Example] = []
    for age, examples in enumerate(reversed(memory), start=1):
        keep = rng.random(len(examples)) < decay**age
        out += [e for e, k in zip(examples, keep, strict=True) if k]
    return out


def train_epoch(model, tok, examples: list[Example], cfg: EquilibriumConfig, seed: int, scheme: IdScheme = IdScheme.RAW,
                object_order: bool = False) -> float:  # fmt: skip
    """One epoch over `examples`; `object_order`: targets in id order, as the supervised model was trained (`plan_order`)."""
    batcher = Batcher(examples, tok, cfg.batch_size, cfg.relabel, cfg.history, seed, scheme, OrderedTargets() if object_order else None)
    optimizer = torch.optim.AdamW(model.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay, betas=(0.9, 0.95))
    losses, total = [], len(batcher)
    model.train()
    for step, batch in enumerate(tqdm(batcher.epoch(), total=total, desc="train round", unit="step", leave=False)):
        losses.append(train_step(model, optimizer, batch, lr_at(step, total, cfg.lr, cfg.warmup_steps, cfg.min_lr_fraction), cfg.grad_clip))
    model.eval()
    return float(np.mean(losses)) if losses else float("nan")


def train_equilibrium(cfg: EquilibriumConfig, progress: bool = True) -> Path:
    set_threads(cfg.threads)
    torch.manual_seed(cfg.seed)
    rng = np.random.default_rng(cfg.seed)
    model, tok, init_manifest = load_checkpoint(Path(cfg.init))
    scheme = scheme_of(init_manifest)  # the rounds read and write the ids the supervised model learnt
    object_order = bool(init_manifest.get("config", {}).get("object_order", False))  # and move objects in its order
    if classes_of(init_manifest) != ID_CLASSES:
        raise UsageError(
            f"{cfg.init} was trained with another class-id table than planner.lm.id_schemes.ID_CLASSES; the rounds need that table"
        )
    train = cfg.data.examples("train")
    memory: list[list[Example]] = []
    records: list[RoundRecord] = []
    pairs: list[dict] = []
    for r in tqdm(range(cfg.rounds), desc="equilibrium rounds", unit="round", disable=not progress):
        t0 = time.perf_counter()
        tasks = [train[int(i)] for i in rng.permutation(len(train))[: cfg.tasks_per_round]]
        solver = partial(solve, model, tok, max_iters=cfg.max_iters, history=cfg.history, batch_size=cfg.solve_batch, scheme=scheme)
        examples, first = round_examples(solver, tasks, cfg, pairs)
        mix = [train[int(i)] for i in rng.permutation(len(train))[: int(cfg.supervised_mix * len(examples))]]
        batch = examples + replayed(memory, cfg.replay_decay, rng) + mix
        loss = train_epoch(model, tok, batch, cfg, seed=cfg.seed + r, scheme=scheme, object_order=object_order)
        memory.append(examples)
        sr = np.mean([s.example.outcome(s.equilibrium).sentence is None for s in first])
        records.append(RoundRecord(r, len(first), float(sr), float(np.mean([s.converged for s in first])),
                                   float(np.mean([len(s.drafts) for s in first])), len(examples), len(batch), loss,
                                   time.perf_counter() - t0))  # fmt: skip
        # Saved after every round: a run cut short keeps its last finished round (`rounds` in the manifest says how many).
        about = {"kind": "planner", "stage": "equilibrium", "config": asdict(cfg), "ids": scheme.value, "id_classes": list(ID_CLASSES),
                 "seed": cfg.seed,
                 "versions": versions(), "init": {"path": cfg.init, "manifest": init_manifest},
                 "data": cfg.data.card(train, [])}  # fmt: skip
        save_round(Path(cfg.out), model, tok, about, records, pairs)
    return Path(cfg.out)


def save_round(out: Path, model, tok, about: dict, records: list[RoundRecord], pairs: list[dict]) -> None:
    """The checkpoint after the last finished round, its rounds' record and plot, and the world model's pairs."""
    save_checkpoint(out, model, tok, {**about, "parameters": parameter_count(model), "rounds": [asdict(x) for x in records]})
    (out / "rounds.json").write_text(json.dumps([asdict(x) for x in records], indent=1) + "\n")
    (out / "world_model_pairs.jsonl").write_text("".join(json.dumps(p) + "\n" for p in pairs))
    plot_rounds(records, out / "rounds.png")


def plot_rounds(records: list[RoundRecord], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(8, 3.2))
    rounds = [x.round + 1 for x in records]
    a.plot(rounds, [x.equilibrium_sr for x in records], "o-", label="equilibrium SR (training tasks, symbolic)")
    a.plot(rounds, [x.converged for x in records], "s--", label="converged before the cap")
    a.set_ylim(0, 1.05)
    a.set_xlabel("round")
    a.legend(fontsize=7)
    b.plot(rounds, [x.loss for x in records], "o-")
    b.set_xlabel("round")
    b.set_ylabel("training loss")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
