"""A compositional curriculum: tasks of one to four clauses of goal atoms over everything the world can make true.

The 14 training templates teach 14 skeletons; a planner trained only on them looks a skeleton up by
a word. Curriculum tasks are drawn atom by atom: a prop INSIDE a container or ON a surface (every
prop-host pair the catalog allows), a device switched ON or OFF, a door OPEN or CLOSED, a dish or
towel washed, a surface wiped (`AtomKind`), the kind first and uniformly so that every verb is as
common as every other. Each atom is worded by `embodied.tasks.phrasing` and the task goes through
the dataset builder's own `make_task` (start edits, room at the target, the PDDL expert plan, the
length bounds), so a curriculum task is a task like any other, with template `curriculum`.

Honesty: a draw whose goal signature (`goal_signature`: relations with their target classes and
states) is one a held-out template can give is dropped (`held_out_signatures`, from the held-out
templates' own samplers in the training houses), and the wording never uses a held-out template's
sentences (`tests/tasks/test_curriculum.py` checks both). `make_task` never sees a held-out house:
the houses are the caller's, and `TrainingData.check` refuses held-out seeds.
"""

from __future__ import annotations

import re
from collections import Counter
from dataclasses import dataclass, field
from enum import StrEnum
from functools import cache

import numpy as np

from embodied.scene.catalog import FIXTURE_CLASSES, PROP_CLASSES
from embodied.state.declared import declared_state
from embodied.state.goals import GoalCondition
from embodied.tasks.dataset import DatasetConfig, apply_edits, door_edits, make_task, novel_templates, procedural_scene
from embodied.tasks.phrasing import Clause, describe, title_of
from embodied.tasks.query import PLURAL_VERBS, SceneQuery
from embodied.tasks.spec import StateEdit, TaskSpec, task_scene
from embodied.tasks.templates import TEMPLATES, TaskDraft, TaskTemplate, inside, movable_to, on, state

CURRICULUM = "curriculum"  # the template name curriculum tasks carry (their ids begin with it)
CURRICULUM_FORMAT = 1  # bumped when the drawing or the wording changes, so that cached training data is rebuilt
MAX_CLAUSES = 4  # a clause is one atom, or two props to one host, or "and close it"


class AtomKind(StrEnum):
    """What one goal atom asks for (one expert verb each, the placements' PUTIN / PUT)."""

    PUT_IN = "put_in"
    PUT_ON = "put_on"
    SWITCH_ON = "switch_on"
    SWITCH_OFF = "switch_off"
    OPEN = "open"
    CLOSE = "close"
    WASH = "wash"
    WIPE = "wipe"


SWITCHABLE = tuple(sorted(c for c, f in FIXTURE_CLASSES.items() if "HAS_SWITCH" in f.properties))
OPENABLE = tuple(sorted(c for c, f in FIXTURE_CLASSES.items() if "CAN_OPEN" in f.properties))
CONTAINERS = tuple(sorted(c for c, f in FIXTURE_CLASSES.items() if "CONTAINERS" in f.properties))
SURFACES = tuple(sorted(c for c, f in FIXTURE_CLASSES.items() if "SURFACES" in f.properties))
WIPEABLE = tuple(sorted(c for c, f in FIXTURE_CLASSES.items() if "DIRTY" in f.states))
WASHABLE = tuple(sorted(c for c, p in PROP_CLASSES.items() if p.dirtiable))
_STATE_ATOMS = {AtomKind.SWITCH_ON: ("ON", "OFF", SWITCHABLE), AtomKind.SWITCH_OFF: ("OFF", "ON", SWITCHABLE),
                AtomKind.OPEN: ("OPEN", "CLOSED", OPENABLE), AtomKind.CLOSE: ("CLOSED", "OPEN", OPENABLE),
                AtomKind.WIPE: ("CLEAN", "DIRTY", WIPEABLE)}  # fmt: skip


@dataclass
class Draw:
    """A curriculum goal being drawn: its atoms (goal conditions with their clauses), the start
    edits they need, the objects already used."""

    goal: list[GoalCondition] = field(default_factory=list)
    clauses: list[Clause] = field(default_factory=list)
    edits: list[StateEdit] = field(default_factory=list)
    tools: list[int] = field(default_factory=list)
    used: set[int] = field(default_factory=set)


