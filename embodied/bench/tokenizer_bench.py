"""`embodied bench tokenizer`: does a planner's tokenizer lose words of the tasks it is given?

For each split (the four of the dataset and `validation`), every task's text as the planner reads
it (title, description, scene lines; `planner.training.examples.Example.text`) and its expert plan
is tokenized with the checkpoint's tokenizer. Figures per split: the `[unk]` rate (the share of
tokens that are `[unk]`; 0 means no word is lost), how many tasks have any `[unk]`, the words that
became `[unk]` most often, and tokens per task.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import asdict, dataclass, replace
from pathlib import Path

from embodied.bench.results import write_bench
from embodied.paths import ASSETS_DIR
from embodied.tasks.dataset import EVAL_SPLITS


@dataclass(frozen=True)
class TokenizerBenchConfig:
    checkpoint: str = str(ASSETS_DIR / "checkpoints" / "planner-equilibrium")
    splits: tuple[str, ...] = EVAL_SPLITS
    tasks_per_split: int | None = None  # the first N tasks of each split (None: all)
    history: int = 3


def split_figures(tok, texts: list[str]) -> dict:
    """The `[unk]` figures of one split's texts."""
    unknown: Counter = Counter()
    tokens, unk, tasks_with_unk = 0, 0, 0
    for text in texts:
        ids = tok.encode(text)
        tokens, unk = tokens + len(ids), unk + ids.count(tok.unk_id)
        lost = [w for w in text.split() if tok.unk_id in tok.encode(w)]
        unknown.update(w.lower().strip(".,;:") for w in lost)
        tasks_with_unk += bool(lost)
    return {"tasks": len(texts), "unk_rate": unk / tokens if tokens else 0.0, "tasks_with_unk": tasks_with_unk,
            "most_lost": dict(unknown.most_common(10)), "tokens_per_task": tokens / len(texts) if texts else 0.0}  # fmt: skip


def run(cfg: TokenizerBenchConfig) -> dict:
    from embodied.tasks.splits import split_tasks
    from planner.lm.tokenizer import PlanTokenizer
    from planner.training.examples import example_of

    tok = PlanTokenizer.load(Path(cfg.checkpoint))
    out = {}
    for split in cfg.splits:
        tasks = sorted(split_tasks(split), key=lambda t: t.id)[: cfg.tasks_per_split]
        out[split] = split_figures(tok, [example_of(t).text(cfg.history) for t in tasks])
    return {"checkpoint": cfg.checkpoint, "vocab_size": tok.vocab_size, "splits": out}


def main(quick: bool, out: Path, workers: int | None = None, checkpoint: str | None = None) -> dict:
    """The bench's entry point; runs in this process (`workers` unused). `checkpoint`: a planner's
    folder (default: the committed equilibrium planner)."""
    cfg = TokenizerBenchConfig(**({"checkpoint": str(checkpoint)} if checkpoint else {}))
    if quick:
        cfg = replace(cfg, tasks_per_split=8)
    result = {"config": asdict(cfg), **run(cfg)}
    return write_bench(out, "tokenizer", cfg, None, result)
