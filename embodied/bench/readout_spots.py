"""`SpotPlanner`: adversarial spots around one fixture, for `embodied bench readout`.

Candidates are drawn per kind (`SpotKind`) and tried in a round robin across kinds, so a scene
capped at `max_props` still gets every kind; each candidate tries a few prop classes and keeps
the first whose start box is free (`Obstacles.clear`). Tops must be open to the sky and outside
every interior (an interior's floor is an INSIDE spot, not a top).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from itertools import zip_longest

import mujoco
import numpy as np

from embodied.bench.readout_cases import (
    EDGE_INSETS,
    HOVER_GAP,
    LIFT,
    MIN_FACE,
    NARROW_WIDTH,
    OVERHANGS,
    SPACING,
    Face,
    Obstacles,
    SceneCase,
    Spot,
    SpotKind,
    node_faces,
    prop_pools,
    scene_interiors,
)
from embodied.scene.builder import CompiledScene
from embodied.scene.catalog import prop_class

TOP_KINDS = frozenset(
    {SpotKind.TOP, SpotKind.ROOF, SpotKind.EDGE, SpotKind.OVERHANG, SpotKind.BALANCED, SpotKind.HELD_ABOVE, SpotKind.TIPPED, SpotKind.PLATE}
)
DROP_KINDS = frozenset({SpotKind.OVERHANG, SpotKind.TIPPED})  # meant to fall: only in `drops` scenes
Pose = tuple[float, float, float, float]  # x, y, z of the prop's bottom centre (m), yaw (rad)
Candidate = tuple[SpotKind, str, Callable[[str], Pose | None]]  # kind, pool name, pose of a prop class


@dataclass(frozen=True)
class SpotConfig:
    edges_per_side: int = 2  # EDGE spots per side of each top (and one OVERHANG)
    per_face: int = 2  # HELD_ABOVE, TIPPED and PLATE spots per top
    beside_per_side: int = 2  # BESIDE spots per side of the fixture
    under_per_face: int = 2  # UNDER spots per top with room under it
    inside_per_interior: int = 5  # the middle and four corners
    max_props: int = 48  # per scene
    tries: int = 3  # prop classes tried per candidate


class SpotPlanner:
    """Plans the spots of one `SceneCase` on its compiled fixture-only scene."""

    def __init__(self, case: SceneCase, scene: CompiledScene, fixture: int, host: int | None, rng: np.random.Generator, cfg: SpotConfig):
        m, idx = scene.model, scene.index
        data = scene.make_data()
        self.rng, self.cfg, self.case = rng, cfg, case
        solid = [g for g in range(m.ngeom) if m.geom_contype[g] and idx.body_owner.get(int(m.geom_bodyid[g])) != idx.robot.node_id]
        boxes = [g for g in solid if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX]
        self.obstacles = Obstacles(m, data, boxes)
        self.faces = [
            f
            for f in node_faces(m, data, idx.solid_geoms(m, fixture))
            if 2 * f.half.min() >= 0.5 * MIN_FACE and 2 * f.half.max() >= MIN_FACE
        ]
        self.host_faces = node_faces(m, data, idx.solid_geoms(m, host)) if host is not None else []
        self.interiors = scene_interiors(scene, data)
        self.own_interiors = [i for i in self.interiors if i[0] == fixture]
        body = idx.nodes[fixture].body_id
        self.base = data.xpos[body].copy()  # the fixture's frame sits on what it stands on
        self.rot = data.xmat[body].reshape(3, 3).copy()
        corners = [
            data.geom_xpos[g] + data.geom_xmat[g].reshape(3, 3) @ (m.geom_size[g] * s)
            for g in idx.solid_geoms(m, fixture)
            for s in ((1, 1, 1), (-1, -1, 1), (1, -1, 1), (-1, 1, 1))
        ]
        local = (np.array(corners) - self.base) @ self.rot[:2].T if corners else np.zeros((1, 2))
        self.extent = local.min(axis=0), local.max(axis=0)  # the fixture's footprint in its frame (m)
        self.pools = prop_pools()
        self.spots: list[Spot] = []

    # ---- candidates ------------------------------------------------------------------------
    def plan(self) -> list[Spot]:
        floor = [] if self.case.drops else [self._under_candidates(), self._beside_candidates()]
        tops = [c for c in self._top_candidates() if self.case.drops or c[0] not in DROP_KINDS]
        groups = [tops, self._interior_candidates(), *floor]
        for cand in (c for round_ in zip_longest(*groups) for c in round_ if c is not None):
            if len(self.spots) >= self.cfg.max_props:
                break
            self._try(*cand)
        return self.spots

    def _top_candidates(self) -> list[Candidate]:
        out: list[Candidate] = []
        for f in sorted(self.faces, key=lambda f: -f.half.prod()):
            if 2 * f.half.min() < NARROW_WIDTH:
                out.append((SpotKind.BALANCED, "flat", self._on_face(f, lambda c: (0.0, 0.0))))
                continue
            mid = SpotKind.ROOF if self._roofs_interior(f) else SpotKind.TOP
            out.append((mid, "any", self._on_face(f, lambda c: tuple(self.rng.uniform(-0.01, 0.01, 2)))))
            for axis in (0, 1):
                for sign in (-1.0, 1.0):
                    for _ in range(self.cfg.edges_per_side):
                        out.append((SpotKind.EDGE, "any", self._on_face(f, self._edge(f, axis, sign, EDGE_INSETS))))
                    out.append((SpotKind.OVERHANG, "any", self._on_face(f, self._edge(f, axis, sign, tuple(-o for o in OVERHANGS)))))
            anywhere = lambda c, f=f: tuple(0.6 * f.half * self.rng.uniform(-1, 1, 2))  # noqa: E731
            for _ in range(self.cfg.per_face):
                out.append((SpotKind.HELD_ABOVE, "any", self._on_face(f, anywhere)))
                out.append((SpotKind.TIPPED, "any", self._on_face(f, anywhere)))
                out.append((SpotKind.PLATE, "plate", self._on_face(f, self._plate_spot(f))))
        return out

    def _edge(self, f: Face, axis: int, sign: float, insets: tuple[float, ...]) -> Callable[[str], tuple[float, float]]:
        """Centre `inset` (m, drawn from `insets`; negative is past the edge) inside side (axis, sign)."""

        def uv(name: str) -> tuple[float, float]:
            reach = max(f.half[1 - axis] - max(prop_class(name).half_xy), 0.0)
            out = [0.0, 0.0]
            out[axis] = sign * (f.half[axis] - float(self.rng.choice(insets)))
            out[1 - axis] = float(self.rng.uniform(-reach, reach))
            return out[0], out[1]

        return uv

    def _plate_spot(self, f: Face) -> Callable[[str], tuple[float, float]]:
        """Half the plates anywhere in the middle of the top, half centred 1-2.5 cm inside an edge."""

        def uv(name: str) -> tuple[float, float]:
            if self.rng.random() < 0.5:
                return tuple(0.5 * f.half * self.rng.uniform(-1, 1, 2))
            axis, sign = int(self.rng.integers(2)), float(self.rng.choice((-1.0, 1.0)))
            out = [0.0, 0.0]
            out[axis] = sign * (f.half[axis] - self.rng.uniform(0.01, 0.025))
            out[1 - axis] = float(self.rng.uniform(-0.5, 0.5) * f.half[1 - axis])
            return out[0], out[1]

        return uv

    def _on_face(self, f: Face, uv: Callable[[str], tuple[float, float]]) -> Callable[[str], Pose | None]:
        def pose(name: str) -> Pose:
            x, y, z = f.point(*uv(name))
            return x, y, z, float(self.rng.uniform(-math.pi, math.pi))

        return pose

    def _interior_candidates(self) -> list[Candidate]:
        kind = SpotKind.INSIDE_OPEN if "OPEN" in self.case.states else SpotKind.INSIDE
        out: list[Candidate] = []
        for _, center, half, rot in self.own_interiors:
            corners = [(0.0, 0.0), (1, 1), (-1, 1), (1, -1), (-1, -1)][: self.cfg.inside_per_interior]
            for su, sv in corners:
                out.append((kind, "any", self._in_interior(center, half, rot, su, sv)))
        return out

    def _in_interior(self, center, half, rot, su: float, sv: float) -> Callable[[str], Pose | None]:
        def pose(name: str) -> Pose | None:
            cls = prop_class(name)
            turn = float(self.rng.choice((0.0, 0.5 * math.pi)))
            hx, hy = cls.half_xy[::-1] if turn else cls.half_xy
            room_u, room_v = half[0] - hx - 0.008, half[1] - hy - 0.008
            if min(room_u, room_v) < 0 or cls.height > 2 * half[2] - 0.01:
                return None
            p = center + rot @ np.array([su * room_u, sv * room_v, -half[2]])
            return float(p[0]), float(p[1]), float(p[2]), math.atan2(rot[1, 0], rot[0, 0]) + turn

        return pose

    def _under_candidates(self) -> list[Candidate]:
        out: list[Candidate] = []
        for f in self.faces:
            clearance = f.underside - self.base[2]
            if clearance < 0.06 or f.half.prod() < 0.01:
                continue
            for _ in range(self.cfg.under_per_face):
                out.append((SpotKind.UNDER, "any", self._under(f, clearance)))
        return out

    def _under(self, f: Face, clearance: float) -> Callable[[str], Pose | None]:
        def pose(name: str) -> Pose | None:
            if prop_class(name).height > clearance - 0.01:
                return None
            x, y, _ = f.point(*(0.8 * f.half * self.rng.uniform(-1, 1, 2)))
            return x, y, float(self.base[2]), float(self.rng.uniform(-math.pi, math.pi))

        return pose

    def _beside_candidates(self) -> list[Candidate]:
        return [
            (SpotKind.BESIDE, "any", self._beside(axis, sign))
            for axis in (0, 1)
            for sign in (-1, 1)
            for _ in range(self.cfg.beside_per_side)
        ]

    def _beside(self, axis: int, sign: float) -> Callable[[str], Pose | None]:
        lo, hi = self.extent

        def pose(name: str) -> Pose | None:
            hx, hy = prop_class(name).half_xy
            yaw = float(self.rng.uniform(-math.pi, math.pi))
            reach = abs(math.cos(yaw)) * (hx, hy)[axis] + abs(math.sin(yaw)) * (hy, hx)[axis]  # half width along the side's normal
            local = np.zeros(2)
            local[axis] = (hi if sign > 0 else lo)[axis] + sign * (reach + self.rng.uniform(0.005, 0.05))
            local[1 - axis] = self.rng.uniform(lo[1 - axis], hi[1 - axis])
            x, y = self.base[:2] + local @ self.rot[:2, :2].T
            if self.host_faces and not any(
                np.all(np.abs(np.linalg.solve(f.axes.T, [x, y] - f.center[:2])) <= f.half) for f in self.host_faces
            ):
                return None  # beside a mounted fixture means on the host's top
            return float(x), float(y), float(self.base[2]), yaw + math.atan2(self.rot[1, 0], self.rot[0, 0])

        return pose

    # ---- validation ------------------------------------------------------------------------
    def _try(self, kind: SpotKind, pool: str, pose_of: Callable[[str], Pose | None]) -> None:
        names = self.pools[pool]
        for name in self.rng.choice(names, size=min(self.cfg.tries, len(names)), replace=False):
            pose = pose_of(str(name))
            if pose is not None and self._accept(kind, str(name), pose):
                return

    def _accept(self, kind: SpotKind, name: str, pose: Pose) -> bool:
        x, y, face_z, yaw = pose  # the height of what the prop stands on
        z = face_z + (self.rng.uniform(*HOVER_GAP) if kind is SpotKind.HELD_ABOVE else 0.0)
        hx, hy = prop_class(name).half_xy
        h = prop_class(name).height
        half = np.array([hx, hy, 0.5 * h])
        rot, quat = np.eye(3), None
        if kind is SpotKind.TIPPED:  # any orientation: plan with the turned box's world bounds
            q = self.rng.normal(size=4)
            quat = tuple(float(v) for v in q / np.linalg.norm(q))
            rot = np.zeros(9)
            mujoco.mju_quat2Mat(rot, np.array(quat))
            rot = rot.reshape(3, 3)
            half, yaw = np.abs(rot) @ half, 0.0
        center = np.array([x, y, z + LIFT + half[2]])
        if not self.obstacles.clear(center, half, yaw):
            return False
        if kind in TOP_KINDS and (self.obstacles.covered(x, y, face_z) or self._in_interior_volume(np.array([x, y, face_z + 0.01]))):
            return False
        self.obstacles.add(center, half + [SPACING, SPACING, 0.0], yaw)
        origin = center - rot @ [0.0, 0.0, 0.5 * h]  # the body origin is the prop's bottom centre
        self.spots.append(Spot(kind, name, tuple(float(v) for v in origin), yaw, quat))
        if kind is SpotKind.PLATE:  # stack a prop on it, anywhere over the plate's top
            r = min(prop_class(name).half_xy) - 0.005
            top = z + LIFT + h

            def on_plate(n: str) -> Pose:
                a, rho = self.rng.uniform(-math.pi, math.pi), r * math.sqrt(self.rng.random())
                return x + rho * math.cos(a), y + rho * math.sin(a), top, float(self.rng.uniform(-math.pi, math.pi))

            self._try(SpotKind.ON_PLATE, "small", on_plate)
        return True

    def _roofs_interior(self, f: Face) -> bool:
        """True when one of the fixture's interiors lies under the middle of top `f`."""
        for _, c, h, rot in self.own_interiors:
            local = rot.T @ (f.center - c)
            if np.all(np.abs(local[:2]) <= h[:2]) and local[2] >= h[2]:
                return True
        return False

    def _in_interior_volume(self, p: np.ndarray) -> bool:
        return any(np.all(np.abs(rot.T @ (p - c)) <= h) for _, c, h, rot in self.interiors)