def goal_signature(goal: tuple[GoalCondition, ...], names: dict[int, str]) -> tuple[tuple[str, ...], ...]:
    """The goal with its objects forgotten but their classes kept where they are targets or change
    state: (relation, target class) per placement, ("STATE", class, state) per state, sorted.
    `names`: node id -> class of the task's start (added props included)."""
    sig = [("STATE", names[g.node], str(g.target)) if g.relation == "STATE" else (str(g.relation), names[int(g.target)]) for g in goal]
    return tuple(sorted(sig))


@cache
def held_out_signatures(houses: tuple[int, ...] = tuple(range(20)), draws: int = 12) -> frozenset:
    """Every goal signature the held-out templates give in `houses` over `draws` draws each: what
    no curriculum task may have."""
    out = set()
    for seed in houses:
        scene = procedural_scene(seed)
        start = declared_state(apply_edits(scene, door_edits(scene)))
        names = {n: s.class_name for n, s in start.nodes.items()}
        for name in novel_templates(DatasetConfig()):
            for k in range(draws):
                q = SceneQuery(start, np.random.default_rng([seed, k, 0x5EED]), seed)
                draft = TEMPLATES[name].sample(q)
                if draft is not None:
                    out.add(goal_signature(draft.goal, names | {a.id: a.class_name for a in q.added}))
    return frozenset(out)


def _placement(q: SceneQuery, d: Draw, kind: AtomKind) -> bool:
    hosts = [h for h in q.of_class(*(CONTAINERS if kind is AtomKind.PUT_IN else SURFACES)) if q.state.nodes[h].kind == "fixture"]
    if not hosts:
        return False
    host = hosts[int(q.rng.integers(len(hosts)))]
    classes = [c for c, p in PROP_CLASSES.items() if q.state.nodes[host].class_name in p.hosts and "GRABBABLE" in p.properties]
    k = 2 if q.rng.random() < 0.3 else 1  # "both": two props to one host
    props = movable_to(q, classes, host, k, avoid=d.used) if classes else None
    if not props:
        return False
    relate = inside if kind is AtomKind.PUT_IN else on
    d.goal += [relate(p, host) for p in props]
    d.clauses.append(Clause(kind, tuple(q.name(p) for p in props), q.name(host)))
    d.used |= set(props)
    if kind is AtomKind.PUT_IN and q.state.nodes[host].class_name in OPENABLE and host not in d.used and q.rng.random() < 0.35:
        d.goal.append(state(host, "CLOSED"))  # "... and close it"
        d.clauses.append(Clause(AtomKind.CLOSE, (), q.name(host), anaphoric=True))
        d.used.add(host)
    return True


def _state_change(q: SceneQuery, d: Draw, kind: AtomKind) -> bool:
    want, start, classes = _STATE_ATOMS[kind]
    nodes = [n for n in q.of_class(*classes) if n not in d.used]
    if not nodes:
        return False
    node = nodes[int(q.rng.integers(len(nodes)))]
    if kind is AtomKind.WIPE:  # the expert wipes with a sponge: the house's, or one added
        sponge = next(iter(q.of_class("washingsponge")), None) or q.spawn(["washingsponge"])
        if sponge is None:
            return False
        d.tools.append(sponge)
    d.goal.append(state(node, want))
    d.edits.append(StateEdit(node, start))
    d.clauses.append(Clause(kind, (), q.name(node)))
    d.used.add(node)
    return True


def _wash(q: SceneQuery, d: Draw) -> bool:
    dishes = [p for p in q.props(WASHABLE) if p not in d.used]
    if not dishes:
        return False
    p = dishes[int(q.rng.integers(len(dishes)))]
    d.goal.append(state(p, "CLEAN"))
    d.edits.append(StateEdit(p, "DIRTY"))
    d.clauses.append(Clause(AtomKind.WASH, (q.name(p),), ""))
    d.used.add(p)
    return True


@cache
def held_out_wordings() -> tuple[re.Pattern, ...]:
    """The held-out templates' titles and description sentences as patterns (a slot matches any words)."""
    texts = [t for name in novel_templates(DatasetConfig()) for t in (*TEMPLATES[name].titles, *TEMPLATES[name].descriptions)]
    patterns = []
    for text in texts:
        pattern = ".+".join(re.escape(part) for part in re.split(r"\{\w+\}", text))
        for singular, plural in PLURAL_VERBS.items():  # "the {a} goes" is also worded "the bananas go"
            pattern = re.sub(rf"\b{singular}\b", f"(?:{singular}|{plural})", pattern)
        patterns.append(re.compile(pattern, re.IGNORECASE))
    return tuple(patterns)


