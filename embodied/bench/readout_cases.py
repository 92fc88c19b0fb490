"""Adversarial placements for `embodied bench readout`: one fixture per scene, props on every top.

Spots are planned on the compiled fixture-only scene (articulations at their initial state), from
the fixture's own geoms: every up-facing collidable box open to the sky is a top. A spot is kept
only when the prop's box at that pose overlaps no geom and no other prop (`Obstacles`), so every
prop starts free; what it then rests on after settling is the truth's business, not the plan's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from enum import Enum

import mujoco
import numpy as np

from embodied.scene.builder import CompiledScene
from embodied.scene.catalog import PROP_CLASSES, PropClass, fixture_class
from embodied.scene.draft import SceneDraft
from embodied.scene.spec import PropSpec, SceneSpec

NARROW_WIDTH = 0.12  # m: a top narrower than this is a rim or ledge that props balance on
MIN_FACE = 0.03  # m: smaller tops (handle ends, mounts) get no spots
EDGE_INSETS = (0.004, 0.008, 0.012, 0.016, 0.02)  # m from a top's physical edge in to the prop's centre
OVERHANGS = (0.002, 0.006, 0.012)  # m from a top's physical edge out to the prop's centre
HOVER_GAP = (0.02, 0.05)  # m between a held-above prop's bottom and the top under it
LIFT = 0.001  # m: props start this far above their support
SPACING = 0.015  # m kept between planned props
ROOM = 6.0  # m, side of the square room; the fixture stands at its centre
SCENE_YAWS = (0.0, 2.1, -0.9, math.pi)  # rad, fixture yaw per scene index


class SpotKind(Enum):
    TOP = "top"  # the middle of an open top
    ROOF = "roof"  # the middle of a container's top (fridge, microwave, cabinet, dishwasher)
    EDGE = "edge"  # centre inside a top's physical edge by 4 mm to 2 cm (past the old region edge)
    OVERHANG = "overhang"  # centre 2-12 mm past a top's edge: it tips off, or hangs on by friction
    BALANCED = "balanced"  # on a top narrower than NARROW_WIDTH (sink rim, backrest, door panel)
    INSIDE = "inside"  # on an interior's floor (shelf, drawer, basin), door or drawer closed
    INSIDE_OPEN = "inside_open"  # the same with the door or drawer open
    UNDER = "under"  # on the floor under a top (a table, an open door panel)
    BESIDE = "beside"  # just beside the fixture, on the floor or on the host it is mounted on
    HELD_ABOVE = "held_above"  # hovering 2-5 cm over a top (gravity compensated)
    TIPPED = "tipped"  # dropped onto a top in a random orientation (a rolled apple, a cup on its side)
    PLATE = "plate"  # a plate on a top
    ON_PLATE = "on_plate"  # a prop on that plate


@dataclass(frozen=True)
class SceneCase:
    """One scene: a fixture of `fixture_class` (on its first mount host when mounted). A `drops`
    scene gets the spots meant to fall (OVERHANG, TIPPED) and none on the floor around, so that
    falling props land on the floor rather than on props (a prop is no support in VirtualHome)."""

    fixture_class: str
    index: int
    yaw: float
    states: frozenset[str]
    drops: bool = False


@dataclass(frozen=True)
class Spot:
    """A planned prop: its class and start pose (body origin = bottom centre, world, m; yaw rad)."""

    kind: SpotKind
    prop_class: str
    position: tuple[float, float, float]
    yaw: float
    quat: tuple[float, float, float, float] | None = None  # a full orientation (w, x, y, z) instead of the yaw

    @property
    def hover(self) -> bool:
        return self.kind is SpotKind.HELD_ABOVE


def scene_cases(classes: tuple[str, ...], scenes_per_class: int) -> list[SceneCase]:
    """Scenes per class: openable classes alternate CLOSED and OPEN, each scene a new yaw, every
    third scene a `drops` one."""
    cases = []
    for name in classes:
        openable = "CAN_OPEN" in fixture_class(name).properties
        for i in range(scenes_per_class):
            states = frozenset({"OPEN" if i % 2 else "CLOSED"}) if openable else frozenset()
            cases.append(SceneCase(name, i, SCENE_YAWS[i % len(SCENE_YAWS)], states, drops=i % 3 == 2))
    return cases


def draft_case(case: SceneCase) -> tuple[SceneDraft, int, int | None]:
    """(draft, fixture id, host id or None) of a case, the robot parked in a corner."""
    draft = SceneDraft(f"readout_{case.fixture_class}_{case.index}", rooms=[("livingroom", ROOM, ROOM)])
    cls = fixture_class(case.fixture_class)
    host = draft.add_fixture(cls.mount_hosts[0], 0.5 * ROOM, 0.5 * ROOM, case.yaw) if cls.placement == "mounted" else None
    fx = draft.add_fixture(case.fixture_class, 0.5 * ROOM, 0.5 * ROOM, case.yaw, states=set(case.states), mounted_on=host)
    draft.place_robot(0.6, 0.6, math.pi)
    return draft, fx, host


def with_props(spec: SceneSpec, spots: list[Spot]) -> tuple[SceneSpec, list[int]]:
    """The spec with one prop per spot (declared ON the floor: build it with validate=False)."""
    next_id = 1 + max([r.id for r in spec.rooms] + [r.floor_id for r in spec.rooms] + [f.id for f in spec.fixtures] + [spec.robot.id])
    room = spec.rooms[0]
    props = [PropSpec(next_id + k, s.prop_class, room.id, "ON", room.floor_id, "floor", s.position, s.yaw) for k, s in enumerate(spots)]
    return replace(spec, props=props), [p.id for p in props]


def _footprint(cls: PropClass) -> tuple[float, float, float]:
    hx, hy = cls.half_xy
    return hx, hy, cls.height


class Obstacles:
    """Upright boxes (centre (n, 3), half (n, 3), yaw (n,)): the scene's collidable boxes, then
    the props planned so far. Tilted geoms (rocker switches) enter as their world box."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, geom_ids: list[int]):
        centers, halves, yaws = [], [], []
        for g in geom_ids:
            rot = data.geom_xmat[g].reshape(3, 3)
            half = model.geom_size[g].copy()
            if abs(rot[2, 2]) > 0.999:
                yaw = math.atan2(rot[1, 0], rot[0, 0])
            else:
                half, yaw = np.abs(rot) @ half, 0.0
            centers.append(data.geom_xpos[g].copy())
            halves.append(half)
            yaws.append(yaw)
        self.center, self.half, self.yaw = np.array(centers).reshape(-1, 3), np.array(halves).reshape(-1, 3), np.array(yaws)
        self.fixed = len(yaws)  # boxes of the scene; the rest are planned props

    def add(self, center: np.ndarray, half: np.ndarray, yaw: float) -> None:
        self.center = np.vstack([self.center, center])
        self.half = np.vstack([self.half, half])
        self.yaw = np.append(self.yaw, yaw)

    def clear(self, center: np.ndarray, half: np.ndarray, yaw: float, eps: float = 2e-4) -> bool:
        """True when the upright box overlaps none of the obstacles (separating-axis test)."""
        dz = np.abs(self.center[:, 2] - center[2]) >= self.half[:, 2] + half[2] - eps
        a = np.stack([np.cos(self.yaw), np.sin(self.yaw)], axis=1)  # (n, 2) each obstacle's x axis
        b = np.stack([-a[:, 1], a[:, 0]], axis=1)
        u = np.array([math.cos(yaw), math.sin(yaw)])
        v = np.array([-u[1], u[0]])
        d = center[:2] - self.center[:, :2]
        separated = dz
        for axis in (a, b, np.broadcast_to(u, a.shape), np.broadcast_to(v, a.shape)):
            r_obst = np.abs(np.sum(axis * a, 1)) * self.half[:, 0] + np.abs(np.sum(axis * b, 1)) * self.half[:, 1]
            r_prop = np.abs(axis @ u) * half[0] + np.abs(axis @ v) * half[1]
            separated = separated | (np.abs(np.sum(axis * d, 1)) >= r_obst + r_prop - eps)
        return bool(np.all(separated))

    def covered(self, x: float, y: float, z: float) -> bool:
        """True when a scene box lies over the point (x, y) with its bottom at height z or above
        (a box sitting on a top covers it: the toilet's seat on its bowl)."""
        c, h, w = self.center[: self.fixed], self.half[: self.fixed], self.yaw[: self.fixed]
        dx, dy = x - c[:, 0], y - c[:, 1]
        lu, lv = np.cos(w) * dx + np.sin(w) * dy, -np.sin(w) * dx + np.cos(w) * dy
        return bool(np.any((np.abs(lu) <= h[:, 0]) & (np.abs(lv) <= h[:, 1]) & (c[:, 2] - h[:, 2] > z - 1e-3)))


