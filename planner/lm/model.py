"""The planner's language model: a `transformers` LlamaForCausalLM trained from scratch, and its
checkpoint folder.

A checkpoint folder holds `config.json` and `model.safetensors` (Hugging Face's own format, so
any local Hugging Face checkpoint of a causal LM loads the same way; weights stored in float16
and run in float32), `tokenizer.json` (the domain tokenizer) and `manifest.json` (the training config, seed, data and versions that made
it). `checkpoint_hash` identifies the weights for evaluation run identities.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path

import torch
from transformers import AutoModelForCausalLM, LlamaConfig, LlamaForCausalLM, PreTrainedModel
from transformers.utils import logging as hf_logging

from embodied.errors import UsageError
from planner.lm.tokenizer import PlanTokenizer


class CheckpointKind(StrEnum):
    """What a checkpoint's model is for, as its manifest's `kind` records it."""

    PLANNER = "planner"  # `embodied train supervised | planner`; read by --checkpoint
    WORLD_MODEL = "world_model"  # `embodied train world-model`; read by --world-model


MADE_BY = {CheckpointKind.PLANNER: "embodied train supervised", CheckpointKind.WORLD_MODEL: "embodied train world-model"}
READ_BY = {CheckpointKind.PLANNER: "--checkpoint", CheckpointKind.WORLD_MODEL: "--world-model"}


@dataclass(frozen=True)
class ModelConfig:
    """A small Llama; the defaults are about 2.5M parameters (with a ~1,300-token vocabulary)."""

    hidden: int = 192
    layers: int = 4
    heads: int = 4
    intermediate: int = 512
    max_positions: int = 1536  # tokens: the longest prompt (a big house with feedback and a draft) plus the plan

    def llama(self, tokenizer: PlanTokenizer) -> LlamaConfig:
        return LlamaConfig(
            vocab_size=tokenizer.vocab_size, hidden_size=self.hidden, intermediate_size=self.intermediate,
            num_hidden_layers=self.layers, num_attention_heads=self.heads, num_key_value_heads=self.heads,
            max_position_embeddings=self.max_positions, pad_token_id=tokenizer.pad_id, bos_token_id=tokenizer.bos_id,
            eos_token_id=tokenizer.eos_id, tie_word_embeddings=True,
        )  # fmt: skip


def build_model(cfg: ModelConfig, tokenizer: PlanTokenizer, seed: int) -> LlamaForCausalLM:
    """A freshly initialised model; the same seed gives the same weights."""
    torch.manual_seed(seed)
    return LlamaForCausalLM(cfg.llama(tokenizer))


def parameter_count(model: torch.nn.Module) -> int:
    return sum(p.numel() for p in model.parameters())


def set_threads(threads: int | None = None) -> int:
    """Torch's CPU threads: `threads`, else $EMBODIED_TORCH_THREADS, else one per core. Two threads
    spin-wait on a loaded 2-core machine unless OMP_WAIT_POLICY=PASSIVE (set here if unset, though
    it only takes effect when set before torch starts its thread pool)."""
    os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
    n = threads or int(os.environ.get("EMBODIED_TORCH_THREADS", 0)) or max(1, os.cpu_count() or 1)
    torch.set_num_threads(n)
    return n


def save_checkpoint(folder: Path, model: PreTrainedModel, tokenizer: PlanTokenizer, manifest: dict) -> Path:
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    hf_logging.disable_progress_bar()
    dtype = next(model.parameters()).dtype
    model.to(torch.float16).save_pretrained(folder, safe_serialization=True)  # half the bytes of committed checkpoints
    model.to(dtype)
    tokenizer.save(folder)
    (folder / "manifest.json").write_text(json.dumps(manifest, indent=2, default=str) + "\n")
    return folder


def load_checkpoint(
    folder: Path, device: str = "cpu", kind: CheckpointKind = CheckpointKind.PLANNER
) -> tuple[PreTrainedModel, PlanTokenizer, dict]:
    """(model in eval mode, tokenizer, manifest) from a checkpoint folder of `kind`. A folder that is
    not a checkpoint, holds a damaged one, or one of the other kind (by its manifest; a manifest
    without a kind is any Hugging Face causal LM's, taken as it is) is refused in one line that
    says what to give instead."""
    folder, made_by = Path(folder), MADE_BY[kind]
    missing = [n for n in ("config.json", "model.safetensors", "tokenizer.json") if not (folder / n).is_file()]
    if missing:
        raise UsageError(f"{folder} is not a checkpoint (missing {', '.join(missing)}); make one with `{made_by}`")
    try:
        manifest = json.loads((folder / "manifest.json").read_text()) if (folder / "manifest.json").is_file() else {}
        written = manifest.get("kind")
        if written is not None and written != kind:
            other = CheckpointKind(written) if written in tuple(CheckpointKind) else None
            use = f"; give it to {READ_BY[other]}" if other else ""
            raise UsageError(f"{folder} holds a {written} checkpoint, not a {kind} one{use}")
        hf_logging.disable_progress_bar()  # one bar per episode's planner would bury the evaluation's own
        model = AutoModelForCausalLM.from_pretrained(folder).float().to(device).eval()  # weights are stored in float16
        tokenizer = PlanTokenizer.load(folder)
    except UsageError:
        raise
    except Exception as e:  # a truncated safetensors file, an invalid config.json or tokenizer: never a traceback
        reason = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        raise UsageError(f"{folder} holds a damaged checkpoint ({type(e).__name__}: {reason[:160]}); make it again with `{made_by}`") from e
    return model, tokenizer, manifest


def checkpoint_hash(folder: Path) -> str:
    """A short hash of a checkpoint's weights and tokenizer."""
    h = hashlib.sha1()
    for name in ("model.safetensors", "tokenizer.json"):
        h.update((Path(folder) / name).read_bytes())
    return h.hexdigest()[:16]
