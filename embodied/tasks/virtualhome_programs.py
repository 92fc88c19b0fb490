"""VirtualHome programs grounded in an imported apartment: objects bound, effects replayed, goal read off.

A program names objects by program-local ids (`<cup> (1.1002)`). `bind_program` maps each to a
node of the physical scene whose class is the same or equivalent (`class_name_equivalence.json`,
then the catalog's aliases), a different node per instance, in id order. `replay_effects` then
runs the program with VirtualHome's semantics for what it changes in the world: a character with
two hands grabs props, puts them back onto surfaces (a host with no surface takes them inside) or
into containers, opens and switches what can be opened and switched. A step VirtualHome would
refuse (grabbing furniture, putting back what is not held, opening what has no door) means the
program does not run here. The goal is the difference between the final and the initial state:
the new ON / INSIDE edges of props, the new OPEN / CLOSED / ON / OFF states, and what the
character still holds at the end (HOLDS; two things held is more than this one-handed robot can).
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path

from embodied.scene.catalog import canonical_class
from embodied.scene.regions import region_names
from embodied.scene.spec import ROOM_CLASSES, Relation, SceneSpec
from embodied.state.goals import GoalCondition
from embodied.virtualhome.graph import data_file

_LINE = re.compile(r"^\s*\[(?P<verb>\w+)\]\s*(?P<rest>.*)$")
_OBJECT = re.compile(r"<(?P<name>[^<>]+)>\s*\((?P<inst>[^()]+)\)")
STATE_VERBS = {"OPEN": "OPEN", "CLOSE": "CLOSED", "SWITCHON": "ON", "SWITCHOFF": "OFF"}
PAIRS = {"OPEN": "CLOSED", "CLOSED": "OPEN", "ON": "OFF", "OFF": "ON"}
HANDS = 2  # VirtualHome's character


@dataclass(frozen=True)
class ProgramRecord:
    """One line of programs.jsonl. `index` is its line number (0-based), a stable id."""

    index: int
    id: str
    title: str
    description: str
    lines: tuple[str, ...]
    preconditions: tuple[dict, ...]


@dataclass(frozen=True)
class Step:
    verb: str
    objects: tuple[tuple[str, str], ...]  # (normalised name, instance)


@dataclass
class Effects:
    """What a program changed: prop -> (relation, host) for props placed anew, the (node, state) pairs set, props still held."""

    placed: dict[int, tuple[str, int]] = field(default_factory=dict)
    states: list[tuple[int, str]] = field(default_factory=list)  # (node, state) pairs, sorted
    held: list[int] = field(default_factory=list)


class ProgramDoesNotRun(ValueError):
    """A program step that VirtualHome's executor would refuse in this scene (the message says which)."""


class ObjectMissing(ProgramDoesNotRun):
    """A step would change an object the physical apartment lacks: the program does not bind there."""


@cache
def load_programs(data_dir: str) -> tuple[ProgramRecord, ...]:
    out = []
    with data_file(Path(data_dir), "programs.jsonl").open() as f:
        for i, text in enumerate(f):
            r = json.loads(text)
            out.append(ProgramRecord(i, r["id"], r["title"].strip(), r.get("description", "").strip(), tuple(r["program"]),
                                     tuple(r.get("preconditions", ()))))  # fmt: skip
    return tuple(out)


@cache
def equivalences(data_dir: str) -> dict[str, tuple[str, ...]]:
    raw = json.loads(data_file(Path(data_dir), "resources", "class_name_equivalence.json").read_text())
    return {k: tuple(v) for k, v in raw.items()}


def normalise(name: str) -> str:
    return name.strip().lower().replace(" ", "_")


def parse_steps(lines: tuple[str, ...]) -> list[Step]:
    steps = []
    for line in lines:
        m = _LINE.match(line)
        if m is None:
            raise ProgramDoesNotRun(f"malformed program line {line!r}")
        objects = tuple((normalise(o.group("name")), o.group("inst").strip()) for o in _OBJECT.finditer(m.group("rest")))
        steps.append(Step(m.group("verb").upper(), objects))
    return steps


def scene_classes(name: str, equivalence: dict[str, tuple[str, ...]]) -> list[str]:
    """Scene class names a program object name may stand for, most literal first."""
    raw = [name, *equivalence.get(name, ())]
    out = []
    for n in raw + [n.replace("_", "") for n in raw]:
        cls = n if n in ROOM_CLASSES else canonical_class(n)
        if cls is not None and cls not in out:
            out.append(cls)
    return out


def nodes_by_class(scene: SceneSpec) -> dict[str, list[int]]:
    out: dict[str, list[int]] = {}
    for node_id, cls in (
        [(r.id, r.class_name) for r in scene.rooms]
        + [(f.id, f.class_name) for f in scene.fixtures]
        + [(p.id, p.class_name) for p in scene.props]
    ):
        out.setdefault(cls, []).append(node_id)
    return {k: sorted(v) for k, v in out.items()}


EFFECT_VERBS = frozenset({"GRAB", "PUTBACK", "PUTIN", "PUTOBJBACK", "DROP", "RELEASE", *STATE_VERBS})


