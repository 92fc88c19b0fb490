"""Fresh houses: procedural seeds no dataset, training run or fix has ever used.

The held-out splits' houses (seeds 100-107) are fixed, so every bug found in them and fixed since
makes them a little less held out. `fresh_dataset(n, seed)` draws `n` seeds from a range far
from every seed the project uses (`FRESH_SEEDS`), builds their tasks with the dataset builder's
own rules (the training templates as `novel_scene`, the held-out ones as `both_novel`) and caches
the dataset folder by (n, seed), rebuilt when the generator has changed one of its houses since,
so anyone can check how skills and planners generalize to houses nobody has looked at:

    embodied evaluate --planner oracle --fresh-scenes 20 --seed 7 --split novel_scene --json ...
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np

from embodied.errors import UsageError
from embodied.tasks.dataset import DatasetConfig, build_dataset, check_fresh, load_split
from embodied.tasks.spec import StaleTaskError

FRESH_SEEDS = range(1_000_000, 2**31 - 1)  # procedural seeds below 1,000,000 are the project's (datasets, training houses)
FRESH_SPLITS = ("novel_scene", "both_novel")  # a fresh house is never a training house
FRESH_ROOT = "runs/fresh"


def fresh_seeds(n: int, seed: int) -> tuple[int, ...]:
    """`n` distinct house seeds drawn from `FRESH_SEEDS` with `seed`, sorted."""
    if n < 1:
        raise UsageError(f"--fresh-scenes must be at least 1, not {n}")
    rng = np.random.default_rng([seed, 0xF5E5])
    drawn: set[int] = set()
    while len(drawn) < n:
        drawn.add(int(rng.integers(FRESH_SEEDS.start, FRESH_SEEDS.stop)))
    return tuple(sorted(drawn))


def fresh_config(n: int, seed: int, base: DatasetConfig | None = None) -> DatasetConfig:
    """The dataset config of `n` fresh houses: no training houses, the fresh ones held out."""
    return replace(base or DatasetConfig(), train_scenes=(), novel_scenes=fresh_seeds(n, seed))


def fresh_dataset(n: int, seed: int, root: str | Path = FRESH_ROOT) -> Path:
    """The dataset folder of `n` fresh houses drawn with `seed`, built on first use (minutes) and reused."""
    cfg = fresh_config(n, seed)
    folder = Path(root) / f"n{n}-seed{seed}"
    card = folder / "data_card.json"
    if card.is_file() and json.loads(card.read_text()).get("held_out_scenes") == list(cfg.novel_scenes) and _current(folder):
        return folder
    build_dataset(folder, cfg)
    return folder


def _current(folder: Path) -> bool:
    """Whether the cached tasks were built in the houses the generator builds today."""
    try:
        check_fresh([t for split in FRESH_SPLITS for t in load_split(folder / f"{split}.jsonl")])
    except (StaleTaskError, UsageError):
        return False
    return True


def check_fresh_split(split: str) -> None:
    if split not in FRESH_SPLITS:
        raise UsageError(f"fresh houses have no {split!r} split (they are never training houses); valid: {', '.join(FRESH_SPLITS)}")
