"""LoRA fine-tuning of any local Hugging Face causal LM as planner or world model (`peft`, `accelerate`).

    embodied train supervised --model PATH --lora-r 8 --out runs/train/lora [--qlora] [--max-examples N]
    embodied train planner --model PATH --init runs/train/lora --out runs/train/lora-equilibrium
    embodied train world-model --model PATH --lora-r 8 --out runs/train/lora-world-model
    embodied evaluate --planner equilibrium --model PATH --lora runs/train/lora-equilibrium \
        --feedback env+wm --world-model runs/train/lora-world-model ...

`train_lora` fits new adapters on a list of examples: the supervised stage's (`TrainingData`:
task, scene, Null feedback and draft -> the expert plan), or the world model's
(`world_model.train_world_model_lora`: plans labelled by the symbolic executor); the equilibrium
rounds go on training a supervised adapter (`lora_rounds`). Every example is tokenized exactly as
the model reads it at inference (`example_tokens`): the model's bos and its chat template's text
around the prompt where it has one, the planners' prompt prefix, draft header and draft
(`planner.lm.planners`) or the world model's prompt (`planner.lm.hf_world_model`), then the
target and the model's end-of-sequence token; the loss counts the target only. Low-rank adapters
of rank `r` go on every linear layer (`peft`'s "all-linear"); the base weights stay frozen.
`qlora` loads the base in 4 bits (`bitsandbytes`, a CUDA device only). The loop runs under
`accelerate`, so `accelerate launch -m embodied.cli train ... --model ...` trains on several GPUs
and a plain run on one device. Written to `out`: the adapter (`adapter_config.json`,
`adapter_model.safetensors`), `manifest.json` (the resolved config, seed, data card, versions,
loss), `loss.json` and `loss.png`. The same config and seed give the same adapter.
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from embodied.errors import UsageError
from embodied.manifest import versions
from planner.lm.hf import HFCodec, load_hf_model
from planner.lm.hf_world_model import world_model_ids
from planner.lm.prompt_frame import PlainFrame, chat_frame, framed_prefix
from planner.lm.roles import Role
from planner.lm.text import draft_text, prompt_parts, target_text
from planner.training.examples import IGNORE, Example
from planner.training.procedural_tasks import TrainingData
from planner.training.supervised import lr_at, plot_loss


@dataclass(frozen=True)
class LoraTrainConfig:
    model: str = ""  # the base model's folder
    out: str = "runs/train/lora"
    data: TrainingData = field(default_factory=TrainingData)
    max_examples: int | None = None  # a seeded draw of the training examples (None: all)
    r: int = 8  # the adapters' rank
    alpha: int = 16
    dropout: float = 0.05
    qlora: bool = False  # the base in 4 bits (bitsandbytes; CUDA only)
    epochs: float = 1.0
    batch_size: int = 4
    lr: float = 2e-4
    min_lr_fraction: float = 0.1
    warmup_steps: int = 10
    history: int = 3
    max_tokens: int = 4096  # examples longer than this (prompt and target) are left out, and counted in the manifest
    device: str = "cpu"
    seed: int = 0


def example_tokens(example: Example, codec: HFCodec, frame: PlainFrame, history: int) -> tuple[list[int], list[int]]:
    """(input ids, labels) of one example, in the pieces the model reads at inference; labels IGNORE on the prompt.
    A planner example is read as `LMPlanner.prefix` and `draft` feed it, a WORLD_MODEL one as `HFWorldModel` does."""
    if example.role is Role.WORLD_MODEL:
        prefix, after = world_model_ids(codec, frame, example.title, example.description, example.graph, example.draft or ())
        prompt = prefix + after
    elif example.role is Role.PLANNER:
        head, header = prompt_parts(example.title, example.description, example.graph, example.feedback, history)
        prompt = codec.prefix_ids(framed_prefix(frame, head)) + codec.encode(header) + codec.encode(draft_text(example.draft))
        prompt += codec.encode(frame.after) if frame.after else []
    else:
        raise ValueError(f"LoRA trains examples of roles {Role.PLANNER.value} and {Role.WORLD_MODEL.value}, not {example.role.value}")
    target = codec.encode(target_text(example.target)) + ([codec.eos_id] if codec.eos_id is not None else [])
    return prompt + target, [IGNORE] * len(prompt) + target


def batches(rows: list[tuple[list[int], list[int]]], size: int, pad_id: int, rng: np.random.Generator):
    """Shuffled, right-padded batches of (ids, labels) rows, as model inputs."""
    order = rng.permutation(len(rows))
    for start in range(0, len(rows), size):
        chosen = [rows[int(i)] for i in order[start : start + size]]
        width = max(len(ids) for ids, _ in chosen)
        ids = torch.full((len(chosen), width), pad_id, dtype=torch.long)
        labels = torch.full((len(chosen), width), IGNORE, dtype=torch.long)
        mask = torch.zeros((len(chosen), width), dtype=torch.long)
        for row, (x, y) in enumerate(chosen):
            ids[row, : len(x)], labels[row, : len(y)], mask[row, : len(x)] = torch.tensor(x), torch.tensor(y), 1
        yield {"input_ids": ids, "attention_mask": mask, "labels": labels}


def _base_model(model: str, device: str, qlora: bool):
    if not qlora:
        return load_hf_model(model, device, "float32")
    if device != "cuda" or not torch.cuda.is_available():
        raise UsageError("--qlora loads the base in 4 bits with bitsandbytes, which needs a CUDA device (--device cuda)")
    from peft import prepare_model_for_kbit_training
    from transformers import AutoModelForCausalLM, AutoTokenizer, BitsAndBytesConfig

    quant = BitsAndBytesConfig(load_in_4bit=True, bnb_4bit_quant_type="nf4", bnb_4bit_compute_dtype=torch.bfloat16)
    net = AutoModelForCausalLM.from_pretrained(model, quantization_config=quant, local_files_only=True)
    return prepare_model_for_kbit_training(net), HFCodec(AutoTokenizer.from_pretrained(model, local_files_only=True))


def adapted_model(cfg: LoraTrainConfig, adapter: str | None = None):
    """(base model with trainable adapters, codec): new adapters of rank `cfg.r`, or (`adapter`) a saved adapter's, trained on."""
    try:
        from peft import LoraConfig, PeftModel, get_peft_model
    except ImportError:
        raise UsageError("LoRA training needs peft and accelerate: pip install -e '.[lora]'") from None
    if cfg.r < 1:
        raise UsageError(f"--lora-r must be 1 or more, not {cfg.r}")
    base, codec = _base_model(cfg.model, cfg.device, cfg.qlora)
    if adapter is not None:
        return PeftModel.from_pretrained(base, adapter, is_trainable=True), codec
    lora = LoraConfig(r=cfg.r, lora_alpha=cfg.alpha, lora_dropout=cfg.dropout, target_modules="all-linear", task_type="CAUSAL_LM")
    return get_peft_model(base, lora), codec


