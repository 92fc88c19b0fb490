"""VirtualHome programs as physical tasks in the imported apartments, with the paper's splits.

For each program and apartment: bind the program's objects (`virtualhome_programs.bind_program`), set the
states its preconditions name (is_on, is_off, open, closed), replay its effects, and keep the
physical part of the difference as the goal (props ON / INSIDE fixtures, OPEN / CLOSED / ON / OFF
states); the expert plan comes from the PDDL planner for this one-handed robot. The program stays
with the task (`metadata["program"]`) as the human reference; the title and description are the
program's. Splits as in the paper: TestScene6 is the novel scene, 40 % of titles (shuffled with
seed 42) are novel tasks; an item is a (title, apartment) pair, so a title's programs in one
apartment are one item and may give several tasks (one per distinct goal).
"""

from __future__ import annotations

import copy
import json
import re
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from shapely.geometry.base import BaseGeometry
from tqdm import tqdm

from embodied.scene.catalog import PROP_CLASSES
from embodied.scene.spec import PLACEMENTS, SceneKind, SceneSpec
from embodied.state.declared import declared_state
from embodied.tasks.dataset import SPLITS, door_edits, goal_fits
from embodied.tasks.pddl import NoPlanError, expert_plan
from embodied.tasks.spec import AddProp, EditError, SceneRef, StateEdit, TaskSpec, add_prop, apply_edits, scene_fingerprint
from embodied.tasks.virtualhome_programs import (
    PAIRS,
    Binding,
    ObjectMissing,
    ProgramDoesNotRun,
    ProgramRecord,
    bind_program,
    equivalences,
    load_programs,
    object_goal,
    parse_steps,
    physical_steps,
    replay_effects,
    scene_classes,
)
from embodied.virtualhome.graph import SCENE_NUMBERS, scene_name
from embodied.virtualhome.importer import cached_apartment
from embodied.virtualhome.props import within_reach

PRECONDITION_STATES = {"is_on": "ON", "is_off": "OFF", "open": "OPEN", "closed": "CLOSED"}


@dataclass(frozen=True)
class SuiteConfig:
    """Which apartment is the novel scene, how many titles are novel tasks, and plan length bounds."""

    novel_scenes: tuple[int, ...] = (6,)
    scenes: tuple[int, ...] = SCENE_NUMBERS  # apartments the programs are grounded in
    programs: int | None = None  # only the first N programs of programs.jsonl (tests, quick looks); None: all
    novel_task_fraction: float = 0.4
    split_seed: int = 42
    max_steps: int = 40


def title_key(title: str) -> str:
    return re.sub(r"[^a-z0-9]+", "_", title.lower()).strip("_") or "untitled"


def novel_titles(programs: tuple[ProgramRecord, ...], cfg: SuiteConfig) -> set[str]:
    """The held-out titles: `novel_task_fraction` of the distinct titles, shuffled with `split_seed`."""
    titles = sorted({title_key(p.title) for p in programs})
    order = np.random.default_rng(cfg.split_seed).permutation(len(titles))
    return {titles[i] for i in order[: int(round(cfg.novel_task_fraction * len(titles)))]}


def split_of(title: str, number: int, novel: set[str], cfg: SuiteConfig) -> str:
    scene_novel, task_novel = number in cfg.novel_scenes, title_key(title) in novel
    return {(False, False): "train", (True, False): "novel_scene", (False, True): "novel_task", (True, True): "both_novel"}[
        (scene_novel, task_novel)
    ]