@dataclass(frozen=True)
class Face:
    """The top of an upright box: middle (3,), unit axes in xy (2, 2), half extents (2,)."""

    center: np.ndarray
    axes: np.ndarray
    half: np.ndarray
    underside: float  # height of the box's bottom (m)

    def point(self, u: float, v: float) -> np.ndarray:
        xy = self.center[:2] + u * self.axes[0] + v * self.axes[1]
        return np.array([xy[0], xy[1], self.center[2]])

    @property
    def yaw(self) -> float:
        return math.atan2(self.axes[0][1], self.axes[0][0])


def node_faces(model: mujoco.MjModel, data: mujoco.MjData, geoms: list[int]) -> list[Face]:
    """Tops of the upright boxes among `geoms`."""
    faces = []
    for g in geoms:
        rot = data.geom_xmat[g].reshape(3, 3)
        if model.geom_type[g] != mujoco.mjtGeom.mjGEOM_BOX or abs(rot[2, 2]) < 0.999:
            continue
        h = model.geom_size[g]
        top = data.geom_xpos[g] + rot[:, 2] * np.sign(rot[2, 2]) * h[2]
        faces.append(Face(top, np.array([rot[:2, 0], rot[:2, 1]]), h[:2].copy(), float(top[2] - 2 * h[2])))
    return faces


def prop_pools() -> dict[str, tuple[str, ...]]:
    """Prop classes by use, from the catalog: plates, everything else, flat ones, plate-sized ones."""
    plates = tuple(n for n, c in PROP_CLASSES.items() if "SURFACES" in c.properties)
    others = tuple(n for n in PROP_CLASSES if n not in plates)
    plate_r = min(min(PROP_CLASSES[p].half_xy) for p in plates)
    return {
        "plate": plates,
        "any": others,
        "flat": tuple(n for n in others if PROP_CLASSES[n].height <= 0.04),
        "small": tuple(n for n in others if max(PROP_CLASSES[n].half_xy) <= plate_r - 0.01),
    }


def scene_interiors(scene: CompiledScene, data: mujoco.MjData) -> list[tuple[int, np.ndarray, np.ndarray, np.ndarray]]:
    """(node, world centre (3,), half (3,), rotation (3, 3)) of every interior in the scene."""
    out = []
    for r in scene.index.regions:
        if r.kind == "interior":
            rot = data.xmat[r.body_id].reshape(3, 3)
            out.append((r.node_id, data.xpos[r.body_id] + rot @ r.center, np.asarray(r.half), rot))
    return out
