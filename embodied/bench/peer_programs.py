"""VirtualHome's own crowd-sourced programs on one of its TestScene graphs, in both executors.

VirtualHome runs the scene file as it is; ours runs the same graph read with
`SymbolicState.from_graph` (kinds from VirtualHome's categories, hands as HOLDS). Program objects
(`<cup> (1.1002)`: program-local ids) are bound to scene nodes of the same or an equivalent class
(`class_name_equivalence.json`), a different node per instance where the scene has several;
programs with an object the scene lacks are skipped. The program's own preconditions are not
applied, so many programs fail early, in both executors alike or not: only agreement counts.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from pathlib import Path

from embodied.errors import UsageError
from embodied.paths import virtualhome_dir
from embodied.state.symbolic import SymbolicState

_OBJECT = re.compile(r"<(?P<name>[^<>]+)>\s*\((?P<id>[^()]+)\)")


@dataclass(frozen=True)
class Program:
    """One program grounded in a scene: script lines with scene node ids."""

    id: str
    title: str
    lines: tuple[str, ...]


def scene_graph(scene: int, root: Path | None = None) -> dict:
    """VirtualHome's `TestScene{scene}` environment graph (scenes 1 to 7)."""
    path = (root or virtualhome_dir()) / "scenes" / f"TestScene{scene}_graph.json"
    if not path.is_file():
        valid = sorted(int(p.name[9:-11]) for p in path.parent.glob("TestScene*_graph.json")) if path.parent.is_dir() else []
        raise UsageError(f"no VirtualHome scene {scene} at {path}; valid scenes: {valid or 'none (no data directory)'}")
    return json.loads(path.read_text())


def _candidates(name: str, equivalence: dict[str, list[str]]) -> list[str]:
    """Scene class names a program object name may stand for, most literal first."""
    names = [name, *equivalence.get(name, [])]
    return list(dict.fromkeys([*names, *(n.replace("_", "") for n in names)]))


def bind(lines: list[str], by_class: dict[str, list[int]], equivalence: dict[str, list[str]]) -> tuple[str, ...] | None:
    """`lines` with each program object replaced by a scene node (`by_class`: class -> node ids,
    sorted), or None when some object has no node of its class in the scene."""
    bound: dict[tuple[str, str], tuple[str, int]] = {}
    used: set[int] = set()
    out = []
    for line in lines:
        for m in _OBJECT.finditer(line):
            key = (m.group("name").strip().lower().replace(" ", "_"), m.group("id").strip())
            if key in bound:
                continue
            options = [(c, n) for c in _candidates(key[0], equivalence) for n in by_class.get(c, [])]
            if not options:
                return None
            bound[key] = next(((c, n) for c, n in options if n not in used), options[0])
            used.add(bound[key][1])

        def sub(m: re.Match) -> str:
            cls, node = bound[(m.group("name").strip().lower().replace(" ", "_"), m.group("id").strip())]
            return f"<{cls}> ({node})"

        out.append(_OBJECT.sub(sub, line))
    return tuple(out)


def grounded_programs(graph: dict, limit: int, root: Path | None = None) -> list[Program]:
    """The first `limit` programs of `programs.jsonl` (in file order) that bind in `graph`."""
    root = root or virtualhome_dir()
    equivalence = json.loads((root / "resources" / "class_name_equivalence.json").read_text())
    by_class: dict[str, list[int]] = {}
    for n in sorted(graph["nodes"], key=lambda n: n["id"]):
        by_class.setdefault(n["class_name"], []).append(int(n["id"]))
    out: list[Program] = []
    with (root / "programs.jsonl").open() as f:
        for text in f:
            if len(out) >= limit:
                break
            record = json.loads(text)
            lines = bind(record["program"], by_class, equivalence)
            if lines:
                out.append(Program(record["id"], record["title"], lines))
    return out


def scene_state(graph: dict) -> SymbolicState:
    """The scene as our executor sees it."""
    return SymbolicState.from_graph(graph)
