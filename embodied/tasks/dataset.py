"""Task datasets with the equilibrium-planner paper's splits, built deterministically.

Scenes are split into training and held-out houses, and `novel_task_fraction` (40%) of the
templates are held out, giving four splits:

| split         | scenes   | templates |
|---------------|----------|-----------|
| `train`       | training | training  |
| `novel_scene` | held out | training  |
| `novel_task`  | training | held out  |
| `both_novel`  | held out | held out  |

Each task's goal is sampled by its template, its expert plan comes from the classical planner
(`pddl.expert_plan`, validated by the symbolic executor), and drafts whose plan is shorter than
`min_steps` or longer than `max_steps` are dropped and counted in the data card.
`embodied dataset build --out DIR` writes `DIR/{split}.jsonl`, `DIR/data_card.json` and
`DIR/README.md`; the same config gives byte-identical files.

A fifth split, `validation`, is for choosing (a checkpoint, an option, a threshold): the training
templates and curriculum tasks (new compositions of goal atoms, `embodied.tasks.curriculum`) in
`VALIDATION_SCENES`, procedural houses that are neither training houses nor held out. It is
generated, never part of a built dataset, and no training run draws its houses.
"""

from __future__ import annotations

import copy
import json
import zlib
from collections import Counter, defaultdict
from collections.abc import Iterator
from dataclasses import dataclass
from functools import cache, lru_cache
from pathlib import Path

import numpy as np
from tqdm import tqdm

from embodied.errors import UsageError
from embodied.scene.spec import SceneKind, SceneSpec
from embodied.state.declared import declared_state
from embodied.tasks.pddl import NoPlanError, expert_plan
from embodied.tasks.query import SceneQuery, agreeing
from embodied.tasks.spec import (
    AddProp,
    EditError,
    SceneRef,
    StaleTaskError,
    StateEdit,
    TaskSpec,
    add_prop,
    apply_edits,
    load_scene,
    scene_fingerprint,
)
from embodied.tasks.templates import TEMPLATES, TaskTemplate

SPLITS = ("train", "novel_scene", "novel_task", "both_novel")
VALIDATION = "validation"
EVAL_SPLITS = (*SPLITS, VALIDATION)  # what `embodied evaluate` and `tasks list` take
VALIDATION_SCENES = tuple(range(1200, 1210))  # never trained on, never held out: where choices are made
VALIDATION_CURRICULUM = 6  # curriculum drafts per validation house (`embodied.tasks.curriculum`): new compositions


@dataclass(frozen=True)
class DatasetConfig:
    train_scenes: tuple[int, ...] = tuple(range(20))
    novel_scenes: tuple[int, ...] = tuple(range(100, 108))
    novel_task_fraction: float = 0.4
    split_seed: int = 0
    tasks_per_pair: int = 3  # drafts tried per (scene, template)
    min_steps: int = 5
    max_steps: int = 30
    open_room_doors: bool = True  # doors between rooms start open (the base cannot push through them)

    @classmethod
    def small(cls) -> DatasetConfig:
        """A few scenes, for tests and quick looks."""
        return cls(train_scenes=(0, 1), novel_scenes=(100,), tasks_per_pair=1)


def novel_templates(cfg: DatasetConfig) -> list[str]:
    """The held-out templates: a seeded `novel_task_fraction` of the registry, sorted."""
    names = sorted(TEMPLATES)
    k = round(cfg.novel_task_fraction * len(names))
    order = np.random.default_rng(cfg.split_seed).permutation(len(names))
    return sorted(names[int(i)] for i in order[:k])


def split_plan(cfg: DatasetConfig) -> dict[str, tuple[tuple[int, ...], list[str]]]:
    """split -> (scene seeds, template names)."""
    novel = novel_templates(cfg)
    seen = [n for n in sorted(TEMPLATES) if n not in novel]
    return {"train": (cfg.train_scenes, seen), "novel_scene": (cfg.novel_scenes, seen),
            "novel_task": (cfg.train_scenes, novel), "both_novel": (cfg.novel_scenes, novel)}  # fmt: skip


