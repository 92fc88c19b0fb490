"""The planner's training tasks: the train split's templates in more procedural training houses.

The benchmark's train split has 239 tasks in 20 houses; a model trained from scratch needs more.
`TrainingData` draws the same training templates (never a held-out one) in further procedural
houses (never a held-out house: a seed of a held-out split is refused), with the dataset
builder's own rules, adds `state_variants` per training task (`planner.training.state_variants`: the same
task with the start states of its objects drawn afresh, and its own expert plan), and keeps a few
houses apart for validation loss (no variants there, so that it stays comparable). Building takes
minutes, so the tasks and their start graphs are cached as JSONL under `cache_dir`, keyed by the
config and the houses' fingerprints.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from multiprocessing import get_context
from pathlib import Path

from tqdm import tqdm

from embodied.errors import UsageError
from embodied.manifest import digest
from embodied.tasks.curriculum import CURRICULUM, CURRICULUM_FORMAT, curriculum_card, house_curriculum
from embodied.tasks.dataset import VALIDATION_SCENES, DatasetConfig, house_fingerprint, iter_tasks, split_plan
from embodied.tasks.spec import TaskSpec
from planner.lm.roles import Role
from planner.training.examples import Example, example_of
from planner.training.state_variants import is_variant, state_variants

FORMAT = 5  # of the cached examples; bumped when `Example` gains a field or the task text changes


@dataclass(frozen=True)
class TrainingData:
    scenes: tuple[int, ...] = (*range(20), *range(1000, 1200))  # the benchmark's training houses and 200 more
    validation_scenes: tuple[int, ...] = VALIDATION_SCENES  # for the validation loss, and the `validation` split
    tasks_per_pair: int = 3  # drafts per (house, template), as in the dataset
    state_variants: int = 1  # draws of flipped start states per training task (fewer are kept when one repeats or has no plan)
    # Curriculum drafts per house (`embodied.tasks.curriculum`: one to four clauses of goal atoms over the whole catalog; about
    # half are kept); the validation houses get a quarter as many, for a validation loss on new compositions. 0 in the committed
    # checkpoints; `embodied train --curriculum N`.
    curriculum_per_house: int = 0
    workers: int = 2  # processes building the houses' tasks (their expert plans take most of the time)
    cache_dir: str = "runs/train/data"

    def check(self) -> None:
        held_out = set(DatasetConfig().novel_scenes)
        leaked = sorted(held_out & (set(self.scenes) | set(self.validation_scenes)))
        if leaked:
            raise UsageError(f"training houses {leaked} are held out (novel_scene, both_novel); choose other seeds")
        if set(self.scenes) & (set(self.validation_scenes) | set(VALIDATION_SCENES)):
            raise UsageError("the validation houses must not be training houses")

    def templates(self) -> list[str]:
        return split_plan(DatasetConfig())["train"][1]

    def examples(self, split: str) -> list[Example]:
        """Supervised examples of `split` ("train" or "validation"), built once and cached."""
        self.check()
        scenes = self.scenes if split == "train" else self.validation_scenes
        # Keyed by the houses themselves, not only their seeds: a generator change that re-draws a house rebuilds the cache.
        houses = [house_fingerprint(s) for s in tqdm(scenes, desc=f"houses ({split})", unit="house", leave=False)]
        variants = self.state_variants if split == "train" else 0
        curriculum = self.curriculum_per_house if split == "train" else self.curriculum_per_house // 4
        key = digest({"scenes": scenes, "houses": houses, "tasks_per_pair": self.tasks_per_pair, "templates": self.templates(),
                      "format": FORMAT, **({"state_variants": variants} if variants else {}),
                      **({"curriculum": curriculum, "curriculum_format": CURRICULUM_FORMAT} if curriculum else {})})  # fmt: skip
        path = Path(self.cache_dir) / f"{split}-{key}.jsonl"
        if path.is_file():
            return [_from_json(json.loads(line)) for line in path.read_text().splitlines() if line.strip()]
        jobs = [HouseJob(seed, self.tasks_per_pair, variants, curriculum) for seed in scenes]
        with get_context("spawn").Pool(self.workers) as pool:  # spawned: a forked torch can hang
            built = list(tqdm(pool.imap(_house_examples, jobs), total=len(jobs), desc=f"houses ({split})", unit="house"))
        examples = [e for part in range(3) for house in built for e in house[part]]  # every house's tasks, then variants, then curriculum
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text("".join(json.dumps(asdict(e)) + "\n" for e in examples))
        return examples

    def card(self, train: list[Example], validation: list[Example]) -> dict:
        """What the model was trained on, for the checkpoint's manifest."""
        return {"training_houses": list(self.scenes), "validation_houses": list(self.validation_scenes), "templates": self.templates(),
                "train_examples": len(train), "state_variant_examples": sum(is_variant(e.task_id) for e in train),
                "validation_examples": len(validation), "held_out_houses_excluded": list(DatasetConfig().novel_scenes),
                **({"curriculum": self.curriculum_card(train)} if self.curriculum_per_house else {})}  # fmt: skip

    def curriculum_card(self, train: list[Example]) -> dict:
        """The curriculum's share of the training examples, its atoms and exclusions (`curriculum_card`)."""
        chosen = [e for e in train if e.task_id.startswith(CURRICULUM)]
        return {"drafts_per_house": self.curriculum_per_house, **curriculum_card([e.goal for e in chosen], [e.target for e in chosen])}


@dataclass(frozen=True)
class HouseJob:
    """What to build in one training house (one worker's job)."""

    seed: int
    tasks_per_pair: int
    state_variants: int
    curriculum: int


def _house_examples(job: HouseJob) -> tuple[list[Example], list[Example], list[Example]]:
    """One house's examples: its training templates' tasks, their state variants, its curriculum."""
    cfg = DatasetConfig(train_scenes=(job.seed,), novel_scenes=(), tasks_per_pair=job.tasks_per_pair)
    tasks = [t for t in iter_tasks(cfg, ("train",)) if isinstance(t, TaskSpec)]
    variants = [v for t in tasks for v in state_variants(t, job.state_variants)] if job.state_variants else []
    curriculum = house_curriculum(job.seed, job.curriculum)[0] if job.curriculum else []
    return [example_of(t) for t in tasks], [example_of(t) for t in variants], [example_of(t) for t in curriculum]


def _from_json(d: dict) -> Example:
    return Example(d["task_id"], d["title"], d["description"], d["graph"], tuple(d["target"]), tuple(d.get("feedback", ())),
                   None if d.get("draft") is None else tuple(d["draft"]), tuple(tuple(g) for g in d.get("goal", ())),
                   Role(d.get("role", Role.PLANNER.value)))  # fmt: skip
