"""LoRA fine-tuning of any local Hugging Face causal LM as the supervised planner (`peft`, `accelerate`).

    embodied train supervised --model PATH --lora-r 8 --out runs/train/lora [--qlora] [--max-examples N]
    embodied evaluate --planner equilibrium --model PATH --lora runs/train/lora ...

The examples are the supervised stage's (`TrainingData`: task, scene, Null feedback and draft ->
the expert plan), with the scene's own ids, tokenized exactly as the planners read them at
inference (`planner.lm.planners`): the model's bos and its chat template's text around the
prompt where it has one, the prompt prefix, the draft header, the draft, then the target and the
model's end-of-sequence token; the loss counts the target only. Low-rank adapters of rank `r`
go on every linear layer (`peft`'s "all-linear"); the base weights stay frozen. `qlora` loads the
base in 4 bits (`bitsandbytes`, a CUDA device only). The loop runs under `accelerate`, so
`accelerate launch -m embodied.cli train supervised --model ...` trains on several GPUs and a
plain run on one device. Written to `out`: the adapter (`adapter_config.json`,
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
from planner.lm.prompt_frame import PlainFrame, chat_frame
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
    """(input ids, labels) of one example, in the pieces the planners feed at inference; labels IGNORE on the prompt."""
    head, header = prompt_parts(example.title, example.description, example.graph, example.feedback, history)
    prompt = codec.prefix_ids(frame.before + head) + codec.encode(header) + codec.encode(draft_text(example.draft))
    prompt += codec.encode(frame.after) if frame.after else []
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


def _base_model(cfg: LoraTrainConfig):
    if not cfg.qlora:
        return load_hf_model(cfg.model, cfg.device, "float32")
    if cfg.device != "cuda" or not torch.cuda.is_available():
        raise UsageError("--qlora loads the base in 4 bits with bitsandbytes, which needs a CUDA device (--device cuda)")
    from peft import prepare_model_for_kbit_training
    from transformers import AutoModelForCausalLM, AutoTokenizer, BitsAndBytesConfig

    quant = BitsAndBytesConfig(load_in_4bit=True, bnb_4bit_quant_type="nf4", bnb_4bit_compute_dtype=torch.bfloat16)
    net = AutoModelForCausalLM.from_pretrained(cfg.model, quantization_config=quant, local_files_only=True)
    return prepare_model_for_kbit_training(net), HFCodec(AutoTokenizer.from_pretrained(cfg.model, local_files_only=True))


def train_lora(cfg: LoraTrainConfig, examples: list[Example] | None = None, progress: bool = True) -> Path:
    """Fit the adapters on `examples` (default: the training data, `max_examples` of it); the adapter folder."""
    try:
        from accelerate import Accelerator
        from peft import LoraConfig, get_peft_model
    except ImportError:
        raise UsageError("LoRA training needs peft and accelerate: pip install -e '.[lora]'") from None
    if cfg.r < 1:
        raise UsageError(f"--lora-r must be 1 or more, not {cfg.r}")
    torch.manual_seed(cfg.seed)
    rng = np.random.default_rng(cfg.seed)
    if examples is None:
        examples = cfg.data.examples("train")
    if cfg.max_examples is not None:
        examples = [examples[int(i)] for i in sorted(rng.permutation(len(examples))[: cfg.max_examples])]
    base, codec = _base_model(cfg)
    frame = chat_frame(codec.hf)
    rows = [example_tokens(e, codec, frame, cfg.history) for e in examples]
    kept = [r for r in rows if len(r[0]) <= cfg.max_tokens]
    if not kept:
        raise UsageError(f"no training example fits in --max-tokens {cfg.max_tokens}")
    lora = LoraConfig(r=cfg.r, lora_alpha=cfg.alpha, lora_dropout=cfg.dropout, target_modules="all-linear", task_type="CAUSAL_LM")
    model = get_peft_model(base, lora)
    accelerator = Accelerator(cpu=cfg.device == "cpu")
    optimizer = torch.optim.AdamW([p for p in model.parameters() if p.requires_grad], lr=cfg.lr)
    model, optimizer = accelerator.prepare(model, optimizer)
    total = max(1, int(np.ceil(cfg.epochs * len(kept) / cfg.batch_size)))
    log: dict[str, list] = {"step": [], "loss": [], "lr": [], "val_step": [], "val_loss": []}
    step, t0 = 0, time.perf_counter()
    bar = tqdm(total=total, desc="train lora", unit="step", disable=not progress or not accelerator.is_main_process)
    model.train()
    while step < total:
        for batch in batches(kept, cfg.batch_size, codec.pad_id, rng):
            if step >= total:
                break
            lr = lr_at(step, total, cfg.lr, cfg.warmup_steps, cfg.min_lr_fraction)
            for group in optimizer.param_groups:
                group["lr"] = lr
            loss = model(**{k: v.to(accelerator.device) for k, v in batch.items()}).loss
            optimizer.zero_grad(set_to_none=True)
            accelerator.backward(loss)
            optimizer.step()
            log["step"].append(step), log["loss"].append(float(loss.detach())), log["lr"].append(lr)
            step += 1
            bar.set_postfix(loss=f"{np.mean(log['loss'][-20:]):.3f}")
            bar.update(1)
    bar.close()
    out = Path(cfg.out)
    if accelerator.is_main_process:
        out.mkdir(parents=True, exist_ok=True)
        accelerator.unwrap_model(model).save_pretrained(out)
        trainable = sum(p.numel() for p in model.parameters() if p.requires_grad)
        tasks = sorted({e.task_id for e in examples})
        manifest = {"kind": "lora_adapter", "stage": "supervised", "base_model": cfg.model, "config": asdict(cfg), "seed": cfg.seed,
                    "versions": versions(), "examples": len(kept), "left_out_longer_than_max_tokens": len(rows) - len(kept),
                    "trainable_parameters": trainable, "steps": step, "wall_s": time.perf_counter() - t0,
                    "first_loss": log["loss"][0], "final_loss": float(np.mean(log["loss"][-10:])), "chat_template": frame.chat,
                    "data": {"tasks": len(tasks), "first_task_ids": tasks[:20]}}  # fmt: skip
        (out / "manifest.json").write_text(json.dumps(manifest, indent=2, default=str) + "\n")
        (out / "loss.json").write_text(json.dumps(log) + "\n")
        plot_loss(log, out / "loss.png")
    return out