def add_missing_props(binding: Binding, scene: SceneSpec, floor: BaseGeometry, seed: int) -> Binding:
    """`binding` with an instance added for each missing object of a catalog prop class, on the
    first fixture of one of its class's usual hosts with a free spot the arm reaches from `floor` (VirtualHome's
    data places such instances; here the catalog's `hosts` say where a class goes)."""
    if not binding.missing:
        return binding
    trial = copy.deepcopy(scene)
    nodes, missing, added = dict(binding.nodes), [], []
    next_id = max(trial.node_ids()) + 1 + 10_000  # clear of every id VirtualHome's graphs use
    for name, inst in binding.missing:
        cls = next((c for c in scene_classes(name, {}) if c in PROP_CLASSES), None)
        hosts = [f for c in (PROP_CLASSES[cls].hosts if cls else ()) for f in trial.fixtures if f.class_name == c]
        for host in hosts:
            for relation in PLACEMENTS:
                edit = AddProp(next_id, cls, host.id, relation, seed)
                try:
                    placed = add_prop(trial, edit)
                except EditError:
                    continue
                if not within_reach(floor, placed.position[0], placed.position[1]):
                    trial.props.remove(placed)
                    continue
                nodes[(name, inst)], next_id = edit.id, next_id + 1
                added.append(edit)
                break
            if (name, inst) in nodes:
                break
        if (name, inst) not in nodes:
            missing.append((name, inst))
    return Binding(nodes, missing, binding.added + tuple(added))


def _precondition_edits(record: ProgramRecord, bound: dict[tuple[str, str], int], scene: SceneSpec) -> tuple[StateEdit, ...]:
    """StateEdits for the preconditions that set a state of a bound node that can take it."""
    start = declared_state(scene)
    edits = []
    for pre in record.preconditions:
        for key, state in PRECONDITION_STATES.items():
            if key not in pre or not isinstance(pre[key], list) or len(pre[key]) != 2:
                continue
            name, k = pre[key]
            node = next((n for (nm, inst), n in bound.items() if nm == name.lower() and inst.split(".")[0] == str(k)), None)
            if node is None or node not in start.nodes:
                continue
            now = start.nodes[node].states
            if state in now or PAIRS[state] in now:  # the node has this pair of states
                edits.append(StateEdit(node, state))
    return tuple(dict.fromkeys(edits))


def ground(record: ProgramRecord, number: int, split: str, data_dir: str, cfg: SuiteConfig) -> TaskSpec | str:
    """The physical task for `record` in apartment `number`, or why there is none."""
    apartment = cached_apartment(data_dir, number)
    scene = apartment.scene
    try:
        steps = parse_steps(record.lines)
        binding = add_missing_props(bind_program(steps, scene, equivalences(data_dir)), scene, apartment.floor, record.index)
        steps = physical_steps(steps, binding)
    except ProgramDoesNotRun as e:
        return f"does not bind: {e}" if isinstance(e, ObjectMissing) else f"does not run: {e}"
    bound = binding.nodes
    edits = door_edits(scene) + binding.added + _precondition_edits(record, bound, apply_edits(scene, binding.added))
    try:
        start_scene = apply_edits(scene, edits)
    except EditError as e:
        return f"precondition cannot be set: {e}"
    start = declared_state(start_scene)
    try:
        effects = replay_effects(steps, bound, start_scene, {n: set(s.states) for n, s in start.nodes.items()})
    except ProgramDoesNotRun as e:
        return f"does not run: {e}"
    goal = object_goal(effects, start_scene.robot.id)
    if not goal:
        return "goal only about the character"
    if not goal_fits(start_scene, goal, record.index):
        return "no room at the goal's target"
    try:
        plan = expert_plan(start, goal)
    except NoPlanError:
        return "no plan for the one-handed robot"
    if len(plan) > cfg.max_steps:
        return "plan too long"
    names = {n: s.class_name for n, s in start.nodes.items()}
    return TaskSpec(
        id=f"vh{number}-p{record.index:04d}", title=record.title, description=record.description or record.title,
        template=title_key(record.title), scene=SceneRef(SceneKind.VIRTUALHOME, 0, scene_name(number)), goal=goal, initial_edits=edits,
        expert_plan=tuple(a.script(names) for a in plan), split=split,
        metadata={"program": list(record.lines), "program_id": record.id, "steps": len(plan), "held": effects.held,
                  "scene_fingerprint": scene_fingerprint(scene)},
    )  # fmt: skip


