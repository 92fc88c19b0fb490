"""Symbolic state in VirtualHome's graph vocabulary: nodes with states, and typed edges.

Relations: ON(a, b), INSIDE(a, b) (b a container or a room), HOLDS(robot, a), CLOSE(robot, a).
Node states: OPEN / CLOSED, ON / OFF, CLEAN / DIRTY. `to_graph()` writes VirtualHome's JSON form
(`nodes`, `edges` with `from_id`, `to_id`, `relation_type`); `describe()` writes the text a planner
reads. Nothing here knows about MuJoCo.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field

from embodied.scene.spec import PLACEMENTS, Relation

RELATIONS: tuple[Relation, ...] = tuple(Relation)
NODE_STATES: tuple[str, ...] = ("OPEN", "CLOSED", "ON", "OFF", "CLEAN", "DIRTY")
PHYSICAL_STATES: frozenset[str] = frozenset({"OPEN", "CLOSED", "ON", "OFF"})
CLOSE_DISTANCE = 1.3  # m: CLOSE(robot, a) when a's box is this near the base centre, horizontally
NODE_KINDS: tuple[str, ...] = ("robot", "room", "floor", "door", "fixture", "prop")
HAND_RELATIONS = {"HOLDS_RH": Relation.HOLDS, "HOLDS_LH": Relation.HOLDS}  # VirtualHome's two hands -> the robot's one


@dataclass(frozen=True, order=True)
class Edge:
    src: int
    relation: str
    dst: int


@dataclass(frozen=True)
class NodeState:
    id: int
    class_name: str
    category: str
    properties: frozenset[str]
    states: frozenset[str] = frozenset()
    kind: str = "object"

    def label(self) -> str:
        """Script-style name, e.g. `<fridge> (5)`."""
        return f"<{self.class_name}> ({self.id})"


def infer_kind(node: dict) -> str:
    """The kind (`NODE_KINDS`) of a graph node that carries none, from VirtualHome's category and
    class name: `Rooms` -> room, `Characters` -> robot, floors, doors (and door jambs), anything
    GRABBABLE -> prop, the rest (furniture, appliances, walls, ...) -> fixture."""
    category, class_name = node.get("category") or "", node.get("class_name", "")
    if category == "Rooms":
        return "room"
    if category == "Characters" or class_name == "character":
        return "robot"
    if category in ("Floor", "Floors") or class_name == "floor":
        return "floor"
    if category == "Doors" or class_name in ("door", "doorjamb"):
        return "door"
    return "prop" if "GRABBABLE" in (node.get("properties") or ()) else "fixture"


@dataclass(frozen=True)
class SymbolicState:
    """One snapshot of the world as a planner sees it."""

    nodes: dict[int, NodeState]
    edges: frozenset[Edge]
    robot_id: int
    _by_src: dict[int, list[Edge]] = field(default_factory=dict, compare=False, repr=False)

    def __post_init__(self) -> None:
        for e in self.edges:
            self._by_src.setdefault(e.src, []).append(e)

    # ---- queries -------------------------------------------------------------------------------
    def has(self, src: int, relation: str, dst: int) -> bool:
        return Edge(src, relation, dst) in self.edges

    def targets(self, src: int, relation: str) -> list[int]:
        return sorted(e.dst for e in self._by_src.get(src, ()) if e.relation == relation)

    def room_of(self, node_id: int) -> int | None:
        rooms = [d for d in self.targets(node_id, Relation.INSIDE) if self.nodes[d].kind == "room"]
        return rooms[0] if rooms else None

    def held(self) -> list[int]:
        return self.targets(self.robot_id, Relation.HOLDS)

    def states_of(self, node_id: int) -> frozenset[str]:
        return self.nodes[node_id].states

    def facts(self, relations: Iterable[str] = (*PLACEMENTS, Relation.HOLDS), states: Iterable[str] = NODE_STATES) -> frozenset[tuple]:
        """Comparable facts: ('ON', a, b)-style edges and ('STATE', a, 'OPEN')-style states."""
        rel, st = set(relations), set(states)
        out = {(e.relation, e.src, e.dst) for e in self.edges if e.relation in rel}
        out |= {("STATE", n.id, s) for n in self.nodes.values() for s in n.states if s in st}
        return frozenset(out)

    # ---- serialisation -----------------------------------------------------------------------
    def to_graph(self) -> dict:
        """VirtualHome environment-graph JSON (ids, class names, properties, states, edges)."""
        nodes = [
            {"id": n.id, "class_name": n.class_name, "category": n.category, "properties": sorted(n.properties), "states": sorted(n.states),
             "kind": n.kind}
            for n in sorted(self.nodes.values(), key=lambda n: n.id)
        ]  # fmt: skip
        edges = [{"from_id": e.src, "to_id": e.dst, "relation_type": e.relation} for e in sorted(self.edges)]
        return {"nodes": nodes, "edges": edges, "robot_id": self.robot_id}

    @classmethod
    def from_graph(cls, graph: dict) -> SymbolicState:
        """Inverse of `to_graph`; also reads VirtualHome's own graphs, whose nodes carry no kind
        (`infer_kind` gives it), whose hands are HOLDS_RH / HOLDS_LH (read as HOLDS) and whose
        CLOSE joins any two objects (only the robot's CLOSE edges are kept: here CLOSE is the
        robot's). Other relations (FACING, BETWEEN, ...) are dropped."""
        nodes = {
            int(n["id"]): NodeState(int(n["id"]), n["class_name"], n.get("category") or "", frozenset(n.get("properties") or ()),
                                    frozenset(n.get("states") or ()), n.get("kind") or infer_kind(n))
            for n in graph["nodes"]
        }  # fmt: skip
        robot = graph.get("robot_id", min((i for i, n in nodes.items() if n.kind == "robot"), default=None))
        if robot is None:
            raise ValueError("the graph has no robot node (a node with kind 'robot' or category 'Characters', or a 'robot_id' key)")
        edges = set()
        for e in graph["edges"]:
            src, relation, dst = int(e["from_id"]), HAND_RELATIONS.get(e["relation_type"], e["relation_type"]), int(e["to_id"])
            if relation in RELATIONS and (relation != Relation.CLOSE or src == int(robot)):
                edges.add(Edge(src, relation, dst))
        return cls(nodes, frozenset(edges), int(robot))

    def describe(self) -> str:
        """Plain-text state for a planner: where the robot is, and each room's objects."""
        label = lambda i: self.nodes[i].label()  # noqa: E731
        lines = []
        room = self.room_of(self.robot_id)
        held = ", ".join(label(i) for i in self.held()) or "nothing"
        lines.append(f"The robot is in {label(room) if room else 'no room'} and holds {held}.")
        close = [i for i in self.targets(self.robot_id, Relation.CLOSE)]
        if close:
            lines.append("Close to the robot: " + ", ".join(label(i) for i in close) + ".")
        for rid in sorted(i for i, n in self.nodes.items() if n.kind == "room"):
            members = sorted(e.src for e in self.edges if e.relation == Relation.INSIDE and e.dst == rid and e.src != self.robot_id)
            lines.append(f"{label(rid)}:")
            for m in members:
                n = self.nodes[m]
                if n.kind in ("prop", "floor"):  # props ON a floor are listed below, with their host
                    continue
                if any(self.nodes[h].kind == "fixture" for h in self.targets(m, Relation.ON) if h in self.nodes):
                    continue  # an appliance mounted on a fixture is listed once, under its host
                st = f" [{', '.join(sorted(n.states))}]" if n.states else ""
                lines.append(f"  {label(m)}{st}")
                for e in sorted(e for e in self.edges if e.dst == m and e.relation in PLACEMENTS):
                    p = self.nodes[e.src]
                    pst = f" [{', '.join(sorted(p.states))}]" if p.states else ""
                    lines.append(f"    {label(e.src)}{pst} {e.relation} {label(m)}")
            for m in members:
                n = self.nodes[m]
                if n.kind == "prop" and not any(
                    t in self.nodes and self.nodes[t].kind == "fixture"
                    for t in self.targets(m, Relation.ON) + self.targets(m, Relation.INSIDE)
                ):
                    where = ", ".join(f"{r} {label(t)}" for r in PLACEMENTS for t in self.targets(m, r) if self.nodes[t].kind != "room")
                    lines.append(f"  {label(m)}" + (f" {where}" if where else ""))
        return "\n".join(lines)


def agreement(
    declared: SymbolicState,
    observed: SymbolicState,
    relations: Iterable[str] = (*PLACEMENTS, Relation.HOLDS),
    states: Iterable[str] = NODE_STATES,
) -> float:
    """Jaccard agreement (0..1) between the facts of two states; 1.0 when both are empty."""
    a = declared.facts(relations, states)
    b = observed.facts(relations, states)
    union = a | b
    return 1.0 if not union else len(a & b) / len(union)


def fact_key(fact: tuple) -> str:
    """The order facts are listed in: their text, a relation written as its name (`Relation.ON` as 'ON')."""
    return str(tuple(str(x) if isinstance(x, str) else x for x in fact))


def disagreements(declared: SymbolicState, observed: SymbolicState) -> dict[str, list[tuple]]:
    """Facts only in `declared` ('missing') or only in `observed` ('extra'), for error messages."""
    a, b = declared.facts(), observed.facts()
    return {"missing": sorted(a - b, key=fact_key), "extra": sorted(b - a, key=fact_key)}


def neighbourhood(state: SymbolicState, node: int) -> set[int]:
    """What a robot standing at `node` is CLOSE to: the node, its hosts and its contents."""
    out, frontier = {node}, [node]
    while frontier:  # hosts, then their hosts (a plate on a table: the table)
        n = frontier.pop()
        for r in PLACEMENTS:
            for h in state.targets(n, r):
                if h not in out and state.nodes[h].kind not in ("room",):
                    out.add(h)
                    frontier.append(h)
    frontier = list(out)
    while frontier:  # contents of anything close
        n = frontier.pop()
        for e in state.edges:
            if e.dst == n and e.relation in PLACEMENTS and e.src not in out:
                out.add(e.src)
                frontier.append(e.src)
    return out
