"""Train the supervised planner: config, data, model, loop, checkpoint (in that order, as nanoGPT's).

    embodied train supervised --out runs/train/supervised

The model learns (task, scene, Null feedback, Null draft) -> the expert plan, with the loss on the
target tokens only. A share of the examples (`drafts`, see `planner.training.drafts`) get the expert plan or
a corruption of it as the draft, so that the expert plan is a fixed point of the model. Ids are
those of `ids` (`planner.lm.id_schemes`: by default renamed by class), drawn at random (`examples.relabel`)
with probability `relabel`. The run writes its checkpoint folder (weights, tokenizer, manifest
with the resolved config, seed, data card and versions), `loss.json` and `loss.png`. The same config
and seed give the same weights.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from embodied.errors import UsageError
from embodied.manifest import versions
from planner.lm.id_schemes import ID_CLASSES, IdScheme, classes_of, scheme_of
from planner.lm.model import CheckpointKind, ModelConfig, build_model, load_checkpoint, parameter_count, save_checkpoint, set_threads
from planner.lm.tokenizer import PlanTokenizer
from planner.training.drafts import DraftMix
from planner.training.examples import Batcher, Example, encode
from planner.training.plan_order import OrderedTargets
from planner.training.procedural_tasks import TrainingData
from planner.training.virtualhome_tasks import VirtualHomeTrainingData


@dataclass(frozen=True)
class TrainConfig:
    out: str = "runs/train/supervised"
    data: TrainingData | VirtualHomeTrainingData = field(default_factory=TrainingData)
    model: ModelConfig = field(default_factory=ModelConfig)
    epochs: float = 5.0  # passes over the training examples (fractions allowed)
    batch_size: int = 8
    lr: float = 2e-3
    min_lr_fraction: float = 0.1  # cosine decay ends at this fraction of `lr`
    warmup_steps: int = 100
    weight_decay: float = 0.01
    grad_clip: float = 1.0
    relabel: float = 1.0  # probability that an example's ids are drawn at random (planner.lm.id_schemes)
    ids: IdScheme = IdScheme.MENTION  # the ids the model reads and writes
    drafts: DraftMix = field(default_factory=DraftMix)  # planner examples given the expert plan or a corruption as the draft
    # Expert plans move their objects in ascending id (`planner.training.plan_order`). Off for the first stage: trained with it from
    # scratch, one run read states worse (validation SR 0.422 against 0.453); on for the continuation (`continued`).
    object_order: bool = False
    history: int = 3  # feedback sentences kept in the prompt
    subwords: int = 0  # WordPiece pieces of the tokenizer beyond its words (0: word level, as committed; `planner.lm.tokenizer`)
    eval_every: int = 200  # steps between validation losses
    init: str | None = None  # a checkpoint to go on training (its tokenizer and weights), else a model from scratch
    device: str = "cpu"
    threads: int | None = None
    seed: int = 0


def continued(cfg: TrainConfig, init: str) -> TrainConfig:
    """The committed planner's second stage: `init` trained one epoch more at a quarter of the rate,
    with the expert plans in id order (from the first stage's model: validation SR on 30 further
    houses 0.384 -> 0.460)."""
    return replace(cfg, init=init, epochs=1.0, lr=5e-4, warmup_steps=20, object_order=True)


def lr_at(step: int, total: int, peak: float, warmup_steps: int, min_fraction: float) -> float:
    """Linear warm-up over `warmup_steps`, then cosine decay to `min_fraction` of `peak` at `total`."""
    if step < warmup_steps:
        return peak * (step + 1) / warmup_steps
    progress = min(1.0, (step - warmup_steps) / max(1, total - warmup_steps))
    return peak * (min_fraction + (1 - min_fraction) * 0.5 * (1 + math.cos(math.pi * progress)))


def train_step(model, optimizer: torch.optim.Optimizer, batch: dict[str, torch.Tensor], lr: float, grad_clip: float) -> float:
    """One optimiser step at learning rate `lr`, gradients clipped to norm `grad_clip`; the batch's loss."""
    for group in optimizer.param_groups:
        group["lr"] = lr
    loss = model(**batch).loss
    optimizer.zero_grad(set_to_none=True)
    loss.backward()
    torch.nn.utils.clip_grad_norm_(model.parameters(), grad_clip)
    optimizer.step()
    return float(loss.detach())


@dataclass(frozen=True)
class Validation:
    loss: float  # mean target-token loss (nats)
    id_accuracy: float  # argmax right on the target's object ids, the class before each id given (teacher forcing)


@torch.no_grad()
def validate(model, examples: list[Example], tokenizer: PlanTokenizer, cfg: TrainConfig) -> Validation:
    """Loss and id accuracy over `examples` (ids relabelled with a fixed seed, as in training). The id
    accuracy is the issue's "id right given the right class": it shows copying (or, under the class
    schemes, picking the right rank) appear long before whole plans come out right."""
    model.eval()
    batcher = Batcher(examples, tokenizer, cfg.batch_size, cfg.relabel, cfg.history, seed=12345, scheme=cfg.ids,
                      augment=OrderedTargets() if cfg.object_order else None)  # fmt: skip
    open_id = tokenizer.id_of("(")
    total, count, right, ids = 0.0, 0, 0, 0
    for batch in batcher.epoch():
        batch = {k: v.to(cfg.device) for k, v in batch.items()}
        out = model(**batch)
        labels = batch["labels"][:, 1:]
        n = int((labels != -100).sum())
        total += float(out.loss) * n
        count += n
        after_open = (batch["input_ids"][:, :-1] == open_id) & (labels != -100)  # the token after `(` in the target: an id
        right += int((out.logits[:, :-1].argmax(-1) == labels)[after_open].sum())
        ids += int(after_open.sum())
    model.train()
    return Validation(total / max(1, count), right / max(1, ids))


