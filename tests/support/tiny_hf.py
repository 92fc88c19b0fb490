"""Tiny random Hugging Face models for the tests: `examples/tiny_hf_model.py`'s, with tokenizers
trained on the kitchen task's prompt and plan (quicker than the small dataset's)."""

from __future__ import annotations

from pathlib import Path

from embodied.state.declared import declared_state
from examples.tiny_hf_model import ARCHITECTURES
from examples.tiny_hf_model import save_tiny_model as _save
from planner.lm.text import prompt_text, target_text
from tests.support.kitchen import SPEC, kitchen_task

__all__ = ["ARCHITECTURES", "save_tiny_model"]


def corpus() -> list[str]:
    task = kitchen_task()
    graph = declared_state(SPEC).to_graph()
    return [prompt_text(task.title, task.description, graph, ("Grab failed: the cup is not within reach.",), 3, task.expert_plan),
            target_text(task.expert_plan)] * 4  # fmt: skip


def save_tiny_model(folder: Path, arch: str, seed: int = 0) -> Path:
    return _save(folder, arch, corpus(), seed)
