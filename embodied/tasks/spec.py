"""Task specifications: a goal over a scene, plus the initial-state edits that set the task up.

A `TaskSpec` is plain data and round-trips through JSON (`to_json` / `from_json`), so datasets are
JSONL files a person can read. Goals are predicates in the symbolic vocabulary:

- `GoalCondition("INSIDE", 12, 5)`: prop 12 is inside container 5;
- `GoalCondition("ON", 12, 7)`: prop 12 is on surface 7;
- `GoalCondition("STATE", 5, "CLOSED")`: node 5 is CLOSED (OPEN / CLOSED / ON / OFF / CLEAN / DIRTY);
- `GoalCondition("HOLDS", 1, 12)`: the robot (node 1) holds prop 12 (VirtualHome programs that end holding something).
"""

from __future__ import annotations

import copy
from dataclasses import asdict, dataclass, field

from embodied.errors import UsageError
from embodied.scene.spec import PropSpec, Relation, SceneKind, SceneSpec
from embodied.state.goals import GoalCondition, goal_from_rows
from embodied.state.symbolic import SymbolicState

OPPOSITE = {"OPEN": "CLOSED", "CLOSED": "OPEN", "ON": "OFF", "OFF": "ON", "CLEAN": "DIRTY", "DIRTY": "CLEAN"}


@dataclass(frozen=True)
class StateEdit:
    """Set `node` to `state` before the episode (the opposite state is removed)."""

    node: int
    state: str


@dataclass(frozen=True)
class AddProp:
    """Add prop `id` of `class_name` ON or INSIDE fixture `host`, at a free spot drawn with `seed`."""

    id: int
    class_name: str
    host: int
    relation: str  # ON (a surface region) or INSIDE (an interior region)
    seed: int = 0


Edit = StateEdit | AddProp


class EditError(ValueError):
    """An initial-state edit that cannot be applied to the scene (the message says why)."""


@dataclass(frozen=True)
class SceneRef:
    """Which scene a task happens in: a procedural house by `seed`, or a VirtualHome apartment by `name` ('TestScene3')."""

    kind: SceneKind = SceneKind.PROCEDURAL  # a MANUAL scene is passed to the runner whole (`load_scene` cannot build it)
    seed: int = 0
    name: str = ""

    def __post_init__(self) -> None:
        if self.kind not in tuple(SceneKind):
            raise ValueError(f"unknown scene kind {self.kind!r}; valid kinds: {', '.join(SceneKind)}")
        object.__setattr__(self, "kind", SceneKind(self.kind))  # JSON gives the kind as a plain string

    def key(self) -> str:
        return f"{self.kind}:{self.seed}" if self.kind is SceneKind.PROCEDURAL else f"{self.kind}:{self.name}"


@dataclass(frozen=True)
class TaskSpec:
    id: str
    title: str
    description: str
    template: str
    scene: SceneRef
    goal: tuple[GoalCondition, ...]
    initial_edits: tuple[Edit, ...] = ()
    expert_plan: tuple[str, ...] = ()  # script lines
    split: str = ""
    metadata: dict = field(default_factory=dict, compare=False)

    def goal_text(self, class_names: dict[int, str]) -> list[str]:
        return [g.describe(class_names) for g in self.goal]

    def to_json(self) -> dict:
        d = asdict(self)
        d["goal"] = [g.to_row() for g in self.goal]
        d["initial_edits"] = [[e.node, e.state] if isinstance(e, StateEdit) else {"add": e.class_name, "id": e.id, "host": e.host,
                              "relation": e.relation, "seed": e.seed} for e in self.initial_edits]  # fmt: skip
        d["expert_plan"] = list(self.expert_plan)
        return d

    @classmethod
    def from_json(cls, d: dict) -> TaskSpec:
        return cls(
            id=d["id"], title=d["title"], description=d["description"], template=d["template"], scene=SceneRef(**d["scene"]),
            goal=goal_from_rows(d["goal"]),
            initial_edits=tuple(_edit_from_json(e) for e in d["initial_edits"]),
            expert_plan=tuple(d.get("expert_plan", ())), split=d.get("split", ""), metadata=dict(d.get("metadata", {})),
        )  # fmt: skip


def _edit_from_json(e) -> Edit:
    if isinstance(e, dict):
        return AddProp(int(e["id"]), e["add"], int(e["host"]), e["relation"], int(e.get("seed", 0)))
    return StateEdit(int(e[0]), e[1])


