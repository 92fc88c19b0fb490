"""Tiny random Hugging Face causal LMs with tokenizers of their own, saved to a folder as
`save_pretrained` writes them: what `--model PATH` reads, without the hub.

Two architectures with two kinds of tokenizer: a Llama with a SentencePiece-like BPE (metaspace
pieces, `<s>`/`</s>`, a chat template) and a GPT-2 with a byte-level BPE (`<|endoftext|>` as bos
and eos, no template). The tokenizers are trained here on the kitchen task's prompt and plan, so
script lines are spelled in several pieces each, as a real model's tokenizer spells them.
"""

from __future__ import annotations

from pathlib import Path

from tokenizers import Tokenizer, decoders, models, pre_tokenizers, trainers
from transformers import GPT2Config, GPT2LMHeadModel, LlamaConfig, LlamaForCausalLM, PreTrainedTokenizerFast

from embodied.state.declared import declared_state
from planner.lm.text import prompt_text, target_text
from tests.support.kitchen import SPEC, kitchen_task

ARCHITECTURES = ("llama", "gpt2")
CHAT_TEMPLATE = (
    "{{ bos_token }}{% for m in messages %}<|{{ m['role'] }}|>\n{{ m['content'] }}<|end|>\n{% endfor %}"
    "{% if add_generation_prompt %}<|assistant|>\n{% endif %}"
)


def corpus() -> list[str]:
    task = kitchen_task()
    graph = declared_state(SPEC).to_graph()
    return [prompt_text(task.title, task.description, graph, ("Grab failed: the cup is not within reach.",), 3, task.expert_plan),
            target_text(task.expert_plan)] * 4  # fmt: skip


def _tokenizer(arch: str) -> PreTrainedTokenizerFast:
    if arch == "gpt2":
        special = ["<|endoftext|>"]
        tok = Tokenizer(models.BPE())
        tok.pre_tokenizer = pre_tokenizers.ByteLevel(add_prefix_space=False)
        tok.decoder = decoders.ByteLevel()
        alphabet = pre_tokenizers.ByteLevel.alphabet()
    else:
        special = ["<unk>", "<s>", "</s>", "<|user|>", "<|assistant|>", "<|end|>"]
        tok = Tokenizer(models.BPE(unk_token="<unk>", byte_fallback=False))
        tok.pre_tokenizer = pre_tokenizers.Metaspace()
        tok.decoder = decoders.Metaspace()
        alphabet = [chr(c) for c in range(32, 127)] + ["\n", "▁"]
    tok.train_from_iterator(corpus(), trainers.BpeTrainer(vocab_size=400, special_tokens=special, initial_alphabet=alphabet))
    if arch == "gpt2":
        return PreTrainedTokenizerFast(tokenizer_object=tok, bos_token="<|endoftext|>", eos_token="<|endoftext|>")
    fast = PreTrainedTokenizerFast(tokenizer_object=tok, bos_token="<s>", eos_token="</s>", unk_token="<unk>")
    fast.chat_template = CHAT_TEMPLATE
    return fast


def save_tiny_model(folder: Path, arch: str, seed: int = 0) -> Path:
    """A random `arch` model (a few thousand parameters) and its tokenizer in `folder`."""
    import torch

    tokenizer = _tokenizer(arch)
    torch.manual_seed(seed)
    size = dict(vocab_size=len(tokenizer), bos_token_id=tokenizer.bos_token_id, eos_token_id=tokenizer.eos_token_id)
    if arch == "gpt2":
        model = GPT2LMHeadModel(GPT2Config(n_embd=32, n_layer=2, n_head=2, n_positions=4096, **size))
    else:
        model = LlamaForCausalLM(LlamaConfig(hidden_size=32, intermediate_size=64, num_hidden_layers=2, num_attention_heads=2,
                                             num_key_value_heads=2, max_position_embeddings=4096, **size))  # fmt: skip
    folder = Path(folder)
    model.save_pretrained(folder)
    tokenizer.save_pretrained(folder)
    return folder
