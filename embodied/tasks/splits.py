"""The tasks of a split, by name: the dataset's four (built or generated) and `validation`.

Apart from `embodied.tasks.dataset` because `validation` holds curriculum tasks, and the
curriculum (`embodied.tasks.curriculum`) is itself built by the dataset builder's rules.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from embodied.errors import UsageError
from embodied.tasks.curriculum import house_curriculum
from embodied.tasks.dataset import (
    EVAL_SPLITS,
    VALIDATION,
    VALIDATION_CURRICULUM,
    VALIDATION_SCENES,
    DatasetConfig,
    iter_tasks,
    load_split,
)
from embodied.tasks.spec import TaskSpec


def validation_tasks(scenes: tuple[int, ...] = VALIDATION_SCENES) -> list[TaskSpec]:
    """The `validation` split in `scenes`: the training templates' tasks, then `VALIDATION_CURRICULUM` curriculum drafts a house."""
    cfg = replace(DatasetConfig(), train_scenes=scenes, novel_scenes=())
    tasks = [replace(t, split=VALIDATION) for t in iter_tasks(cfg, ("train",)) if isinstance(t, TaskSpec)]
    return tasks + [t for seed in scenes for t in house_curriculum(seed, VALIDATION_CURRICULUM, VALIDATION)[0]]


def split_tasks(split: str, dataset: str | None = None) -> list[TaskSpec]:
    """The tasks of `split`: read from a built dataset folder, or generated in memory (`validation`
    always is: the training templates in `VALIDATION_SCENES`)."""
    if split not in EVAL_SPLITS:
        raise UsageError(f"unknown split {split!r}; valid splits: {', '.join(EVAL_SPLITS)}")
    if split == VALIDATION:
        if dataset is not None:
            raise UsageError("the validation split is generated in the validation houses; give it without --dataset")
        return validation_tasks()
    if dataset is None:
        return [t for t in iter_tasks(DatasetConfig(), (split,)) if isinstance(t, TaskSpec)]
    folder = Path(dataset)
    if not folder.is_dir():
        raise UsageError(f"dataset folder {folder} does not exist; build it with `embodied dataset build --out {dataset}`")
    path = folder / f"{split}.jsonl"
    if not path.is_file():
        raise UsageError(f"{path} does not exist; build the dataset with `embodied dataset build --out {dataset}`")
    return load_split(path)