def token_rows(examples: list[Example], codec: HFCodec, frame: PlainFrame, cfg: LoraTrainConfig) -> tuple[list, int]:
    """(rows of (ids, labels) that fit in `cfg.max_tokens`, how many did not)."""
    rows = [example_tokens(e, codec, frame, cfg.history) for e in examples]
    kept = [r for r in rows if len(r[0]) <= cfg.max_tokens]
    if not kept:
        raise UsageError(f"no training example fits in --max-tokens {cfg.max_tokens}")
    return kept, len(rows) - len(kept)


def fit_adapter(model, accelerator, rows: list, pad_id: int, cfg: LoraTrainConfig, rng: np.random.Generator, log: dict,
                desc: str = "train lora", progress: bool = True) -> None:  # fmt: skip
    """`cfg.epochs` passes over `rows` with a fresh AdamW on the adapters (warm-up, then cosine to
    `min_lr_fraction`), `model` already prepared by `accelerator`; each step's loss and rate appended to `log`."""
    optimizer = accelerator.prepare(torch.optim.AdamW([p for p in model.parameters() if p.requires_grad], lr=cfg.lr))
    total = max(1, int(np.ceil(cfg.epochs * len(rows) / cfg.batch_size)))
    first = len(log["step"])
    bar = tqdm(total=total, desc=desc, unit="step", leave=False, disable=not progress or not accelerator.is_main_process)
    model.train()
    step = 0
    while step < total:
        for batch in batches(rows, cfg.batch_size, pad_id, rng):
            if step >= total:
                break
            lr = lr_at(step, total, cfg.lr, cfg.warmup_steps, cfg.min_lr_fraction)
            for group in optimizer.param_groups:
                group["lr"] = lr
            loss = model(**{k: v.to(accelerator.device) for k, v in batch.items()}).loss
            optimizer.zero_grad(set_to_none=True)
            accelerator.backward(loss)
            optimizer.step()
            log["step"].append(first + step), log["loss"].append(float(loss.detach())), log["lr"].append(lr)
            step += 1
            bar.set_postfix(loss=f"{np.mean(log['loss'][-20:]):.3f}")
            bar.update(1)
    bar.close()
    model.eval()


