"""Procedural households, deterministic per seed: the benchmark's embedded default scenes.

`generate_house(seed)` lays out 3 to 6 rooms (`layout.py`), furnishes each from a recipe of
catalog classes without overlaps, keeping a free approach zone in front of every fixture and the
doorways clear, checks that every approach zone is reachable by the robot, mounts appliances on
counters and stands, places props ON surfaces and INSIDE containers (some of them closed), and
draws varied initial states. The result passes `validate_scene`.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field, replace

import numpy as np
from shapely.geometry import Point, Polygon
from shapely.ops import unary_union

from embodied.scene.catalog import PROP_CLASSES, fixture_class
from embodied.scene.geometry import JointKind
from embodied.scene.layout import LayoutConfig, make_layout
from embodied.scene.placement import PlacementConfig, free_spot
from embodied.scene.regions import (
    fixture_footprint,
    fixture_size,
    front_zone,
    open_leaves,
    region_frame,
    region_names,
    room_door_leaf,
)
from embodied.scene.spec import FixtureSpec, PropSpec, Relation, RobotSpec, SceneKind, SceneSpec
from embodied.scene.validate import validate_scene

# (class, min count, max count) per room category; required classes come first.
ROOM_RECIPES: dict[str, list[tuple[str, int, int]]] = {
    "kitchen": [
        ("fridge", 1, 1),
        ("kitchencounter", 1, 1),
        ("sink", 1, 1),
        ("stove", 1, 1),
        ("kitchencabinet", 1, 2),
        ("dishwasher", 0, 1),
        ("kitchentable", 0, 1),
    ],
    "livingroom": [("sofa", 1, 1), ("tvstand", 1, 1), ("coffeetable", 1, 1), ("bookshelf", 0, 1), ("desk", 0, 1)],
    "bedroom": [("bed", 1, 1), ("nightstand", 1, 2), ("bookshelf", 0, 1), ("desk", 0, 1)],
    "bathroom": [("toilet", 1, 1), ("bathroomcounter", 1, 1), ("bathroomcabinet", 1, 1), ("washingmachine", 0, 1)],
}
# Appliances mounted on host fixtures: host class -> [(appliance class, probability)].
MOUNTS: dict[str, list[tuple[str, float]]] = {
    "kitchencounter": [("microwave", 0.8), ("coffeemaker", 0.5), ("toaster", 0.4)],
    "kitchencabinet": [("toaster", 0.2), ("coffeemaker", 0.2)],
    "tvstand": [("tv", 1.0)],
    "nightstand": [("tablelamp", 0.7)],
    "desk": [("computer", 0.6), ("tablelamp", 0.4)],
}
EXTRA_ROOMS = ("bedroom", "bathroom", "bedroom", "livingroom")


@dataclass(frozen=True)
class GeneratorConfig:
    min_rooms: int = 3
    max_rooms: int = 6
    layout: LayoutConfig = field(default_factory=LayoutConfig)
    approach_depth: float = 0.9  # m of free floor kept in front of every fixture
    door_passage: float = 0.7  # m of floor kept beyond the tip of a hinged door swung open, to walk around it
    robot_radius: float = 0.32  # m, footprint radius used for the reachability check
    props_per_room: tuple[int, int] = (3, 6)
    props_in_closed_containers: int = 2
    surface_reach: float = 0.28  # m from the front edge of a wall fixture within which props go (the arm reaches them from above)
    interior_reach: float = 0.3  # m from the opening of a container within which props go
    door_probability: float = 0.5  # doorway carries a hinged door
    door_open_probability: float = 0.8
    container_open_probability: float = 0.3
    leaf_clearance: float = 0.12  # m kept between a fixture door left open and where the robot works at other fixtures
    task_open_fraction: float = 0.9  # of a door's travel: how far the OPEN skill opens it
    pull_standoff: float = 0.5  # m from a door's outer face to the base centre when the robot has pulled it open
    squeeze_radius: float = 0.25  # m: the half-width of the narrowest gap the base passes, edging out of a pocket
    hinge_conflict_area: float = 0.02  # m^2 of neighbours' floor an open door may cover before it is hinged the other way...
    hinge_clear_area: float = 0.01  # ...where, hinged the other way, it covers no more than this
    switch_on_probability: float = 0.3
    dirty_probability: float = 0.3
    attempts: int = 40


def handle_frame(fx: FixtureSpec, leaf) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(handle, out, along) of an open `leaf` of `fx`, world xy: the handle 10 cm in from the
    leaf's tip, the unit normal of its outer face (the one that looks away from the fixture's
    body), and the unit vector from hinge to tip."""
    hinge, tip = (np.array(c) for c in leaf.coords)
    along = (tip - hinge) / max(float(np.linalg.norm(tip - hinge)), 1e-9)
    out = np.array([-along[1], along[0]])
    if float(np.dot(out, np.array([fx.x, fx.y]) - hinge)) > 0:
        out = -out
    return tip - 0.1 * along, out, along