@lru_cache(maxsize=8)
def procedural_scene(seed: int) -> SceneSpec:
    """Procedural house `seed` (the last few kept per process: a house's drafts are built together)."""
    return load_scene(SceneRef(SceneKind.PROCEDURAL, seed))


@cache
def house_fingerprint(seed: int) -> str:
    """`scene_fingerprint` of procedural house `seed` as the generator builds it today (kept per process)."""
    return scene_fingerprint(procedural_scene(seed))


def door_edits(scene: SceneSpec) -> tuple[StateEdit, ...]:
    return tuple(StateEdit(d.door_id, "OPEN") for d in scene.doorways if d.door_id is not None and "OPEN" not in d.door_states)


def make_task(template: TaskTemplate, seed: int, k: int, split: str, cfg: DatasetConfig) -> TaskSpec | str:
    """One task, or the reason the draft was dropped."""
    scene = procedural_scene(seed)
    rng = np.random.default_rng([seed, zlib.crc32(template.name.encode()), k])
    base_edits = door_edits(scene) if cfg.open_room_doors else ()
    query = SceneQuery(declared_state(apply_edits(scene, base_edits)), rng, seed)
    draft = template.sample(query)
    if draft is None:
        return "scene lacks the objects"
    edits = base_edits + tuple(query.added) + draft.edits
    try:
        start = declared_state(apply_edits(scene, edits))
    except EditError:
        return "no free spot for an added prop"
    if all(g.holds(start) for g in draft.goal):
        return "goal already holds"
    if not goal_fits(apply_edits(scene, edits), draft.goal, seed):
        return "no room at the goal's target"
    try:
        plan = expert_plan(start, draft.goal, draft.tools)
    except NoPlanError:
        return "no plan"
    if not cfg.min_steps <= len(plan) <= cfg.max_steps:
        return "plan length out of range"
    words = defaultdict(str, draft.words)
    title = template.titles[int(rng.integers(len(template.titles)))].format_map(words)
    description = agreeing(template.descriptions[int(rng.integers(len(template.descriptions)))].format_map(words), list(words.values()))
    names = {n: s.class_name for n, s in start.nodes.items()}
    return TaskSpec(
        id=f"{template.name}-s{seed}-{k}", title=title[0].upper() + title[1:], description=description, template=template.name,
        scene=SceneRef(SceneKind.PROCEDURAL, seed), goal=draft.goal, initial_edits=edits,
        expert_plan=tuple(a.script(names) for a in plan), split=split,
        metadata={"tools": list(draft.tools), "steps": len(plan), "scene_fingerprint": house_fingerprint(seed)},
    )  # fmt: skip


def goal_fits(scene: SceneSpec, goal: tuple, seed: int) -> bool:
    """Each ON / INSIDE goal has room: copies of its props, added one after another, all find a
    free spot on or in the target (the generator's placement rule, within the arm's reach)."""
    trial = copy.deepcopy(scene)
    classes = {p.id: p.class_name for p in trial.props}
    fixtures = {f.id for f in trial.fixtures}
    next_id = trial.next_id()
    for g in goal:
        if g.relation == "STATE" or int(g.target) not in fixtures:
            continue
        try:
            add_prop(trial, AddProp(next_id, classes[g.node], int(g.target), g.relation, seed))
        except EditError:
            return False
        next_id += 1
    return True


def iter_tasks(cfg: DatasetConfig, splits: tuple[str, ...] = SPLITS) -> Iterator[TaskSpec | tuple[str, str]]:
    """Tasks in a fixed order; dropped drafts come out as (template, reason)."""
    plan = split_plan(cfg)
    for split in splits:
        seeds, names = plan[split]
        for seed in seeds:
            for name in names:
                for _, task in pair_tasks(name, seed, split, cfg):
                    yield task if isinstance(task, TaskSpec) else (name, task)


