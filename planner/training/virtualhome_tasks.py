"""The planner's training tasks from VirtualHome's programs: the train split of the VirtualHome suite.

The suite (`embodied virtualhome import`, folder `suite_dir`) splits as the paper does: TestScene6
is the novel scene and 40 % of the titles are novel tasks, so its train split holds no held-out
apartment or title. `VirtualHomeTrainingData` serves that split with the same interface as the
procedural `TrainingData` (`examples(split)`, `card(...)`): a tenth of the train tasks (by a
hash of the task id) is kept apart for the validation loss, and each remaining task adds its
`state_variants`. (Holding out whole titles would cost a third of the data: the split has 43
titles, a few of them with dozens of programs; the suite's novel_task split measures titles.)
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from tqdm import tqdm

from embodied.errors import UsageError
from embodied.tasks.spec import TaskSpec
from embodied.tasks.suites import Suite
from planner.training.examples import Example, example_of
from planner.training.state_variants import is_variant, state_variants

SPLIT = "train"  # the only split of the suite training may read


@lru_cache(maxsize=2)
def _train_split(suite_dir: str) -> tuple[TaskSpec, ...]:
    """The suite's train tasks by id, read and checked fresh once per suite (training asks for both halves and the card)."""
    from embodied.tasks.dataset import check_fresh
    from embodied.tasks.splits import split_tasks

    tasks = sorted(split_tasks(SPLIT, suite_dir), key=lambda t: t.id)
    check_fresh(tasks)  # a suite built by an older importer would train on apartments that are no longer these
    return tuple(tasks)


@dataclass(frozen=True)
class VirtualHomeTrainingData:
    suite_dir: str = "runs/virtualhome"  # built by `embodied virtualhome import` (or by `embodied train --suite virtualhome`)
    validation_every: int = 10  # about one train task in this many goes to the validation loss
    state_variants: int = 1  # draws of flipped start states per training task

    def check(self) -> None:
        if not (Path(self.suite_dir) / f"{SPLIT}.jsonl").is_file():
            build = f"embodied virtualhome import --out {self.suite_dir}"
            raise UsageError(f"no VirtualHome suite in {self.suite_dir}; build it with `{build}`")
        if self.validation_every < 2:
            raise UsageError(f"validation_every must be 2 or more, not {self.validation_every}")

    def is_validation(self, task: TaskSpec) -> bool:
        return zlib.crc32(task.id.encode()) % self.validation_every == 0

    def tasks(self, split: str) -> list[TaskSpec]:
        """The suite's train tasks that go to `split` ("train" or "validation")."""
        self.check()
        return [t for t in _train_split(self.suite_dir) if self.is_validation(t) == (split == "validation")]

    def examples(self, split: str) -> list[Example]:
        """Supervised examples of `split` ("train" or "validation")."""
        if split not in ("train", "validation"):
            raise UsageError(f"unknown training split {split!r}; valid: train, validation")
        tasks = self.tasks(split)
        if split == "train" and self.state_variants:
            tasks += [v for t in tqdm(tasks, desc="state variants", unit="task") for v in state_variants(t, self.state_variants)]
        return [example_of(t) for t in tqdm(tasks, desc=f"scenes ({split})", unit="task", leave=False)]

    def card(self, train: list[Example], validation: list[Example]) -> dict:
        """What the model was trained on, for the checkpoint's manifest."""
        base = [e for e in train if not is_variant(e.task_id)]
        return {"suite": Suite.VIRTUALHOME.value, "suite_dir": self.suite_dir, "split": SPLIT, "validation_every": self.validation_every,
                "state_variants_per_task": self.state_variants,
                "apartments": sorted({t.scene.name for t in self.tasks("train")}), "titles": len({e.title for e in base}),
                "train_examples": len(train), "state_variant_examples": len(train) - len(base),
                "validation_examples": len(validation),
                "held_out": "TestScene6 (novel_scene, both_novel) and the novel-task titles are other splits of the suite"}  # fmt: skip