def goal_progress(goal: tuple[GoalCondition, ...], state: SymbolicState) -> tuple[int, int]:
    """(conditions that hold, conditions) in `state`."""
    return sum(g.holds(state) for g in goal), len(goal)


def scene_fingerprint(scene: SceneSpec) -> str:
    """A short hash of everything in a scene spec (positions to 0.1 mm), to detect stale datasets."""
    import hashlib
    import json

    from embodied.manifest import to_jsonable

    def rounded(x):
        if isinstance(x, float):
            return round(x, 4)
        if isinstance(x, list):
            return [rounded(v) for v in x]
        if isinstance(x, dict):
            return {k: rounded(v) for k, v in x.items()}
        return x

    text = json.dumps(rounded(to_jsonable(scene)), sort_keys=True)
    return hashlib.sha1(text.encode()).hexdigest()[:16]


def load_scene(ref: SceneRef) -> SceneSpec:
    if ref.kind is SceneKind.PROCEDURAL:
        from embodied.scene.generator import generate_house

        return generate_house(ref.seed)
    if ref.kind is SceneKind.VIRTUALHOME:
        from embodied.paths import virtualhome_dir
        from embodied.virtualhome.importer import load_apartment_scene

        return load_apartment_scene(ref.name, str(virtualhome_dir()))
    raise ValueError(f"a {ref.kind} scene is passed in whole, not referenced")


def apply_edits(scene: SceneSpec, edits: tuple[Edit, ...]) -> SceneSpec:
    """A copy of `scene` with every edit applied: states set (their opposites removed), props added."""
    out = copy.deepcopy(scene)
    doors = {d.door_id: d for d in out.doorways if d.door_id is not None}
    fixtures = {f.id: f for f in out.fixtures}
    props = {p.id: p for p in out.props}
    for e in edits:
        if isinstance(e, AddProp):
            props[e.id] = add_prop(out, e)
            continue
        if e.node in doors:
            states = doors[e.node].door_states
        elif e.node in fixtures:
            states = fixtures[e.node].states
        elif e.node in props:
            states = props[e.node].states
        else:
            raise EditError(f"edit names node {e.node}, which is not a door, fixture or prop of scene {scene.name}")
        states.discard(OPPOSITE.get(e.state, ""))
        states.add(e.state)
    return out


def add_prop(scene: SceneSpec, e: AddProp) -> PropSpec:
    """Place the new prop of `e` in `scene` (in place); raises `EditError` when nothing fits."""
    import numpy as np

    from embodied.scene.catalog import prop_class
    from embodied.scene.placement import free_spot
    from embodied.scene.regions import region_frame, region_names

    if e.id in scene.node_ids():
        raise EditError(f"cannot add prop {e.id}: the scene already has a node with that id")
    host = scene.fixture(e.host)
    cls = prop_class(e.class_name)
    kind = "surface" if e.relation == Relation.ON else "interior"
    rng = np.random.default_rng([e.seed, e.id])
    names = [n for n, k in region_names(scene, host.id) if k == kind]
    for i in rng.permutation(len(names)):
        frame = region_frame(scene, host.id, names[int(i)])
        spot = free_spot(scene, frame, cls, rng)
        if spot is not None:
            x, y, yaw = spot
            position = (float(x), float(y), frame.support_z)
            states = {"CLEAN"} if cls.dirtiable else set()
            prop = PropSpec(e.id, cls.name, host.room_id, e.relation, host.id, frame.name, position, float(yaw), states)
            scene.props.append(prop)
            return prop
    raise EditError(f"no free spot for a {e.class_name} {e.relation} {host.class_name} {host.id}")


class StaleTaskError(UsageError):
    """A task whose scene no longer matches the one it was generated in (the generator changed)."""


def task_scene(task: TaskSpec) -> SceneSpec:
    """The scene of `task` with its initial edits applied; checks the scene is the one the task was made in."""
    scene = load_scene(task.scene)
    expected = task.metadata.get("scene_fingerprint")
    if expected and scene_fingerprint(scene) != expected:
        rebuild = "embodied virtualhome import" if task.scene.kind is SceneKind.VIRTUALHOME else "embodied dataset build"
        raise StaleTaskError(f"task {task.id}: scene {task.scene.key()} differs from the one the task was built in (the scene "
                             f"builder changed since); rebuild the tasks with `{rebuild}`")  # fmt: skip
    return apply_edits(scene, task.initial_edits)