def pair_tasks(name: str, seed: int, split: str, cfg: DatasetConfig) -> Iterator[tuple[int, TaskSpec | str]]:
    """(k, task or why its draft was dropped) for every draft of template `name` in house `seed`;
    a draft whose goal repeats an earlier one's is dropped."""
    goals = set()
    for k in range(cfg.tasks_per_pair):
        task = make_task(TEMPLATES[name], seed, k, split, cfg)
        if isinstance(task, TaskSpec) and task.goal in goals:
            task = "duplicate goal"
        if isinstance(task, TaskSpec):
            goals.add(task.goal)
        yield k, task


def build_dataset(out: Path, cfg: DatasetConfig | None = None) -> dict:
    """Write the splits as JSONL and a data card; return the card."""
    cfg = cfg or DatasetConfig()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    tasks: dict[str, list[TaskSpec]] = {s: [] for s in SPLITS}
    dropped: Counter = Counter()
    plan = split_plan(cfg)
    total = sum(len(seeds) * len(names) * cfg.tasks_per_pair for seeds, names in plan.values())
    for item in tqdm(iter_tasks(cfg), total=total, desc="dataset", unit="draft"):
        if isinstance(item, TaskSpec):
            tasks[item.split].append(item)
        else:
            dropped[f"{item[0]}: {item[1]}"] += 1
    for split, items in tasks.items():
        with (out / f"{split}.jsonl").open("w") as f:
            for t in items:
                f.write(json.dumps(t.to_json(), sort_keys=True) + "\n")
    card = data_card(tasks, dropped, cfg)
    (out / "data_card.json").write_text(json.dumps(card, indent=2, sort_keys=True) + "\n")
    (out / "README.md").write_text(data_card_markdown(card))
    return card


def data_card(tasks: dict[str, list[TaskSpec]], dropped: Counter, cfg: DatasetConfig) -> dict:
    from embodied.manifest import to_jsonable, versions

    plan = split_plan(cfg)
    splits = {}
    for split, items in tasks.items():
        steps = [len(t.expert_plan) for t in items]
        splits[split] = {
            "tasks": len(items), "scenes": sorted({t.scene.seed for t in items}),
            "templates": dict(sorted(Counter(t.template for t in items).items())),
            "plan_steps": {"min": min(steps, default=0), "mean": float(np.mean(steps)) if steps else 0.0, "max": max(steps, default=0)},
            "goal_conditions": sum(len(t.goal) for t in items),
        }  # fmt: skip
    return {
        "splits": splits,
        "held_out_templates": plan["novel_task"][1],
        "training_templates": plan["train"][1],
        "held_out_scenes": list(cfg.novel_scenes),
        "training_scenes": list(cfg.train_scenes),
        "dropped_drafts": dict(sorted(dropped.items())),
        "config": to_jsonable(cfg),
        "versions": {k: v for k, v in versions().items() if k in ("python", "embodied", "mujoco")},
    }


def data_card_markdown(card: dict) -> str:
    lines = ["# Task dataset", "", "Built by `embodied dataset build`. Each line of `{split}.jsonl` is one `TaskSpec`.", ""]
    lines += ["| split | tasks | scenes | templates | plan steps (min / mean / max) | goal conditions |", "|---|---|---|---|---|---|"]
    for split, s in card["splits"].items():
        p = s["plan_steps"]
        lines.append(f"| {split} | {s['tasks']} | {len(s['scenes'])} | {len(s['templates'])} | "
                     f"{p['min']} / {p['mean']:.1f} / {p['max']} | {s['goal_conditions']} |")  # fmt: skip
    lines += ["", f"Held-out templates (novel_task, both_novel): {', '.join(card['held_out_templates'])}.", "",
              f"Held-out scenes (novel_scene, both_novel): procedural seeds {card['held_out_scenes']}.", ""]  # fmt: skip
    return "\n".join(lines)


