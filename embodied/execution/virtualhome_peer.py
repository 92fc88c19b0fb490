"""VirtualHome's own evolving-graph executor as a peer of `SymbolicExecutor`, for cross-checks.

`load_evolving_graph()` imports `virtualhome/simulation/evolving_graph` from the installed
`virtualhome==2.3.0` wheel as a package of its own: the wheel's top-level `__init__` edits sys.path
and imports Unity clients, so it is never run. `to_vh_graph` writes a `SymbolicState` in
VirtualHome's vocabulary, and `VirtualHomePeer` runs script lines on it one at a time, with objects
bound by id (VirtualHome's `instance_selection`), so both executors act on the same nodes.
"""

from __future__ import annotations

import importlib
import importlib.util
import random
import sys
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from types import ModuleType

from embodied.errors import UsageError
from embodied.paths import virtualhome_dir
from embodied.scene.spec import PLACEMENTS, Relation
from embodied.state.symbolic import SymbolicState

INSTALL = "pip install --no-deps virtualhome==2.3.0"
_PACKAGE = "_virtualhome_evolving_graph"  # private name: never clashes with an importable `virtualhome`
ROBOT_CLASS = "character"  # VirtualHome finds its agent by this class name
_CATEGORY = {"room": "Rooms", "floor": "Floor", "door": "Doors", "robot": "Characters"}  # VirtualHome tests category == "Rooms"


class PeerUnavailable(UsageError, ImportError):
    """VirtualHome's executor (or its data directory) is missing; the message says how to get it
    (a `UsageError`, so the CLI prints it as one line)."""


@cache
def load_evolving_graph() -> ModuleType:
    """The `evolving_graph` package of the installed wheel, with `environment`, `execution`,
    `scripts` and `utils` loaded. Raises `PeerUnavailable` naming the install command."""
    spec = importlib.util.find_spec("virtualhome")  # finds the wheel without running its __init__
    root = Path(next(iter(spec.submodule_search_locations or ()), "")) / "simulation" / "evolving_graph" if spec else None
    if root is None or not (root / "__init__.py").is_file():
        raise PeerUnavailable(f"VirtualHome's executor is not installed; install it with `{INSTALL}`")
    pkg = importlib.util.spec_from_file_location(_PACKAGE, root / "__init__.py", submodule_search_locations=[str(root)])
    assert pkg is not None and pkg.loader is not None
    module = importlib.util.module_from_spec(pkg)
    sys.modules[_PACKAGE] = module
    seed_state = random.getstate()  # its utils module calls random.seed(123) on import
    try:
        pkg.loader.exec_module(module)
        for sub in ("environment", "execution", "scripts"):
            importlib.import_module(f"{_PACKAGE}.{sub}")
    except Exception:
        sys.modules.pop(_PACKAGE, None)
        raise
    finally:
        random.setstate(seed_state)
    return module


def resources_dir() -> Path:
    """VirtualHome's `resources/` (class-name equivalences, properties); raises `PeerUnavailable`."""
    path = virtualhome_dir() / "resources"
    if not (path / "class_name_equivalence.json").is_file():
        raise PeerUnavailable(f"no VirtualHome data at {path.parent}; set $VIRTUALHOME_DIR to the folder with resources/ and scenes/")
    return path


def to_vh_graph(state: SymbolicState) -> dict:
    """`state` as a VirtualHome environment-graph dict (`nodes`, `edges`).

    Properties and states VirtualHome has no enum member for are left out. CLOSE is symmetric
    there, and its scene graphs also join every object to what it stands on or is in by CLOSE
    (its "loose" closeness rule reads those edges), so both are written. HOLDS becomes HOLDS_RH:
    the robot's one hand is the character's right hand."""
    eg = load_evolving_graph()
    props = {p.name for p in eg.environment.Property}
    states = {s.name for s in eg.environment.State}
    nodes = []
    for n in sorted(state.nodes.values(), key=lambda n: n.id):
        robot = n.id == state.robot_id
        nodes.append({"id": n.id, "class_name": ROBOT_CLASS if robot else n.class_name,
                      "category": _CATEGORY.get("robot" if robot else n.kind, n.category or "Props"),
                      "properties": sorted(n.properties & props), "states": sorted(n.states & states)})  # fmt: skip
    edges: set[tuple[int, str, int]] = set()
    for e in state.edges:
        if e.relation in PLACEMENTS:
            edges.add((e.src, e.relation, e.dst))
            if state.nodes[e.dst].kind != "room":
                edges |= {(e.src, Relation.CLOSE, e.dst), (e.dst, Relation.CLOSE, e.src)}
        elif e.relation == Relation.CLOSE:
            edges |= {(e.src, Relation.CLOSE, e.dst), (e.dst, Relation.CLOSE, e.src)}
        elif e.relation == Relation.HOLDS:
            edges.add((e.src, "HOLDS_RH", e.dst))
    return {"nodes": nodes, "edges": [{"from_id": a, "relation_type": r, "to_id": b} for a, r, b in sorted(edges)]}


@dataclass(frozen=True)
class PeerStep:
    """One script line in VirtualHome: did it succeed, and VirtualHome's messages (or exception)."""

    line: str
    success: bool
    message: str = ""
    raised: bool = False  # VirtualHome raised instead of reporting (e.g. an agent in no room)


class VirtualHomePeer:
    """VirtualHome's `ScriptExecutor` on one state; `execute(line)` applies a line if it succeeds.

    `state` is ours (converted with `to_vh_graph`) or a VirtualHome graph dict used as it is
    (e.g. a TestScene file)."""

    def __init__(self, state: SymbolicState | dict, resources: Path | None = None):
        eg = load_evolving_graph()
        self._eg = eg
        equivalence = eg.utils.load_name_equivalence(str((resources or resources_dir()) / "class_name_equivalence.json"))
        graph = eg.environment.EnvironmentGraph(state if isinstance(state, dict) else to_vh_graph(state))
        self._executor = eg.execution.ScriptExecutor(graph, equivalence)
        self._state = eg.environment.EnvironmentState(graph, equivalence, instance_selection=True)

    def execute(self, line: str) -> PeerStep:
        """Run one script line such as `[GRAB] <cup> (12)` (ids are node ids)."""
        scripts = self._eg.scripts
        try:
            script = scripts.Script([scripts.parse_script_line(line, 0)])
        except scripts.ScriptParseException as e:
            return PeerStep(line, False, f"parse error: {e}")
        info = self._executor.info
        seen = len(info.messages)
        try:
            ok, state = self._executor.execute_one_step(script, self._state)
        except Exception as e:  # VirtualHome asserts on states it does not expect; report, never raise
            return PeerStep(line, False, f"{type(e).__name__}: {e}", raised=True)
        if ok:
            self._state = state
        return PeerStep(line, bool(ok), "; ".join(info.messages[seen:]))

    def graph(self) -> dict:
        """The current VirtualHome graph dict (HOLDS_RH / HOLDS_LH, symmetric CLOSE, ...)."""
        return self._state.to_dict()

    def state(self) -> SymbolicState:
        """The current graph read back with `SymbolicState.from_graph` (kinds from categories)."""
        return SymbolicState.from_graph(self.graph())
