"""A tiny random Hugging Face causal LM with a tokenizer of its own, saved as `save_pretrained`
writes one: a stand-in for your model, to try `--model` and LoRA training as written.

    python examples/tiny_hf_model.py runs/models/tiny-llama            # Llama, SentencePiece-like BPE, a chat template
    python examples/tiny_hf_model.py runs/models/tiny-gpt2 --arch gpt2  # GPT-2, byte-level BPE, no template

Its weights are random (it plans nonsense, in well-formed lines when constrained); its tokenizer
is trained here on the prompts and plans of a few training tasks, so script lines are spelled in
several pieces each, as a real model's tokenizer spells them. The tests build their models with it.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

from tokenizers import Tokenizer, decoders, models, pre_tokenizers, trainers

ARCHITECTURES = ("llama", "gpt2")
CHAT_TEMPLATE = (
    "{{ bos_token }}{% for m in messages %}<|{{ m['role'] }}|>\n{{ m['content'] }}<|end|>\n{% endfor %}"
    "{% if add_generation_prompt %}<|assistant|>\n{% endif %}"
)


def training_texts(n: int = 4) -> list[str]:
    """Prompts and expert plans of `n` training tasks of the small dataset (a few seconds to build)."""
    from embodied.tasks.dataset import DatasetConfig, iter_tasks
    from embodied.tasks.spec import TaskSpec
    from planner.lm.text import prompt_text, target_text
    from planner.training.examples import start_graph

    tasks = [t for t in iter_tasks(DatasetConfig.small(), ("train",)) if isinstance(t, TaskSpec)][:n]
    return [text for t in tasks for text in (prompt_text(t.title, t.description, start_graph(t)), target_text(t.expert_plan))]


def build_tokenizer(arch: str, texts: Sequence[str], vocab_size: int = 400):
    from transformers import PreTrainedTokenizerFast

    if arch == "gpt2":
        special, tok = ["<|endoftext|>"], Tokenizer(models.BPE())
        tok.pre_tokenizer, tok.decoder = pre_tokenizers.ByteLevel(add_prefix_space=False), decoders.ByteLevel()
        alphabet = pre_tokenizers.ByteLevel.alphabet()
    else:
        special = ["<unk>", "<s>", "</s>", "<|user|>", "<|assistant|>", "<|end|>"]
        tok = Tokenizer(models.BPE(unk_token="<unk>"))
        tok.pre_tokenizer, tok.decoder = pre_tokenizers.Metaspace(), decoders.Metaspace()
        alphabet = [chr(c) for c in range(32, 127)] + ["\n", "▁"]
    tok.train_from_iterator(list(texts), trainers.BpeTrainer(vocab_size=vocab_size, special_tokens=special, initial_alphabet=alphabet))
    if arch == "gpt2":
        return PreTrainedTokenizerFast(tokenizer_object=tok, bos_token="<|endoftext|>", eos_token="<|endoftext|>")
    fast = PreTrainedTokenizerFast(tokenizer_object=tok, bos_token="<s>", eos_token="</s>", unk_token="<unk>")
    fast.chat_template = CHAT_TEMPLATE
    return fast


def save_tiny_model(folder: Path, arch: str = "llama", texts: Sequence[str] | None = None, seed: int = 0) -> Path:
    """A random `arch` model (about 30k parameters) and its tokenizer (trained on `texts`, default `training_texts()`) in `folder`."""
    import torch
    from transformers import GPT2Config, GPT2LMHeadModel, LlamaConfig, LlamaForCausalLM
    from transformers.utils import logging as hf_logging

    if arch not in ARCHITECTURES:
        raise SystemExit(f"unknown architecture {arch!r}; valid: {', '.join(ARCHITECTURES)}")
    tokenizer = build_tokenizer(arch, texts if texts is not None else training_texts())
    torch.manual_seed(seed)
    size = dict(vocab_size=len(tokenizer), bos_token_id=tokenizer.bos_token_id, eos_token_id=tokenizer.eos_token_id)
    if arch == "gpt2":
        model = GPT2LMHeadModel(GPT2Config(n_embd=32, n_layer=2, n_head=2, n_positions=4096, **size))
    else:
        model = LlamaForCausalLM(LlamaConfig(hidden_size=32, intermediate_size=64, num_hidden_layers=2, num_attention_heads=2,
                                             num_key_value_heads=2, max_position_embeddings=4096, **size))  # fmt: skip
    hf_logging.disable_progress_bar()
    folder = Path(folder)
    model.save_pretrained(folder)
    tokenizer.save_pretrained(folder)
    return folder


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", help="the folder to write")
    parser.add_argument("--arch", choices=ARCHITECTURES, default="llama")
    args = parser.parse_args()
    print(f"wrote {save_tiny_model(Path(args.out), args.arch)}: config.json, model.safetensors, tokenizer files")