@dataclass
class Binding:
    """Program objects bound to scene nodes; `missing` are those the scene lacks (normalised names)."""

    nodes: dict[tuple[str, str], int]
    missing: list[tuple[str, str]]
    added: tuple = ()  # AddProp edits that placed an instance of a missing prop class


def bind_program(steps: list[Step], scene: SceneSpec, equivalence: dict[str, tuple[str, ...]]) -> Binding:
    """(name, instance) -> scene node, a different node per instance in id order; what finds no node is `missing`."""
    by_class = nodes_by_class(scene)
    bound: dict[tuple[str, str], int] = {}
    missing: list[tuple[str, str]] = []
    for step in steps:
        for key in step.objects:
            if key in bound or key in missing:
                continue
            options = [n for c in scene_classes(key[0], equivalence) for n in by_class.get(c, [])]
            free = [n for n in options if n not in bound.values()]
            if free:
                bound[key] = free[0]
            else:
                missing.append(key)
    return Binding(bound, missing)


def physical_steps(steps: list[Step], binding: Binding) -> list[Step]:
    """The steps that act on the scene's objects. A step about an object the scene lacks is left out
    when it changes nothing physical (WALK, FIND, LOOKAT, SIT: character facts); a step that would
    change it raises ProgramDoesNotRun naming it."""
    out = []
    for step in steps:
        lacking = [k for k in step.objects if k not in binding.nodes]
        if not lacking:
            out.append(step)
        elif step.verb in EFFECT_VERBS:
            raise ObjectMissing(f"{step.verb} needs <{lacking[0][0]}>, which the physical apartment lacks")
    return out


def _regions(scene: SceneSpec, node: int) -> set[str]:
    return {kind for _, kind in region_names(scene, node)}


def replay_effects(steps: list[Step], bound: dict[tuple[str, str], int], scene: SceneSpec, states: dict[int, set[str]]) -> Effects:
    """The effects of `steps` (all objects bound) on props and states, from the initial `states` (node -> states)."""
    props = {p.id: p for p in scene.props}
    fixtures = {f.id: f for f in scene.fixtures}
    props_of = {p.id: (p.relation, p.host_id) for p in scene.props}
    place = dict(props_of)
    now = {n: set(s) for n, s in states.items()}
    held: list[int] = []
    for step in steps:
        args = [bound[o] for o in step.objects]
        if step.verb in EFFECT_VERBS and not args:
            raise ProgramDoesNotRun(f"[{step.verb}] names no object")
        if step.verb == "GRAB":
            x = args[0]
            if x not in props:
                raise ProgramDoesNotRun(f"GRAB of {step.objects[0][0]}, which is not a prop the character can pick up")
            if x not in held:
                if len(held) == HANDS:
                    raise ProgramDoesNotRun("GRAB with both hands full")
                held.append(x)
                place.pop(x, None)
        elif step.verb in ("PUTBACK", "PUTIN") and len(args) == 2:
            x, y = args
            kinds = _regions(scene, y) if y in fixtures else set()
            if x not in held:
                raise ProgramDoesNotRun(f"{step.verb} of {step.objects[0][0]}, which the character does not hold")
            if step.verb == "PUTBACK" and kinds & {"surface", "interior"}:
                place[x] = (Relation.ON, y) if "surface" in kinds else (Relation.INSIDE, y)
            elif step.verb == "PUTIN" and "interior" in kinds:
                place[x] = (Relation.INSIDE, y)
            else:
                raise ProgramDoesNotRun(f"{step.verb} onto {step.objects[1][0]}, which has no surface or interior here")
            held.remove(x)
        elif step.verb == "PUTOBJBACK" and args and args[0] in held:
            held.remove(args[0])
            place[args[0]] = props_of[args[0]]
        elif step.verb in ("DROP", "RELEASE") and args and args[0] in held:
            held.remove(args[0])  # on the floor: no place a goal names
        elif step.verb in STATE_VERBS:
            y, target = args[0], STATE_VERBS[step.verb]
            if target not in now.get(y, set()) and PAIRS[target] not in now.get(y, set()):
                raise ProgramDoesNotRun(f"{step.verb} of {step.objects[0][0]}, which cannot be {target.lower()} here")
            now[y].discard(PAIRS[target])
            now[y].add(target)
    effects = Effects(held=list(held))
    effects.placed = {x: p for x, p in place.items() if p != props_of.get(x)}
    effects.states = sorted((n, s) for n, ss in now.items() for s in ss - states.get(n, set()) if s in PAIRS)
    return effects


def object_goal(effects: Effects, robot: int) -> tuple[GoalCondition, ...]:
    """The physical part of a program's goal: where props end up, the states set, and what the
    robot (node `robot`) holds at the end."""
    goal = [GoalCondition(rel, x, host) for x, (rel, host) in sorted(effects.placed.items())]
    goal += [GoalCondition("STATE", n, s) for n, s in effects.states]
    goal += [GoalCondition(Relation.HOLDS, robot, x) for x in sorted(effects.held)]
    return tuple(goal)