def train_supervised(cfg: TrainConfig, progress: bool = True) -> Path:
    """Run the whole training; returns the checkpoint folder."""
    train, validation = cfg.data.examples("train"), cfg.data.examples("validation")
    return fit(train, validation, cfg, {"kind": "planner", "stage": "supervised", "data": cfg.data.card(train, validation)}, progress)


def fit(train: list[Example], validation: list[Example], cfg: TrainConfig, about: dict, progress: bool = True) -> Path:
    """Tokenizer, model and loop over `train`; the checkpoint (its manifest starts from `about`) in `cfg.out`."""
    set_threads(cfg.threads)
    torch.manual_seed(cfg.seed)
    out = Path(cfg.out)
    # -- data
    if cfg.init:
        model, tokenizer, init_manifest = load_checkpoint(Path(cfg.init), kind=CheckpointKind(about.get("kind", CheckpointKind.PLANNER)))
        if classes_of(init_manifest) != ID_CLASSES or scheme_of(init_manifest) != IdScheme(cfg.ids):
            raise UsageError(
                f"--init {cfg.init} reads ids another way (scheme or class table) than this training ({IdScheme(cfg.ids).value})"
            )
        model = model.to(cfg.device)
        about = {**about, "init": {"path": cfg.init, "manifest": init_manifest}}
    else:
        tokenizer = PlanTokenizer.train((e.text(cfg.history) for e in train), subwords=cfg.subwords)
    augment = OrderedTargets(cfg.drafts) if cfg.object_order else cfg.drafts
    batcher = Batcher(train, tokenizer, cfg.batch_size, cfg.relabel, cfg.history, cfg.seed, cfg.ids, augment)
    # -- model and optimiser
    if not cfg.init:
        model = build_model(cfg.model, tokenizer, cfg.seed).to(cfg.device)
    optimizer = torch.optim.AdamW(model.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay, betas=(0.9, 0.95))
    total = max(1, int(cfg.epochs * len(batcher)))
    # -- loop
    log: dict[str, list] = {"step": [], "loss": [], "lr": [], "val_step": [], "val_loss": [], "val_id_accuracy": []}
    step, tokens, t0 = 0, 0, time.perf_counter()
    bar = tqdm(total=total, desc=f"train {about.get('stage', '')}", unit="step", disable=not progress)
    model.train()
    while step < total:
        for batch in batcher.epoch():
            if step >= total:
                break
            batch = {k: v.to(cfg.device) for k, v in batch.items()}
            loss = train_step(model, optimizer, batch, lr_at(step, total, cfg.lr, cfg.warmup_steps, cfg.min_lr_fraction), cfg.grad_clip)
            tokens += int(batch["attention_mask"].sum())
            log["step"].append(step)
            log["loss"].append(loss)
            log["lr"].append(optimizer.param_groups[0]["lr"])
            step += 1
            if step % cfg.eval_every == 0 or step == total:
                check = validate(model, validation, tokenizer, cfg)
                log["val_step"].append(step)
                log["val_loss"].append(check.loss)
                log["val_id_accuracy"].append(check.id_accuracy)
            bar.set_postfix(loss=f"{np.mean(log['loss'][-50:]):.3f}", val=f"{log['val_loss'][-1]:.3f}" if log["val_loss"] else "-")
            bar.update(1)
    bar.close()
    wall = time.perf_counter() - t0
    # -- checkpoint
    manifest = {
        **about, "config": asdict(cfg), "ids": IdScheme(cfg.ids).value, "id_classes": list(ID_CLASSES), "seed": cfg.seed,
        "versions": versions(),
        "parameters": parameter_count(model),
        "vocab_size": tokenizer.vocab_size, "steps": step, "tokens": tokens, "wall_s": wall, "tokens_per_s": tokens / max(wall, 1e-9),
        "final_val_loss": log["val_loss"][-1] if log["val_loss"] else None,
        "final_val_id_accuracy": log["val_id_accuracy"][-1] if log["val_id_accuracy"] else None,
        "validation_unk_rate": tokenizer.unk_rate(e.text(cfg.history) for e in validation[:200]),
        "mean_prompt_tokens": float(np.mean([encode(e, tokenizer, cfg.history).prompt_length for e in (validation or train)[:200]])),
    }  # fmt: skip
    save_checkpoint(out, model, tokenizer, manifest)
    (out / "loss.json").write_text(json.dumps(log) + "\n")
    plot_loss(log, out / "loss.png")
    return out


def plot_loss(log: dict[str, list], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 3.5))
    steps, loss = np.array(log["step"]), np.array(log["loss"])
    if len(loss) >= 20:
        kernel = np.ones(20) / 20
        ax.plot(steps[19:], np.convolve(loss, kernel, mode="valid"), label="train (20-step mean)")
    else:
        ax.plot(steps, loss, label="train")
    if log["val_loss"]:
        ax.plot(log["val_step"], log["val_loss"], "o-", label="validation houses")
    ax.set_xlabel("step")
    ax.set_ylabel("loss (target tokens)")
    ax.set_yscale("log")
    ax.legend(loc="lower left")
    if log.get("val_id_accuracy"):
        acc = ax.twinx()
        acc.plot(log["val_step"], log["val_id_accuracy"], "s:", color="tab:green", label="validation id accuracy")
        acc.set_ylim(0, 1)
        acc.set_ylabel("id accuracy (class given)")
        acc.legend(loc="upper right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