def uses_held_out_wording(text: str) -> bool:
    """Whether `text`, or one of its sentences, is a held-out template's title or sentence."""
    sentences = [text, *(s.strip() + "." for s in text.rstrip(".").split(". "))]
    return any(p.fullmatch(s) or p.fullmatch(s.rstrip(".")) for p in held_out_wordings() for s in sentences)


def sample_goal(q: SceneQuery) -> TaskDraft | None:
    """One curriculum draft: 1 to `MAX_CLAUSES` clauses, each of a uniformly drawn kind, worded."""
    d, atoms, tries = Draw(), int(q.rng.integers(1, MAX_CLAUSES + 1)), 0
    kinds = list(AtomKind)
    while len(d.clauses) < atoms and tries < 4 * MAX_CLAUSES:
        tries += 1
        kind = kinds[int(q.rng.integers(len(kinds)))]
        if kind in (AtomKind.PUT_IN, AtomKind.PUT_ON):
            _placement(q, d, kind)
        elif kind is AtomKind.WASH:
            _wash(q, d)
        else:
            _state_change(q, d, kind)
    if not d.goal:
        return None
    for _ in range(8):  # a wording that happens to be a held-out template's is worded again
        title, description = title_of(d.clauses, q.rng), describe(d.clauses, q.rng)
        if not uses_held_out_wording(title) and not uses_held_out_wording(description):
            return TaskDraft(tuple(d.goal), {"title": title, "description": description}, tuple(d.edits), tuple(d.tools))
    return None


CURRICULUM_TEMPLATE = TaskTemplate(CURRICULUM, ("{title}",), ("{description}",), sample_goal)


def curriculum_task(seed: int, k: int, split: str = "train", cfg: DatasetConfig | None = None) -> TaskSpec | str:
    """Curriculum draft `k` in house `seed`, or why it was dropped (the builder's reasons, and a
    goal signature of a held-out template)."""
    task = make_task(CURRICULUM_TEMPLATE, seed, k, split, cfg or DatasetConfig())
    if isinstance(task, str):
        return task
    start = declared_state(task_scene(task))
    if goal_signature(task.goal, {n: s.class_name for n, s in start.nodes.items()}) in held_out_signatures():
        return "a held-out template's goal signature"
    return task


def house_curriculum(seed: int, drafts: int, split: str = "train") -> tuple[list[TaskSpec], Counter]:
    """The curriculum tasks of `drafts` draws in house `seed` (a goal drawn twice is kept once), and why the others were dropped."""
    tasks, dropped, goals = [], Counter(), set()
    for k in range(drafts):
        task = curriculum_task(seed, k, split)
        if isinstance(task, str):
            dropped[task] += 1
        elif task.goal in goals:
            dropped["goal repeats an earlier draft"] += 1
        else:
            goals.add(task.goal)
            tasks.append(task)
    return tasks, dropped


def curriculum_card(goals: list[tuple[tuple, ...]], plans: list[tuple[str, ...]], dropped: Counter | None = None) -> dict:
    """What a curriculum holds, for a data card: its goals' atoms by kind (placements by relation,
    state changes by state), the expert plans' verbs, the phrase bank, the exclusions.
    `goals`: each task's (relation, node, target) atoms; `plans`: each task's expert plan lines."""
    from embodied.tasks.phrasing import phrase_bank_size

    atoms = Counter(f"state {g[2]}" if g[0] == "STATE" else f"placed {g[0]}" for goal in goals for g in goal)
    verbs = Counter(line.split("]")[0].strip("[") for plan in plans for line in plan)
    return {"tasks": len(goals), "goal_atoms": sum(atoms.values()), "atoms_by_kind": dict(atoms.most_common()),
            "atoms_per_task": dict(sorted(Counter(len(g) for g in goals).items())), "expert_verbs": dict(verbs.most_common()),
            "phrase_bank": phrase_bank_size(), "held_out_signatures_excluded": len(held_out_signatures()),
            **({"dropped": dict(dropped.most_common())} if dropped is not None else {})}  # fmt: skip