def new_log() -> dict[str, list]:
    return {"step": [], "loss": [], "lr": [], "val_step": [], "val_loss": []}


def save_adapter(out: Path, model, accelerator, manifest: dict, log: dict) -> None:
    """The adapter (`adapter_config.json`, `adapter_model.safetensors`), `manifest.json`, `loss.json`
    and `loss.png`, written by the main process."""
    if not accelerator.is_main_process:
        return
    out.mkdir(parents=True, exist_ok=True)
    accelerator.unwrap_model(model).save_pretrained(out)
    trainable = sum(p.numel() for p in model.parameters() if p.requires_grad)
    about = {"kind": "lora_adapter", **manifest, "versions": versions(), "trainable_parameters": trainable, "steps": len(log["step"]),
             "first_loss": log["loss"][0], "final_loss": float(np.mean(log["loss"][-10:]))}  # fmt: skip
    (out / "manifest.json").write_text(json.dumps(about, indent=2, default=str) + "\n")
    (out / "loss.json").write_text(json.dumps(log) + "\n")
    plot_loss(log, out / "loss.png")


def data_card(examples: list[Example]) -> dict:
    tasks = sorted({e.task_id for e in examples})
    return {"tasks": len(tasks), "examples": len(examples), "first_task_ids": tasks[:20]}


def train_lora(cfg: LoraTrainConfig, examples: list[Example] | None = None, progress: bool = True, stage: str = "supervised",
               data: dict | None = None) -> Path:  # fmt: skip
    """Fit new adapters on `examples` (default: the training data's supervised examples, `max_examples`
    of them); the adapter folder. `stage` and `data` (the examples' card) go into the manifest."""
    try:
        from accelerate import Accelerator
    except ImportError:
        raise UsageError("LoRA training needs peft and accelerate: pip install -e '.[lora]'") from None
    torch.manual_seed(cfg.seed)
    rng = np.random.default_rng(cfg.seed)
    if examples is None:
        examples = cfg.data.examples("train")
    if cfg.max_examples is not None:
        examples = [examples[int(i)] for i in sorted(rng.permutation(len(examples))[: cfg.max_examples])]
    model, codec = adapted_model(cfg)
    frame = chat_frame(codec.hf)
    rows, left_out = token_rows(examples, codec, frame, cfg)
    accelerator = Accelerator(cpu=cfg.device == "cpu")
    model = accelerator.prepare(model)
    log, t0 = new_log(), time.perf_counter()
    fit_adapter(model, accelerator, rows, codec.pad_id, cfg, rng, log, progress=progress)
    manifest = {"stage": stage, "base_model": cfg.model, "config": asdict(cfg), "seed": cfg.seed, "examples": len(rows),
                "left_out_longer_than_max_tokens": left_out, "wall_s": time.perf_counter() - t0, "chat_template": frame.chat,
                "data": data or data_card(examples)}  # fmt: skip
    save_adapter(Path(cfg.out), model, accelerator, manifest, log)
    return Path(cfg.out)
