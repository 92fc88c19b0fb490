"""VirtualHome environment graphs read into the world frame: nodes with boxes, and their edges.

VirtualHome's boxes are in Unity axes (metres, y up, left-handed). Unity (x, y, z) maps to the
world's (x, z, y): Unity's ground plane (x, z) becomes the world's (x, y) seen from above with the
same handedness on screen, so a floor plan drawn from the world frame matches VirtualHome's top view.
"""

from __future__ import annotations

import json
from collections import defaultdict
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

from embodied.errors import UsageError
from embodied.scene.spec import Relation

SCENE_NUMBERS: tuple[int, ...] = (1, 2, 3, 4, 5, 6, 7)
ROOM_CATEGORY = "Rooms"


@dataclass(frozen=True)
class VHNode:
    """One graph node. `center` and `size` are world-frame (x, y, z) in metres, z up."""

    id: int
    class_name: str
    category: str
    center: tuple[float, float, float]
    size: tuple[float, float, float]
    states: frozenset[str]
    properties: frozenset[str]
    prefab_name: str

    @property
    def bottom(self) -> float:
        return self.center[2] - 0.5 * self.size[2]

    @property
    def top(self) -> float:
        return self.center[2] + 0.5 * self.size[2]

    def xy_bounds(self) -> tuple[float, float, float, float]:
        """(xmin, ymin, xmax, ymax) of the box seen from above (m)."""
        (cx, cy, _), (sx, sy, _) = self.center, self.size
        return (cx - 0.5 * sx, cy - 0.5 * sy, cx + 0.5 * sx, cy + 0.5 * sy)


@dataclass(frozen=True)
class VHEdge:
    src: int
    relation: str  # ON, INSIDE, BETWEEN, CLOSE, FACING
    dst: int


@dataclass
class VHGraph:
    """A VirtualHome apartment graph: `name` is e.g. 'TestScene1'."""

    name: str
    nodes: dict[int, VHNode]
    edges: list[VHEdge]

    @cached_property
    def _out(self) -> dict[tuple[int, str], list[int]]:
        out: dict[tuple[int, str], list[int]] = defaultdict(list)
        for e in self.edges:
            out[(e.src, e.relation)].append(e.dst)
        return out

    def targets(self, node_id: int, relation: str) -> list[int]:
        return self._out.get((node_id, relation), [])

    def rooms(self) -> list[VHNode]:
        return sorted((n for n in self.nodes.values() if n.category == ROOM_CATEGORY), key=lambda n: n.id)

    def room_of(self, node_id: int) -> int | None:
        """The room the graph puts a node INSIDE, or None."""
        return next((r for r in self.targets(node_id, Relation.INSIDE) if self.nodes[r].category == ROOM_CATEGORY), None)

    def of_class(self, *class_names: str) -> list[VHNode]:
        return sorted((n for n in self.nodes.values() if n.class_name in class_names), key=lambda n: n.id)


def unity_to_world(v: list[float]) -> tuple[float, float, float]:
    """Unity (x, y up, z) -> world (x, y, z up)."""
    return (float(v[0]), float(v[2]), float(v[1]))


def scene_name(number: int) -> str:
    if number not in SCENE_NUMBERS:
        raise UsageError(f"VirtualHome scene {number} does not exist; valid scenes: {', '.join(map(str, SCENE_NUMBERS))}")
    return f"TestScene{number}"


def scene_number(name: str) -> int:
    """'TestScene3' or '3' -> 3; the error names the valid scenes."""
    digits = name.removeprefix("TestScene")
    if not digits.isdigit() or int(digits) not in SCENE_NUMBERS:
        raise UsageError(f"unknown VirtualHome scene {name!r}; valid scenes: TestScene1 .. TestScene{SCENE_NUMBERS[-1]} (or 1 .. 7)")
    return int(digits)


def data_file(data_dir: Path, *parts: str) -> Path:
    """A file of the VirtualHome data directory; a clear error when it is missing."""
    path = Path(data_dir).joinpath(*parts)
    if not path.is_file():
        raise UsageError(
            f"VirtualHome data file {path} not found; point --data or VIRTUALHOME_DIR at the VirtualHome data directory "
            "(scenes/, resources/, programs.jsonl)"
        )
    return path


def load_graph(data_dir: Path, number: int) -> VHGraph:
    """Apartment `number` (1..7) from `data_dir/scenes/TestScene{number}_graph.json`."""
    name = scene_name(number)
    raw = json.loads(data_file(data_dir, "scenes", f"{name}_graph.json").read_text())
    nodes = {}
    for n in raw["nodes"]:
        box = n.get("bounding_box") or {"center": [0, 0, 0], "size": [0, 0, 0]}
        nodes[int(n["id"])] = VHNode(
            int(n["id"]), n["class_name"], n.get("category", ""), unity_to_world(box["center"]), unity_to_world(box["size"]),
            frozenset(n.get("states", ())), frozenset(n.get("properties", ())), n.get("prefab_name", ""),
        )  # fmt: skip
    edges = [VHEdge(int(e["from_id"]), e["relation_type"], int(e["to_id"])) for e in raw["edges"]]
    return VHGraph(name, nodes, edges)