def build_suite(data_dir: str, out: Path | None = None, cfg: SuiteConfig | None = None) -> dict:
    """Every program in every apartment; write `{split}.jsonl` and a data card to `out`; return the card."""
    cfg = cfg or SuiteConfig()
    programs = load_programs(data_dir)
    novel = novel_titles(programs, cfg)  # drawn over all titles, so that a limited run keeps the full run's splits
    programs = programs[: cfg.programs] if cfg.programs is not None else programs
    tasks: dict[str, list[TaskSpec]] = {s: [] for s in SPLITS}
    dropped: Counter = Counter()
    grounded: set[int] = set()
    for number in cfg.scenes:
        goals: set[tuple] = set()
        for record in tqdm(programs, desc=f"TestScene{number}", unit="program", leave=False):
            split = split_of(record.title, number, novel, cfg)
            task = ground(record, number, split, data_dir, cfg)
            if isinstance(task, TaskSpec):
                grounded.add(record.index)
                if (task.template, task.goal) in goals:  # the same title and goal in this apartment: one task
                    task = "duplicate goal"
            if isinstance(task, str):
                dropped[task.split(":")[0]] += 1
                continue
            goals.add((task.template, task.goal))
            tasks[split].append(task)
    card = suite_card(tasks, dropped, len(programs), grounded, novel, cfg)
    if out is not None:
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        for split, items in tasks.items():
            with (out / f"{split}.jsonl").open("w") as f:
                for t in items:
                    f.write(json.dumps(t.to_json(), sort_keys=True) + "\n")
        (out / "data_card.json").write_text(json.dumps(card, indent=2, sort_keys=True) + "\n")
        (out / "README.md").write_text(suite_card_markdown(card))
    return card


def suite_card_markdown(card: dict) -> str:
    lines = ["# VirtualHome task suite", "", "Built by `embodied virtualhome import`. Each line of `{split}.jsonl` is one `TaskSpec`; "
             "`metadata.program` is the VirtualHome program it came from.", "",
             f"Programs: {card['programs']}, grounded in at least one apartment: {card['programs_grounded']} "
             f"({card['programs_grounded_fraction']:.1%}); tasks: {card['tasks_grounded']}.", "",
             "| split | tasks | (title, apartment) items |", "|---|---|---|"]  # fmt: skip
    lines += [f"| {s} | {n} | {card['items_per_split'][s]} |" for s, n in card["tasks_per_split"].items()]
    lines += ["", "| apartment | tasks |", "|---|---|"] + [f"| {k} | {v} |" for k, v in card["tasks_per_scene"].items()]
    lines += ["", "| why a (program, apartment) pair gave no task | pairs |", "|---|---|"]
    lines += [f"| {k} | {v} |" for k, v in card["dropped"].items()]
    return "\n".join(lines) + "\n"


def suite_card(
    tasks: dict[str, list[TaskSpec]], dropped: Counter, programs: int, grounded: set[int], novel: set[str], cfg: SuiteConfig
) -> dict:
    return {
        "programs": programs,
        "programs_grounded": len(grounded),
        "programs_grounded_fraction": len(grounded) / programs if programs else 0.0,
        "grounded_programs": sorted(grounded),
        "tasks_grounded": sum(len(v) for v in tasks.values()),
        "tasks_per_split": {s: len(v) for s, v in tasks.items()},
        "tasks_per_scene": dict(sorted(Counter(t.scene.name for v in tasks.values() for t in v).items())),
        "items_per_split": {s: len({(t.template, t.scene.name) for t in v}) for s, v in tasks.items()},
        "dropped": dict(sorted(dropped.items())),
        "novel_titles": len(novel),
        "config": {
            "novel_scenes": list(cfg.novel_scenes),
            "novel_task_fraction": cfg.novel_task_fraction,
            "split_seed": cfg.split_seed,
            "max_steps": cfg.max_steps,
        },  # fmt: skip
    }
