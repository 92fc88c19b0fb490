"""Physics -> symbols: read the symbolic state from MuJoCo data, using geometry and contacts.

- INSIDE(a, c): the centre of a's bounding box lies in an interior volume of container c (within
  `inside_margin`) and a's bottom lies below the volume's top (a prop on a basin's rim is not in it).
- ON(a, s): a's exact bottom is within `support_tolerance` of the plane of a support face of s and
  a's footprint overlaps that face (`supports.SupportFaces`: every up-facing top of a fixture's
  boxes, and the top of a prop with SURFACES such as a plate); a face under a's centre beats one
  its footprint only reaches, then the nearest plane wins. Otherwise ON the floor of the room
  when a's bottom is within `support_tolerance` of the floor.
- HOLDS(robot, a): a grasp weld to a is active, or a touches both fingers.
- CLOSE(robot, a): a's bounding box is within `close_distance` (horizontally) of the base centre.
- OPEN/CLOSED from door and drawer joint travel, ON/OFF from the rocker switch angle.

INSIDE is tested first, then ON a support face, then ON the floor. The Surface regions are not used
for ON: they are the generator's and the skills' placement areas, smaller than the physical tops
(`placement_of` still answers with them). Support and containment are geometric, so they also
hold for sleeping bodies (MuJoCo computes no contacts for them); holding uses contacts, which the
moving gripper always has.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from embodied.scene.bindings import RegionBinding, SceneIndex
from embodied.scene.builder import GRASP_WELD_PREFIX, CompiledScene
from embodied.scene.spec import Relation
from embodied.state.supports import FaceTest, GeomBottoms, SupportFaces, SupportQuery
from embodied.state.symbolic import CLOSE_DISTANCE, Edge, NodeState, SymbolicState


@dataclass(frozen=True)
class ReadoutConfig:
    """Tolerances of the physics-to-symbol readout (metres unless stated)."""

    support_tolerance: float = 0.012  # |prop bottom - support plane| that still reads ON, centre over the face
    touch_tolerance: float = 0.002  # the same for a face only the footprint reaches; how far below an interior's top a bottom must be
    surface_margin: float = 0.01  # past a Surface region's edge, for `placement_of` only
    face_margin: float = 0.002  # between a prop's footprint and a support face that it still rests on
    face_min_up: float = 0.985  # z component of a support face's normal (about 10 degrees of tilt)
    inside_margin: float = 0.01  # past an interior's walls, for the centre of a prop INSIDE it
    close_distance: float = CLOSE_DISTANCE
    closed_fraction: float = 0.1  # open fraction at or below which a door or drawer is CLOSED


def geom_aabbs(model: mujoco.MjModel, data: mujoco.MjData, geom_ids) -> tuple[np.ndarray, np.ndarray]:
    """World-axis bounding boxes (lo (n, 3), hi (n, 3)) of each geom in `geom_ids`."""
    ids = np.asarray(geom_ids, dtype=int).reshape(-1)
    rot = data.geom_xmat[ids].reshape(-1, 3, 3)
    c = data.geom_xpos[ids] + np.einsum("nij,nj->ni", rot, model.geom_aabb[ids, :3])
    h = np.einsum("nij,nj->ni", np.abs(rot), model.geom_aabb[ids, 3:])
    return c - h, c + h


def world_aabb(model: mujoco.MjModel, data: mujoco.MjData, geom_ids) -> tuple[np.ndarray, np.ndarray]:
    """World-axis bounding box (lo (3,), hi (3,)) of a set of geoms at the current state."""
    if len(geom_ids) == 0:
        return np.full(3, np.inf), np.full(3, -np.inf)
    lo, hi = geom_aabbs(model, data, geom_ids)
    return lo.min(axis=0), hi.max(axis=0)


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
        # Flat arrays for vectorised geometry: every node's geoms back to back, and region tables.
        self._order = list(self._node_geoms)
        self._flat = np.concatenate([np.asarray(self._node_geoms[n], dtype=int) for n in self._order]) if self._order else np.zeros(0, int)
        self._starts = np.cumsum([0] + [len(self._node_geoms[n]) for n in self._order[:-1]])
        self._tables = {kind: self._region_table(regions) for kind, regions in (("interior", self._interiors), ("surface", self._surfaces))}
        self._faces = SupportFaces.collect(m, idx)
        c = self.config
        self._face_test = FaceTest(c.support_tolerance, c.touch_tolerance, c.face_margin, c.face_min_up)
        self._bottoms = GeomBottoms(m, self._flat)
        kinds = np.array([idx.nodes[n].kind for n in self._order])
        self._prop_rows = np.flatnonzero(kinds == "prop")
        self._fixture_rows = np.array([k for k in np.flatnonzero(kinds == "fixture") if idx.nodes[self._order[k]].body_id is not None], int)

    @staticmethod
    def _region_table(regions: list[RegionBinding]) -> dict[str, np.ndarray]:
        return {
            "node": np.array([r.node_id for r in regions], dtype=int),
            "body": np.array([r.body_id for r in regions], dtype=int),
            "center": np.array([r.center for r in regions]).reshape(-1, 3),
            "half": np.array([r.half for r in regions]).reshape(-1, 3),
        }

    def _locals(self, data: mujoco.MjData, kind: str, point: np.ndarray) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """`point` in the frame of every region of `kind` (n, 3), relative to each region's centre."""
        t = self._tables[kind]
        rot = data.xmat[t["body"]].reshape(-1, 3, 3)
        rel = point - data.xpos[t["body"]]
        return np.einsum("nji,nj->ni", rot, rel) - t["center"], t

    # ---- geometry helpers --------------------------------------------------------------------
    def container_of(self, data: mujoco.MjData, node_id: int, point: np.ndarray) -> RegionBinding | None:
        """The interior (of another node) that contains `point`, or None."""
        if not self._interiors:
            return None
        local, t = self._locals(data, "interior", point)
        inside = np.all(np.abs(local) <= t["half"] + self.config.inside_margin, axis=1) & (t["node"] != node_id)
        hits = np.flatnonzero(inside)
        return self._interiors[int(hits[0])] if len(hits) else None

    def support_of(self, data: mujoco.MjData, node_id: int, center: np.ndarray, bottom: float) -> RegionBinding | None:
        """The surface (of another node) that `node_id` rests on, or None."""
        if not self._surfaces:
            return None
        local, t = self._locals(data, "surface", center)
        over = np.all(np.abs(local[:, :2]) <= t["half"][:, :2] + self.config.surface_margin, axis=1) & (t["node"] != node_id)
        # Height of each support plane: the point's height minus its height above that plane.
        gap = np.abs(bottom - (center[2] - local[:, 2]))
        gap[~over] = np.inf
        best = int(np.argmin(gap))
        return self._surfaces[best] if gap[best] <= self.config.support_tolerance else None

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

    def _containers(self, data: mujoco.MjData, points: np.ndarray, bottoms: np.ndarray, owners: np.ndarray) -> np.ndarray:
        """Node id (P,) of the first interior of another node containing each point (P, 3), or -1.
        The bottom (P,) must lie below the interior's top: a flat prop lying across a basin's rim
        has its centre within `inside_margin` of the basin, but it is on the rim, not in the sink."""
        t = self._tables["interior"]
        if len(points) == 0 or len(t["node"]) == 0:
            return np.full(len(points), -1, dtype=int)
        rot = data.xmat[t["body"]].reshape(-1, 3, 3)
        rel = points[:, None, :] - data.xpos[t["body"]][None, :, :]  # (P, I, 3)
        local = np.einsum("nji,pnj->pni", rot, rel) - t["center"]
        sunk = local[..., 2] - (points[:, None, 2] - bottoms[:, None]) < t["half"][:, 2] - self.config.touch_tolerance  # upright interiors
        inside = np.all(np.abs(local) <= t["half"] + self.config.inside_margin, axis=-1) & sunk & (t["node"][None, :] != owners[:, None])
        first = np.argmax(inside, axis=1)
        return np.where(inside[np.arange(len(points)), first], t["node"][first], -1)

    def _placements(self, data: mujoco.MjData, lo: np.ndarray, hi: np.ndarray) -> list[Edge]:
        """INSIDE / ON edges of every prop (INSIDE, else ON a support face, else ON the floor) and
        the ON edge of every fixture standing on another; `lo`, `hi` (n, 3) are the bounding boxes
        of the nodes in `self._order`."""
        m, cfg, order = self.scene.model, self.config, np.asarray(self._order, dtype=int)
        props, fixtures = self._prop_rows, self._fixture_rows
        centers = 0.5 * (lo + hi)
        bottoms = np.minimum.reduceat(self._bottoms(m, data), self._starts) if len(order) else np.zeros(0)
        inside = self._containers(data, centers[props], bottoms[props], order[props])
        edges = [Edge(int(order[k]), Relation.INSIDE, int(c)) for k, c in zip(props, inside, strict=True) if c >= 0]
        free = props[inside < 0]
        base = data.xpos[[self.index.nodes[int(order[k])].body_id for k in fixtures]].reshape(-1, 3)  # a fixture's frame is at its bottom
        reach = np.concatenate([0.5 * (hi - lo)[free, :2], np.zeros((len(fixtures), 2))])  # a fixture stands on its frame's point
        query = SupportQuery(
            np.concatenate([centers[free], base]),
            np.concatenate([bottoms[free], base[:, 2]]),
            reach,
            np.concatenate([order[free], order[fixtures]]),
        )
        hosts = self._faces.find(m, data, query, self._face_test)
        for node, host, point, bottom in zip(query.owners, hosts, query.centers, query.bottoms, strict=True):
            if host >= 0:
                edges.append(Edge(int(node), "ON", int(host)))
            elif bottom <= cfg.support_tolerance and self.index.nodes[int(node)].kind == "prop":
                room = self.room_at(*point[:2])
                if room is not None:
                    edges.append(Edge(int(node), "ON", self.index.floor_of_room[room]))
        return edges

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
            edges.add(Edge(robot, Relation.INSIDE, robot_room))
        held = self.held_props(data)
        edges |= {Edge(robot, Relation.HOLDS, p) for p in held}
        edges |= {Edge(floor, Relation.INSIDE, room) for room, floor in idx.floor_of_room.items()}  # as declared_state has them

        all_lo, all_hi = geom_aabbs(m, data, self._flat)
        node_lo = np.minimum.reduceat(all_lo, self._starts, axis=0)
        node_hi = np.maximum.reduceat(all_hi, self._starts, axis=0)
        centers = 0.5 * (node_lo + node_hi)
        for k, node_id in enumerate(self._order):
            info = idx.nodes[node_id]
            lo, hi = node_lo[k], node_hi[k]
            if info.kind == "door":
                hinge_xy = data.xpos[info.body_id][:2]  # the door frame sits at the doorway centre
                rooms = {self.room_at(*(hinge_xy + d)) for d in ((0.3, 0.0), (-0.3, 0.0), (0.0, 0.3), (0.0, -0.3))}
                edges |= {Edge(node_id, Relation.INSIDE, r) for r in rooms if r is not None}
            else:
                room = self.room_at(*centers[k, :2])
                if room is not None:
                    edges.add(Edge(node_id, Relation.INSIDE, room))
            nearest = np.clip(base_xy, lo[:2], hi[:2])
            if np.linalg.norm(nearest - base_xy) <= cfg.close_distance:
                edges.add(Edge(robot, Relation.CLOSE, node_id))
        edges |= {e for e in self._placements(data, node_lo, node_hi) if e.src not in held}

        for node_id, arts in idx.articulations.items():
            frac = max(a.open_fraction(data.qpos) for a in arts)
            states[node_id].add("OPEN" if frac > cfg.closed_fraction else "CLOSED")
        for node_id, sw in idx.switches.items():
            states[node_id].add("ON" if data.qpos[sw.qpos_adr] > 0.0 else "OFF")
        nodes = {n: NodeState(n, i.class_name, i.category, i.properties, frozenset(states[n]), i.kind) for n, i in idx.nodes.items()}
        return SymbolicState(nodes, frozenset(edges), robot)
