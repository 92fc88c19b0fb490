"""Any local Hugging Face causal LM as the planners' model (`--model PATH`).

`load_hf_model` reads a folder with `config.json`, weights and a tokenizer through
`AutoModelForCausalLM` / `AutoTokenizer` (never the hub: `local_files_only`), in the dtype and on
the device asked, and with `lora` an adapter over it (`peft`, merged into the weights for speed).
`HFCodec` gives the model's tokenizer the few methods the planners' decoding uses
(`encode`, `decode_lines`, `ended`, the special ids), so the supervised, self-refine and
equilibrium planners run on it unchanged; the grammar that constrains it is
`planner.lm.line_grammar.LineGrammar`. `model_hash` identifies the weights for run identities
without reading gigabytes: the config, the weight files' names and sizes, the adapter's bytes.
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterable
from pathlib import Path

import torch

from embodied.errors import UsageError
from planner.lm.text import END, script_lines

DTYPES = {"float32": torch.float32, "bfloat16": torch.bfloat16, "float16": torch.float16}
WEIGHT_SUFFIXES = (".safetensors", ".bin", ".pt")
ENDED_TAIL_TOKENS = 8  # `END` and the newline before it are at most a few pieces of any tokenizer


class HFCodec:
    """A Hugging Face tokenizer with the planners' interface (ids of plain text, no special tokens added)."""

    def __init__(self, tokenizer):
        self.hf = tokenizer
        self.eos_id = tokenizer.eos_token_id
        self.bos_id = tokenizer.bos_token_id  # None for models without one (GPT-2's is its eos, and it has one)
        self.pad_id = tokenizer.pad_token_id if tokenizer.pad_token_id is not None else self.eos_id
        self.end_id = self.eos_id  # END is several tokens here: `ended` reads the text

    @property
    def vocab_size(self) -> int:
        return len(self.hf)

    def encode(self, text: str) -> list[int]:
        return self.hf.encode(text, add_special_tokens=False)

    def prefix_ids(self, text: str) -> list[int]:
        """A prompt's first tokens: the model's bos (when it has one and the text does not start with it), then the text."""
        ids = self.encode(text)
        return [self.bos_id, *ids] if self.bos_id is not None and ids[:1] != [self.bos_id] else ids

    def text(self, ids: Iterable[int]) -> str:
        return self.hf.decode(list(ids), skip_special_tokens=True)

    def decode_lines(self, ids: Iterable[int]) -> tuple[list[str], bool]:
        """(script lines, ended): the text up to an `END` line, blank lines dropped. Without END (the
        token budget ran out) a last line the newline did not finish is dropped: a line is several
        pieces here, and one cut in the middle would be executed as a malformed line."""
        text = self.text(ids)
        raw = text.splitlines()
        lines, ended = script_lines(raw)
        if not ended and raw and not text.endswith("\n"):
            lines, _ = script_lines(raw[:-1])
        return lines, ended

    def ended(self, ids: list[int]) -> bool:
        """Whether decoding may stop: end of sequence, or a line `END` written. Decoding asks after
        every token, so only the last `ENDED_TAIL_TOKENS` are read (an END line earlier would have
        stopped it already): reading the whole text each time made a long plan's decoding quadratic."""
        if ids and ids[-1] == self.eos_id:
            return True
        tail = ids[-ENDED_TAIL_TOKENS:]
        lines = self.text(tail).splitlines()
        return END in (x.strip() for x in (lines[1:] if len(ids) > len(tail) else lines))  # a cut first line is no END line


def _check_folder(folder: Path) -> None:
    if not (folder / "config.json").is_file():
        raise UsageError(f"--model {folder} is not a Hugging Face model folder (no config.json); give a folder save_pretrained wrote")
    if not any(p.suffix in WEIGHT_SUFFIXES for p in folder.iterdir()):
        raise UsageError(f"--model {folder} holds no weights (*.safetensors or *.bin)")


def load_hf_model(model: str, device: str = "cpu", dtype: str = "float32", lora: str | None = None):
    """(model in eval mode, codec) of a local Hugging Face causal LM folder, with an optional LoRA adapter."""
    from transformers import AutoModelForCausalLM, AutoTokenizer
    from transformers.utils import logging as hf_logging

    folder = Path(model)
    if not folder.is_dir():
        raise UsageError(f"--model {folder} is not a folder")
    _check_folder(folder)
    if device == "cuda" and not torch.cuda.is_available():
        raise UsageError("--model-device cuda: no CUDA device is visible here; use --model-device cpu")
    hf_logging.disable_progress_bar()
    try:
        tokenizer = AutoTokenizer.from_pretrained(folder, local_files_only=True)
        net = AutoModelForCausalLM.from_pretrained(folder, dtype=DTYPES[dtype], local_files_only=True)
    except (OSError, ValueError) as e:
        raise UsageError(f"--model {folder} does not load ({type(e).__name__}: {str(e).splitlines()[0][:160]})") from None
    if lora:
        net = _with_adapter(net, Path(lora))
    return net.to(device).eval(), HFCodec(tokenizer)


def _with_adapter(net, adapter: Path):
    try:
        from peft import PeftModel
    except ImportError:
        raise UsageError("--lora needs peft: pip install -e '.[lora]'") from None
    if not (adapter / "adapter_config.json").is_file():
        raise UsageError(f"--lora {adapter} is not an adapter folder (no adapter_config.json); `embodied train ... --lora-r` writes one")
    return PeftModel.from_pretrained(net, adapter).merge_and_unload()


def model_hash(model: str, lora: str | None = None) -> str:
    """A short hash of a model folder (config, tokenizer files, weight files' names and sizes) and its adapter's bytes."""
    h = hashlib.sha1()
    for path in sorted(Path(model).iterdir()):
        if path.suffix in WEIGHT_SUFFIXES:
            h.update(f"{path.name}:{path.stat().st_size}".encode())
        elif path.is_file() and path.suffix in (".json", ".model", ".txt"):
            h.update(path.read_bytes())
    if lora:
        for path in sorted(Path(lora).iterdir()):
            if path.is_file():
                h.update(path.read_bytes())
    return h.hexdigest()[:16]
