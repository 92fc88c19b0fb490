"""Physics -> symbols: read the symbolic state from MuJoCo data, using geometry and contacts.

- INSIDE(a, c): the centre of a's bounding box lies in an interior volume of container c.
- ON(a, s): a's bottom is within `support_tolerance` of a support plane of s (a fixture surface,
  a prop with SURFACES such as a plate, or the floor) and a's centre lies over that surface.
- HOLDS(robot, a): a grasp weld to a is active, or a touches both fingers.
- CLOSE(robot, a): a's bounding box is within `close_distance` (horizontally) of the base centre.
- OPEN/CLOSED from door and drawer joint travel, ON/OFF from the rocker switch angle.

Support and containment are geometric, so they also hold for sleeping bodies (MuJoCo computes no
contacts for them); holding uses contacts, which the moving gripper always has.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from embodied.scene.bindings import RegionBinding, SceneIndex
from embodied.scene.builder import GRASP_WELD_PREFIX, CompiledScene
from embodied.state.symbolic import Edge, NodeState, SymbolicState


@dataclass(frozen=True)
class ReadoutConfig:
    """Tolerances of the physics-to-symbol readout (metres unless stated)."""

    support_tolerance: float = 0.012
    surface_margin: float = 0.01
    inside_margin: float = 0.01
    close_distance: float = 1.3
    closed_fraction: float = 0.1  # open fraction at or below which a door or drawer is CLOSED


def world_aabb(model: mujoco.MjModel, data: mujoco.MjData, geom_ids) -> tuple[np.ndarray, np.ndarray]:
    """World-axis bounding box (lo (3,), hi (3,)) of a set of geoms at the current state."""
    lo = np.full(3, np.inf)
    hi = np.full(3, -np.inf)
    for g in geom_ids:
        c_local, h_local = model.geom_aabb[g, :3], model.geom_aabb[g, 3:]
        rot = data.geom_xmat[g].reshape(3, 3)
        c = data.geom_xpos[g] + rot @ c_local
        h = np.abs(rot) @ h_local
        lo = np.minimum(lo, c - h)
        hi = np.maximum(hi, c + h)
    return lo, hi


class StateReader:
    """Reads `SymbolicState`s of one compiled scene. Build once, call `read(data)` often."""

    def __init__(self, scene: CompiledScene, config: ReadoutConfig | None = None):
        self.scene = scene
        self.config = config or ReadoutConfig()
        m, idx = scene.model, scene.index
        self.index: SceneIndex = idx
        self._node_geoms: dict[int, list[int]] = {}
        for g in range(m.ngeom):
            node = idx.body_owner.get(int(m.geom_bodyid[g]))
            if node is not None and node != idx.robot.node_id and (m.geom_contype[g] or m.geom_conaffinity[g]):
                self._node_geoms.setdefault(node, []).append(g)
        self._interiors = [r for r in idx.regions if r.kind == "interior"]
        self._surfaces = [r for r in idx.regions if r.kind == "surface"]
        self._weld_ids = [e for e in range(m.neq) if (m.eq(e).name or "").startswith(GRASP_WELD_PREFIX)]

    # ---- geometry helpers --------------------------------------------------------------------
    def _local(self, data: mujoco.MjData, region: RegionBinding, point: np.ndarray) -> np.ndarray:
        rot = data.xmat[region.body_id].reshape(3, 3)
        return rot.T @ (point - data.xpos[region.body_id]) - region.center

    def _plane_z(self, data: mujoco.MjData, region: RegionBinding) -> float:
        rot = data.xmat[region.body_id].reshape(3, 3)
        return float((data.xpos[region.body_id] + rot @ region.center)[2])

    def container_of(self, data: mujoco.MjData, node_id: int, point: np.ndarray) -> RegionBinding | None:
        """The interior (of another node) that contains `point`, or None."""
        m = self.config.inside_margin
        for r in self._interiors:
            if r.node_id != node_id and np.all(np.abs(self._local(data, r, point)) <= r.half + m):
                return r
        return None

    def support_of(self, data: mujoco.MjData, node_id: int, center: np.ndarray, bottom: float) -> RegionBinding | None:
        """The surface (of another node) that `node_id` rests on, or None."""
        best, best_gap = None, self.config.support_tolerance
        for r in self._surfaces:
            if r.node_id == node_id:
                continue
            local = self._local(data, r, center)
            if np.any(np.abs(local[:2]) > r.half[:2] + self.config.surface_margin):
                continue
            gap = abs(bottom - self._plane_z(data, r))
            if gap <= best_gap:
                best, best_gap = r, gap
        return best

    def placement_of(self, data: mujoco.MjData, node_id: int) -> RegionBinding | None:
        """The region a prop is INSIDE or ON (floors excluded), as the readout decides it."""
        lo, hi = world_aabb(self.scene.model, data, self._node_geoms[node_id])
        center = 0.5 * (lo + hi)
        return self.container_of(data, node_id, center) or self.support_of(data, node_id, center, float(lo[2]))

    def room_at(self, x: float, y: float) -> int | None:
        for rid, rect in self.index.rooms.items():
            if rect.contains(x, y):
                return rid
        return None

    def held_props(self, data: mujoco.MjData) -> set[int]:
        m, idx = self.scene.model, self.index
        held: set[int] = set()
        for e in self._weld_ids:
            if data.eq_active[e]:
                node = idx.body_owner.get(int(m.eq_obj2id[e]))
                if node in idx.props:  # a welded door handle is not held
                    held.add(node)
        left, right = idx.robot.left_finger_geom_ids, idx.robot.right_finger_geom_ids
        touching: dict[int, set[str]] = {}
        for c in data.contact[: data.ncon]:
            for mine, other in ((c.geom1, c.geom2), (c.geom2, c.geom1)):
                side = "L" if mine in left else "R" if mine in right else None
                if side is None:
                    continue
                node = idx.body_owner.get(int(m.geom_bodyid[other]))
                if node is not None and node in idx.props:
                    touching.setdefault(node, set()).add(side)
        held |= {n for n, sides in touching.items() if sides == {"L", "R"}}
        return held

    # ---- the readout ---------------------------------------------------------------------------
    def read(self, data: mujoco.MjData, attributes: dict[int, set[str]] | None = None) -> SymbolicState:
        """The symbolic state of `data`. `attributes` carries non-physical states (CLEAN/DIRTY)."""
        m, idx, cfg = self.scene.model, self.index, self.config
        attributes = attributes or {}
        edges: set[Edge] = set()
        states: dict[int, set[str]] = {n: set(attributes.get(n, ())) for n in idx.nodes}
        robot = idx.robot.node_id
        base_xy = data.site_xpos[idx.robot.base_site_id][:2]
        robot_room = self.room_at(*base_xy)
        if robot_room is not None:
            edges.add(Edge(robot, "INSIDE", robot_room))
        held = self.held_props(data)
        edges |= {Edge(robot, "HOLDS", p) for p in held}

        for node_id, geoms in self._node_geoms.items():
            info = idx.nodes[node_id]
            lo, hi = world_aabb(m, data, geoms)
            center = 0.5 * (lo + hi)
            if info.kind == "door":
                hinge_xy = data.xpos[info.body_id][:2]  # the door frame sits at the doorway centre
                rooms = {self.room_at(*(hinge_xy + d)) for d in ((0.3, 0.0), (-0.3, 0.0), (0.0, 0.3), (0.0, -0.3))}
                edges |= {Edge(node_id, "INSIDE", r) for r in rooms if r is not None}
            else:
                room = self.room_at(*center[:2])
                if room is not None:
                    edges.add(Edge(node_id, "INSIDE", room))
            nearest = np.clip(base_xy, lo[:2], hi[:2])
            if np.linalg.norm(nearest - base_xy) <= cfg.close_distance:
                edges.add(Edge(robot, "CLOSE", node_id))
            if info.kind == "fixture" and info.body_id is not None:
                pos = data.xpos[info.body_id]
                support = self.support_of(data, node_id, pos + [0, 0, 0.01], float(pos[2]))
                if support is not None:
                    edges.add(Edge(node_id, "ON", support.node_id))
            if info.kind != "prop" or node_id in held:
                continue
            container = self.container_of(data, node_id, center)
            if container is not None:
                edges.add(Edge(node_id, "INSIDE", container.node_id))
                continue
            support = self.support_of(data, node_id, center, float(lo[2]))
            if support is not None:
                edges.add(Edge(node_id, "ON", support.node_id))
            elif lo[2] <= cfg.support_tolerance:
                room = self.room_at(*center[:2])
                if room is not None:
                    edges.add(Edge(node_id, "ON", idx.floor_of_room[room]))

        for node_id, arts in idx.articulations.items():
            frac = max(a.open_fraction(data.qpos) for a in arts)
            states[node_id].add("OPEN" if frac > cfg.closed_fraction else "CLOSED")
        for node_id, sw in idx.switches.items():
            states[node_id].add("ON" if data.qpos[sw.qpos_adr] > 0.0 else "OFF")
        nodes = {n: NodeState(n, i.class_name, i.category, i.properties, frozenset(states[n]), i.kind) for n, i in idx.nodes.items()}
        return SymbolicState(nodes, frozenset(edges), robot)