def _parts(free) -> list[Polygon]:
    """The polygons of `free` (one, or the parts of a MultiPolygon)."""
    return list(free.geoms) if free.geom_type == "MultiPolygon" else [free]


def _part_of(parts: list[Polygon], points: list[Point]) -> list[int | None]:
    """For each point, the index of the part (within 2 cm) that holds it, or None."""
    grown = [part.buffer(0.02) for part in parts]
    return [next((i for i, part in enumerate(grown) if part.contains(p)), None) for p in points]


class GenerationError(RuntimeError):
    """The generator could not satisfy its constraints (widen the config ranges)."""


def generate_house(seed: int, config: GeneratorConfig | None = None) -> SceneSpec:
    """A furnished, validated household for `seed` (same seed, same house)."""
    cfg = config or GeneratorConfig()
    rng = np.random.default_rng(seed)
    for _ in range(cfg.attempts):
        try:
            scene = _House(rng, cfg, seed).build()
        except _Retry:
            continue
        validate_scene(scene)
        return scene
    raise GenerationError(f"no valid house for seed {seed} after {cfg.attempts} attempts")


class _Retry(Exception):
    pass


class _House:
    def __init__(self, rng: np.random.Generator, cfg: GeneratorConfig, seed: int):
        self.rng, self.cfg, self.seed = rng, cfg, seed
        self.placement = PlacementConfig(surface_reach=cfg.surface_reach, interior_reach=cfg.interior_reach)
        self._ids = itertools.count(2)  # id 1 is the robot
        self.fixtures: list[FixtureSpec] = []
        self.props: list[PropSpec] = []
        self.footprints: list[Polygon] = []
        self.zones: list[Polygon] = []
        self.work_zones: dict[int, Polygon] = {}  # fixture id -> the floor the robot stands on to use it

    def new_id(self) -> int:
        return next(self._ids)

    def build(self) -> SceneSpec:
        n = int(self.rng.integers(self.cfg.min_rooms, self.cfg.max_rooms + 1))
        cats = ["kitchen", "livingroom", "bedroom", "bathroom"][: min(n, 4)]
        if n == 3 and self.rng.random() < 0.5:
            cats[2] = "bathroom"
        cats += [EXTRA_ROOMS[i] for i in range(n - len(cats))]
        self.layout = make_layout(self.rng, cats, self.new_id, self.cfg.layout)
        for d in self.layout.doorways:
            if self.rng.random() < self.cfg.door_probability:
                d.door_id = self.new_id()
                d.door_states = {"OPEN" if self.rng.random() < self.cfg.door_open_probability else "CLOSED"}
        self.clearances = self.layout.doorway_clearances()
        for room in self.layout.rooms:
            self.furnish(room)
        self.check_reachable()
        self.choose_door_swings()
        self.mount_appliances()
        self.choose_hinge_sides()
        if any(self.door_covers_zone(fx) for fx in self.fixtures):  # the hinge chosen for other neighbours walls one off
            raise _Retry
        if any(self.front_is_crowded(fx) or self.pull_walls_in(fx) or self.leaves_cut_off(fx) for fx in self.fixtures):
            raise _Retry
        self.draw_states()
        self.scene = self._spec(self._placeholder_robot())
        self.place_props()
        return self._spec(self.place_robot())

    def _placeholder_robot(self) -> RobotSpec:
        return RobotSpec(1, self.layout.rooms[0].id, *self.layout.rooms[0].rect.center)

    def _spec(self, robot: RobotSpec) -> SceneSpec:
        return SceneSpec(
            f"house_{self.seed}",
            self.layout.rooms,
            self.layout.walls,
            self.layout.doorways,
            self.fixtures,
            self.props,
            robot,
            seed=self.seed,
            source=SceneKind.PROCEDURAL,
        )

    # ---- furniture -----------------------------------------------------------------------------
    def furnish(self, room) -> None:
        for cls_name, lo, hi in ROOM_RECIPES[room.class_name]:
            for k in range(int(self.rng.integers(lo, hi + 1))):
                if not self.place_fixture(room, cls_name) and k < lo:
                    raise _Retry

    def place_fixture(self, room, cls_name: str) -> bool:
        cls = fixture_class(cls_name)
        w, d, _ = cls.size
        r = room.rect
        room_poly = _rect_poly(r)
        for _ in range(60):
            if cls.placement == "center":
                yaw = float(self.rng.choice([0.0, math.pi / 2]))
                hx, hy = (w / 2, d / 2) if yaw == 0.0 else (d / 2, w / 2)
                m = self.cfg.approach_depth
                if r.width < 2 * (hx + m) or r.depth < 2 * (hy + m):
                    return False
                x = float(self.rng.uniform(r.xmin + hx + m, r.xmax - hx - m))
                y = float(self.rng.uniform(r.ymin + hy + m, r.ymax - hy - m))
            else:
                side = int(self.rng.integers(4))
                yaw = (0.0, math.pi, -math.pi / 2, math.pi / 2)[side]  # front faces +y, -y, +x, -x
                along = r.width if side < 2 else r.depth
                if along < w + 0.1:
                    continue
                s = float(self.rng.uniform(0.05 + w / 2, along - 0.05 - w / 2))
                gap = 0.01 + d / 2
                x, y = [(r.xmin + s, r.ymin + gap), (r.xmin + s, r.ymax - gap), (r.xmin + gap, r.ymin + s), (r.xmax - gap, r.ymin + s)][
                    side
                ]
            fx = FixtureSpec(self.new_id(), cls_name, room.id, x, y, yaw, states=set())
            foot = fixture_footprint(fx)
            zones = [front_zone(fx, self.front_depth(cls))]
            if cls.placement == "center":
                zones = [foot.buffer(self.cfg.approach_depth, join_style=2).difference(foot)]
            work_zone = zones[0] if cls.placement == "center" else front_zone(fx, self.cfg.approach_depth)
            if self._fits(foot, zones, room_poly) and not self.door_conflict(fx, work_zone):
                self.work_zones[fx.id] = work_zone
                self.fixtures.append(fx)
                self.footprints.append(foot)
                self.zones.extend(zones)
                return True
        return False

    def door_conflict(self, fx: FixtureSpec, zone: Polygon) -> bool:
        """Whether a hinged door, of `fx` or of a fixture already placed, opened as far as tasks
        open it, would stand on the floor where the robot works at the other, on whichever edge
        it hangs (`hinge_conflict_area`). Two fixtures at right angles in a corner are the case:
        the one's open door would wall off the other's front."""

        def blocks(f: FixtureSpec, zones: list[Polygon]) -> bool:  # the rule `choose_hinge_sides` applies
            cover = [
                sum(
                    leaf.buffer(self.cfg.leaf_clearance).intersection(z).area
                    for leaf in open_leaves(replace(f, mirrored=m), self.cfg.task_open_fraction)
                    for z in zones
                )  # fmt: skip
                for m in (False, True)
            ]
            return cover[0] > self.cfg.hinge_conflict_area and cover[1] > self.cfg.hinge_clear_area

        if open_leaves(fx) and blocks(fx, list(self.work_zones.values())):
            return True
        return any(o.mounted_on is None and open_leaves(o) and blocks(o, [zone]) for o in self.fixtures)

    def door_covers_zone(self, fx: FixtureSpec) -> bool:
        """Whether a door of floor fixture `fx`, hung as chosen and opened as far as tasks open it,
        covers more than `hinge_conflict_area` of the floor where the robot works at another fixture."""
        if fx.mounted_on is not None:
            return False
        zones = [z for k, z in self.work_zones.items() if k != fx.id]
        leaves = open_leaves(fx, self.cfg.task_open_fraction)
        covered = sum(leaf.buffer(self.cfg.leaf_clearance).intersection(z).area for leaf in leaves for z in zones)
        return covered > self.cfg.hinge_conflict_area

    def front_is_crowded(self, fx: FixtureSpec) -> bool:
        """Whether the robot finds nowhere to stand in front of floor fixture `fx` once its own
        doors are open as far as tasks open them: every point of the line its base centre stands
        on (`stand_point`, slid along the face by up to half the fixture's width) lies within
        `robot_radius` of a leaf, off the free floor, or in a pocket the leaves cut off from the
        rest of the house. A narrow appliance in a corner, its door swung open towards the
        neighbour on the other wall, is the case."""
        leaves = open_leaves(fx, self.cfg.task_open_fraction)
        if fx.mounted_on is not None or not leaves:
            return False
        floor = self._floor_beside(leaves)
        width, _, _ = fixture_size(fx)
        centre, along = self.stand_point(fx), (math.cos(fx.yaw), math.sin(fx.yaw))
        stands = [Point(centre.x + s * along[0], centre.y + s * along[1]) for s in np.linspace(-0.5 * width, 0.5 * width, 9)]
        return not any(floor.contains(p) for p in stands)

    def pull_walls_in(self, fx: FixtureSpec) -> bool:
        """Whether pulling a door of floor fixture `fx` open walls the robot in: where its base
        ends the pull is floor that the open leaves cut off from the rest of the house. It ends
        `pull_standoff` out from the leaf's outer face, by the handle at its tip, and the rule
        asks whether that point is cut off. Where a wall or a neighbour stands closer, the base
        ends squeezed in between or round the leaf's tip (`squeezed_pull_stands`), and the rule
        asks whether every such point is cut off even for a base edging out at `squeeze_radius`.
        A fridge hinged next to a counter, its door pulled open into the gap between them, is the
        first case; a fridge by a wall, its door pulled open along it towards a neighbour that
        closes the way round the tip, the second."""
        leaves = open_leaves(fx, self.cfg.task_open_fraction)
        if fx.mounted_on is not None or not leaves:
            return False
        floor, squeezed = self._floor_beside(leaves), None
        for leaf in leaves:
            handle, out, along = handle_frame(fx, leaf)
            stand = Point(*(handle + self.cfg.pull_standoff * out))
            if self.free.contains(stand):
                if not floor.contains(stand):
                    return True
                continue
            stands = self.squeezed_pull_stands(handle, out, along, leaf)
            if not stands:
                continue
            if squeezed is None:
                r = self.cfg.squeeze_radius
                parts = _parts(self.free_squeezed.difference(unary_union(leaves).buffer(r)))
                squeezed = max(parts, key=lambda part: part.area).buffer(0.02)
            if not any(squeezed.contains(p) for p in stands):
                return True
        return False

    def squeezed_pull_stands(self, handle: np.ndarray, out: np.ndarray, along: np.ndarray, leaf) -> list[Point]:
        """Where a base squeezed to `squeeze_radius` may end a pull whose nominal stand is taken:
        the points within arm's reach of `handle` (`pull_standoff`, and a little less), on the
        side of the leaf's outer face and round its tip, that are clear of the floor's edges and
        the open leaf (`handle_frame` gives `handle`, `out`, `along`)."""
        clear = self.free_squeezed.difference(leaf.buffer(self.cfg.squeeze_radius))
        points = []
        for distance in (self.cfg.pull_standoff, 0.8 * self.cfg.pull_standoff):
            for angle in np.radians(np.linspace(-60.0, 90.0, 11)):  # from the outer normal towards the hinge (-) and past the tip (+)
                p = handle + distance * (math.cos(angle) * out + math.sin(angle) * along)
                points.append(Point(*p))
        return [p for p in points if clear.contains(p)]

    def leaves_cut_off(self, fx: FixtureSpec) -> bool:
        """Whether the doors of floor fixture `fx`, opened as far as tasks open them, cut the floor
        where the robot works at another fixture off the floor where it works at a third, with the
        room doors hung as chosen (`free_with_doors`). A dishwasher by a doorway, its door swung
        open towards the room door's leaf, walls the doorway in: nothing beyond is reachable."""
        leaves = open_leaves(fx, self.cfg.task_open_fraction)
        if fx.mounted_on is not None or not leaves:
            return False
        stands = [self.stand_point(o) for o in self.fixtures if o.id != fx.id and o.mounted_on is None]
        before = _part_of(_parts(self.free_with_doors), stands)
        parts_after = _parts(self.free_with_doors.difference(unary_union(leaves).buffer(self.cfg.robot_radius)))
        after = _part_of(parts_after, stands)
        for home in set(before) - {None}:  # stands joined before must still be joined, and on the floor
            now = [a for b, a in zip(before, after, strict=True) if b == home]
            if len(now) > 1 and (None in now or len(set(now)) > 1):
                return True
        # Its own front too: the robot reaches in there with the doors open. A stand too near its
        # own leaf for this floor is not judged (the base docks closer than `robot_radius`).
        (own,) = _part_of(parts_after, [self.stand_point(fx)])
        joined = {a for b, a in zip(before, after, strict=True) if b is not None and a is not None}
        return own is not None and bool(joined) and own not in joined

    def _floor_beside(self, leaves) -> Polygon:
        """The free floor of the house (`self.free`) less what open `leaves` stand on or cut off."""
        free = self.free.difference(unary_union(leaves).buffer(self.cfg.robot_radius))
        return max(_parts(free), key=lambda part: part.area).buffer(0.02)

    def front_depth(self, cls) -> float:
        """Free floor in front of a fixture: the approach depth, or more for a hinged door that
        swings out into the room (its length plus a passage around its tip)."""
        doors = [a for a in cls.geometry().articulations if a.joint == JointKind.HINGE]
        if not doors:
            return self.cfg.approach_depth
        return max(self.cfg.approach_depth, cls.size[0] + self.cfg.door_passage)

    def _fits(self, foot: Polygon, zones: list[Polygon], room_poly: Polygon) -> bool:
        inside = room_poly.buffer(1e-6)
        if not inside.contains(foot) or not all(inside.contains(z) for z in zones):
            return False
        padded = foot.buffer(0.03)
        for other in self.footprints:
            if padded.intersects(other):
                return False
        for z in self.zones:
            if foot.intersection(z).area > 1e-6:
                return False
        for z in zones:
            if any(z.intersection(o).area > 1e-6 for o in self.footprints):
                return False
        return not any(foot.intersects(c) for c in self.clearances)

    def check_reachable(self) -> None:
        """Every approach zone must be reachable from every other through the doorways."""
        r = self.cfg.robot_radius
        floor = unary_union([_rect_poly(room.rect) for room in self.layout.rooms] + self.layout.passages())
        furniture = unary_union(self.footprints)
        free = floor.buffer(-r).difference(furniture.buffer(r))
        parts = _parts(free)
        homes = set(_part_of(parts, [self.stand_point(fx) for fx in self.fixtures]))
        if None in homes or len(homes) != 1:
            raise _Retry
        self.free = parts[homes.pop()]
        s = self.cfg.squeeze_radius  # the same floor, for a base squeezing through
        self.free_squeezed = floor.buffer(-s).difference(furniture.buffer(s))

    def choose_hinge_sides(self) -> None:
        """Hinge each fixture door on the edge from which, opened as far as tasks open it, it stands
        clear of the neighbours. A door on the floor keeps off the floor where the robot works at
        other fixtures, their footprints and the doorways; an appliance's door on a counter keeps
        off the walls and the other things standing there. A door is hinged the other way only where
        that clears it (`hinge_conflict_area`, `hinge_clear_area`)."""
        floor = [fx for fx in self.fixtures if fx.mounted_on is None]
        feet = {fx.id: fixture_footprint(fx) for fx in self.fixtures}
        rooms = {room.id: _rect_poly(room.rect) for room in self.layout.rooms}
        for fx in self.fixtures:
            if not open_leaves(fx):
                continue
            if fx.mounted_on is None:
                others = [z for k, z in self.work_zones.items() if k != fx.id] + list(self.clearances)
                others += [feet[o.id] for o in floor if o.id != fx.id]
            else:
                room = rooms[fx.room_id]
                others = [room.buffer(2.0).difference(room)] + [feet[o.id] for o in self.fixtures if o.id not in (fx.id, fx.mounted_on)]

            def overlap(mirrored: bool, fx=fx, others=others) -> float:
                leaves = open_leaves(replace(fx, mirrored=mirrored), self.cfg.task_open_fraction)
                return sum(leaf.buffer(self.cfg.leaf_clearance).intersection(o).area for leaf in leaves for o in others)

            # Only a clear win: where both sides stand in the way, the class's side is kept (the
            # robot may already work around it, and mirrored it would block another neighbour).
            as_drawn, mirrored = overlap(False), overlap(True)
            fx.mirrored = as_drawn > self.cfg.hinge_conflict_area and mirrored <= self.cfg.hinge_clear_area

    def choose_door_swings(self) -> None:
        """Hang each room door so that, open, its leaf keeps out of the way: of all four ways (into
        either room, hinged on either edge) take the first that leaves every approach zone reachable
        and overlaps the least floor where the robot works at fixtures, furniture and the leaves
        already hung. The draw order is the builder's default first, so ties keep it."""
        r, pad = self.cfg.robot_radius, self.cfg.leaf_clearance
        stands = [self.stand_point(fx) for fx in self.fixtures]
        centers = {room.id: room.rect.center for room in self.layout.rooms}
        taken: list[Polygon] = []  # leaves already hung, buffered by `leaf_clearance`
        free = self.free
        for d in self.layout.doorways:
            if d.door_id is None:
                continue
            best = None
            for into in d.rooms:
                for side in ("right", "left"):
                    d.opens_into, d.hinge_side = into, side
                    leaf = room_door_leaf(d, centers[into])
                    swept = leaf.buffer(pad)
                    left = free.difference(leaf.buffer(r))
                    parts = sorted(_parts(left), key=lambda p: -p.area)
                    split = sum(1 for p in stands if not parts[0].buffer(0.02).contains(p))  # stands cut off
                    overlap = sum(swept.intersection(z).area for z in self.work_zones.values())
                    overlap += sum(swept.intersection(z).area for z in [*self.footprints, *taken])
                    cost = (split, round(overlap, 4))
                    if best is None or cost < best[0]:
                        best = (cost, into, side, leaf)
            _, d.opens_into, d.hinge_side, leaf = best
            taken.append(leaf.buffer(pad))
            free = free.difference(leaf.buffer(r))
        self.free_with_doors = free  # the free floor with every room door open as hung

    def stand_point(self, fx: FixtureSpec) -> Point:
        """Where the robot's base centre stands to use a fixture: in front, clear of its face."""
        _, d, _ = fixture_size(fx)
        off = d / 2 + self.cfg.robot_radius + 0.08
        return Point(fx.x - math.sin(fx.yaw) * off, fx.y + math.cos(fx.yaw) * off)

    def mount_appliances(self) -> None:
        for host in list(self.fixtures):
            taken: list[tuple[float, float]] = []
            for app, p in MOUNTS.get(host.class_name, []):
                if self.rng.random() >= p:
                    continue
                frame = region_frame(self._spec(self._placeholder_robot()), host.id, "top")
                w, d, _ = fixture_class(app).size
                if 2 * frame.half[0] < w + 0.04 or 2 * frame.half[1] < d + 0.02:
                    continue
                for _ in range(20):
                    u = float(self.rng.uniform(-frame.half[0] + w / 2 + 0.02, frame.half[0] - w / 2 - 0.02))
                    if all(u + w / 2 + 0.1 < a or u - w / 2 - 0.1 > b for a, b in taken):
                        break
                else:
                    continue
                if fixture_class(app).mount_front:  # where the arm reaches its switch and interior
                    v = frame.half[1] - d / 2 - 0.04
                else:  # a TV or a lamp stands at the back, leaving the front of the surface free
                    v = -frame.half[1] + d / 2 + 0.01
                x, y = frame.to_world(u, v)
                self.fixtures.append(FixtureSpec(self.new_id(), app, host.room_id, x, y, host.yaw, mounted_on=host.id, states=set()))
                taken.append((u - w / 2, u + w / 2))

    def draw_states(self) -> None:
        for fx in self.fixtures:
            cls = fixture_class(fx.class_name)
            if "CAN_OPEN" in cls.properties:
                is_open = self.rng.random() < self.cfg.container_open_probability
                fx.states.add("OPEN" if is_open and not self.leaf_in_the_way(fx) else "CLOSED")
            if "HAS_SWITCH" in cls.properties:
                fx.states.add("ON" if self.rng.random() < self.cfg.switch_on_probability else "OFF")

    def leaf_in_the_way(self, fx: FixtureSpec) -> bool:
        """Whether a door of `fx`, left open, would stand where the robot works at another fixture
        or in a doorway's passage (such doors start closed; a task may still open them)."""
        leaves = [leaf.buffer(self.cfg.leaf_clearance) for leaf in open_leaves(fx)] if fx.mounted_on is None else []
        if not leaves:
            return False
        keep_clear = [zone for node, zone in self.work_zones.items() if node != fx.id] + list(self.clearances)
        return any(leaf.intersection(zone).area > 1e-6 for leaf in leaves for zone in keep_clear)

    # ---- props ---------------------------------------------------------------------------------
    def place_props(self) -> None:
        closed = [f for f in self.fixtures if "CLOSED" in f.states and any(k == "interior" for _, k in region_names(self.scene, f.id))]
        self.rng.shuffle(closed)
        for fx in closed[: self.cfg.props_in_closed_containers]:
            self.place_prop_in(fx, kinds=("interior",))
        for room in self.layout.rooms:
            hosts = [f for f in self.fixtures if f.room_id == room.id and region_names(self.scene, f.id)]
            for _ in range(int(self.rng.integers(*self.cfg.props_per_room, endpoint=True))):
                if hosts:
                    self.place_prop_in(hosts[int(self.rng.integers(len(hosts)))], kinds=("surface", "interior"))

    def place_prop_in(self, host: FixtureSpec, kinds: tuple[str, ...]) -> bool:
        classes = [p for p in PROP_CLASSES.values() if host.class_name in p.hosts]
        regions = [n for n, k in region_names(self.scene, host.id) if k in kinds]
        if not classes or not regions:
            return False
        for _ in range(15):
            cls = classes[int(self.rng.integers(len(classes)))]
            frame = region_frame(self.scene, host.id, regions[int(self.rng.integers(len(regions)))])
            spot = free_spot(self.scene, frame, cls, self.rng, self.placement)
            if spot is None:
                continue
            x, y, yaw = spot
            states = set()
            if cls.dirtiable:
                states.add("DIRTY" if self.rng.random() < self.cfg.dirty_probability else "CLEAN")
            relation = Relation.ON if frame.kind == "surface" else Relation.INSIDE
            self.props.append(
                PropSpec(self.new_id(), cls.name, host.room_id, relation, host.id, frame.name, (x, y, frame.support_z), yaw, states)
            )
            return True
        return False

    def place_robot(self) -> RobotSpec:
        room = next(r for r in self.layout.rooms if r.class_name == "livingroom")
        region = self.free.intersection(_rect_poly(room.rect)).buffer(-0.15)
        if region.is_empty:
            raise _Retry
        # Keep clear of where room doors swing (a leaf reaches ~1.1 door widths from the doorway's centre).
        swings = [Point(*d.center).buffer(1.15 * d.width + self.cfg.robot_radius) for d in self.layout.doorways if d.door_id is not None]
        clear = region.difference(unary_union(swings)) if swings else region
        region = clear if not clear.is_empty else region
        minx, miny, maxx, maxy = region.bounds
        for _ in range(200):
            p = Point(self.rng.uniform(minx, maxx), self.rng.uniform(miny, maxy))
            if region.contains(p):
                return RobotSpec(1, room.id, float(p.x), float(p.y), float(self.rng.uniform(-math.pi, math.pi)))
        raise _Retry


def _rect_poly(r) -> Polygon:
    return Polygon([(r.xmin, r.ymin), (r.xmax, r.ymin), (r.xmax, r.ymax), (r.xmin, r.ymax)])


__all__ = ["GeneratorConfig", "GenerationError", "generate_house", "ROOM_RECIPES", "MOUNTS"]