def task_by_id(task_id: str, cfg: DatasetConfig | None = None) -> TaskSpec:
    """Rebuild one task from its id (`template-s{seed}-{k}`) without building the whole split."""
    cfg = cfg or DatasetConfig()
    try:
        name, seed_part, k = task_id.rsplit("-", 2)
        seed = int(seed_part.removeprefix("s"))
        k_i = int(k)
    except ValueError:
        raise KeyError(f"{task_id!r} is not a task id (template-s<seed>-<k>, e.g. set_the_table-s1-0)") from None
    if name not in TEMPLATES:
        raise KeyError(f"{task_id!r}: unknown template {name!r}; valid templates: {', '.join(sorted(TEMPLATES))}")
    plan = split_plan(cfg)
    split = next((sp for sp, (seeds, names) in plan.items() if seed in seeds and name in names), None)
    if split is None:
        houses = sorted({s for sp, (seeds, names) in plan.items() if name in names for s in seeds})
        raise KeyError(f"{task_id!r}: template {name} has no tasks in house {seed}; its houses: {_ranges(houses)}")
    drafts = {}
    for k, task in pair_tasks(name, seed, split, cfg):  # the drafts up to the asked one decide whether it is a task
        drafts[k] = task
        if k == k_i and isinstance(task, TaskSpec):
            return task
    # past the drafts tried, or a draft the builder drops: not a task of the split
    held = [t.id for t in drafts.values() if isinstance(t, TaskSpec)]
    why = f" ({drafts[k_i]})" if k_i in drafts else ""
    raise KeyError(f"{task_id!r} is not a task of the {split} split{why}; its tasks in house {seed}: {', '.join(held) or 'none'}")


def _ranges(values: list[int]) -> str:
    """`0-19, 100-107` for sorted integers."""
    out, start = [], None
    for i, v in enumerate(values):
        start = v if start is None else start
        if i + 1 == len(values) or values[i + 1] != v + 1:
            out.append(f"{start}-{v}" if v != start else str(v))
            start = None
    return ", ".join(out)


def load_split(path: Path) -> list[TaskSpec]:
    """The tasks of a split file; `UsageError` names the file and line of anything unreadable."""
    path = Path(path)
    rebuild = f"rebuild the dataset with `embodied dataset build --out {path.parent}`"
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as e:
        raise UsageError(f"{path} is not UTF-8 text (byte {e.start}); {rebuild}") from None
    tasks = []
    for i, line in enumerate(text.splitlines(), 1):
        if not line.strip():
            continue
        try:
            tasks.append(TaskSpec.from_json(json.loads(line)))
        except json.JSONDecodeError as e:
            raise UsageError(f"{path}:{i}: not a JSON line ({e.msg}, column {e.colno}); {rebuild}") from None
        except (KeyError, TypeError, ValueError, AttributeError) as e:
            raise UsageError(f"{path}:{i}: not a task ({type(e).__name__}: {e}); {rebuild}") from None
    if not tasks:
        raise UsageError(f"{path} holds no tasks; {rebuild}")
    return tasks


def check_fresh(tasks: list[TaskSpec]) -> None:
    """Refuse tasks whose house the generator no longer builds the same way (`StaleTaskError`)."""
    apartments: dict[str, str] = {}
    for t in tasks:
        expected = t.metadata.get("scene_fingerprint")
        if expected and t.scene.kind is SceneKind.VIRTUALHOME:
            if t.scene.name not in apartments:
                apartments[t.scene.name] = scene_fingerprint(load_scene(t.scene))
            if apartments[t.scene.name] != expected:
                raise StaleTaskError(f"task {t.id}: apartment {t.scene.name} is not the one the task was built in (the importer or the "
                                     "data changed since); rebuild the suite with `embodied virtualhome import`")  # fmt: skip
        if expected and t.scene.kind is SceneKind.PROCEDURAL and house_fingerprint(t.scene.seed) != expected:
            raise StaleTaskError(f"task {t.id}: house {t.scene.key()} is not the one the task was built in (the generator changed "
                                 "since); rebuild the dataset with `embodied dataset build`")  # fmt: skip
