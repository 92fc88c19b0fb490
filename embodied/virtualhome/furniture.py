"""VirtualHome furniture and appliances as catalog fixtures: class, size, yaw, room and mounting.

Each fixture node whose class the catalog models becomes a `FixtureSpec` sized to its box. Yaw
comes in 90-degree steps: a wall fixture's back goes to the nearest wall its long side (or, for a
class deeper than wide such as a bed, its short side) runs along; a free-standing one lies along
its box's long axis. Floor fixtures whose footprints overlap are resolved in priority order (more
props on it, then larger): the later one is trimmed where the overlap is shallow, else left out.
Appliances stand on the surface their ON edge names.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

from embodied.scene.catalog import FIXTURE_CLASSES, canonical_class, fixture_class
from embodied.scene.regions import fixture_geometry, region_frame, region_names
from embodied.scene.spec import FixtureSpec, Rect, Relation, SceneSpec
from embodied.virtualhome.graph import VHGraph, VHNode
from embodied.virtualhome.left_out import LeftOut, Reason

MAX_FLOOR_GAP = 1.0  # m: a box starting higher hangs on the wall (upper cabinets at 1.6 m, mirror cabinets at 1.4 m); lower, it
# stands on the floor (vanities on legs, sinks set in counters) and is built from the floor up
MAX_DEPTH_RATIO = 1.6  # a wall fixture deeper than this times its class's depth is an L-shaped run (corner counters, sectional
# sofas): it keeps the leg along its back wall, at this depth
SQUARE_RATIO = 1.15  # box sides closer than this ratio: the fixture's orientation is read from the walls alone
MAX_TRIM = 0.3  # fraction of a side that may be trimmed away to clear an overlap
MIN_SIDE = 0.1  # m
MAX_HEIGHT_RATIO = 1.25  # of the class's height: a taller box holds more than the class (a counter's box with its backsplash)
MOUNT_GAP = 0.02  # m between two appliances on one surface
CLEARANCE = 1e-3  # m between a trimmed or split fixture and the one it made way for: clear, not touching
MIN_RUN = 0.3  # m: a piece of a counter run narrower than this is not kept
RUNS = ("kitchencounter", "bathroomcounter")  # counter runs that a sink or dishwasher set into them splits in two
MIN_SCALE = 0.4  # of the class's own width and depth: a template narrower than this has no room for its parts
WALL_YAW = {"ylo": 0.0, "yhi": math.pi, "xlo": -math.pi / 2, "xhi": math.pi / 2}  # the front faces away from that wall


@dataclass(frozen=True)
class Footprint:
    """An axis-aligned footprint (yaw in quarter turns keeps it so)."""

    rect: Rect

    @classmethod
    def of(cls, fx: FixtureSpec) -> Footprint:
        w, d, _ = fx.size or fixture_class(fx.class_name).size
        hx, hy = (0.5 * w, 0.5 * d) if _quarter_even(fx.yaw) else (0.5 * d, 0.5 * w)
        return cls(Rect(fx.x - hx, fx.y - hy, fx.x + hx, fx.y + hy))


def _quarter_even(yaw: float) -> bool:
    return abs(math.remainder(yaw, math.pi)) < 0.1


def parts_fit(fx: FixtureSpec) -> bool:
    """Whether every box of the class's template at the fixture's size has a positive extent (a sink's
    basin is a fixed size, so a very shallow sink has no front rim)."""
    g = fixture_geometry(fx)
    boxes = list(g.boxes) + [b for a in g.articulations for b in a.boxes]
    return all(min(b.half) > 0 for b in boxes)


def fixture_class_of(node: VHNode) -> str | None:
    name = canonical_class(node.class_name)
    return name if name in FIXTURE_CLASSES else None


def _wall_distances(box: tuple[float, float, float, float], room: Rect) -> dict[str, float]:
    xmin, ymin, xmax, ymax = box
    return {"ylo": ymin - room.ymin, "yhi": room.ymax - ymax, "xlo": xmin - room.xmin, "xhi": room.xmax - xmax}


def orient(node: VHNode, class_name: str, room: Rect) -> tuple[float, tuple[float, float, float]]:
    """(yaw, (width, depth, height)) of a floor fixture from its box and the walls of its room."""
    sx, sy, _ = node.size
    height = max(node.top, MIN_SIDE)
    cls = fixture_class(class_name)
    if cls.placement == "center":
        return (0.0, (sx, sy, height)) if sx >= sy else (math.pi / 2, (sy, sx, height))
    walls = _wall_distances(node.xy_bounds(), room)
    long_along_wall = cls.size[0] >= cls.size[1]
    if max(sx, sy) / max(min(sx, sy), 1e-6) >= SQUARE_RATIO:
        x_long = sx >= sy
        along_x = x_long == long_along_wall  # the back wall runs along x: the ylo or yhi wall
        walls = {k: v for k, v in walls.items() if k.startswith("y" if along_x else "x")}
    side = min(walls, key=walls.get)
    return WALL_YAW[side], ((sx, sy, height) if side.startswith("y") else (sy, sx, height))


def back_wall_run(fx: FixtureSpec) -> FixtureSpec:
    """`fx` cut to MAX_DEPTH_RATIO times its class's depth, its back kept where the box's back is."""
    w, d, h = fx.size
    limit = MAX_DEPTH_RATIO * fixture_class(fx.class_name).size[1]
    if d <= limit:
        return fx
    fx_, fy_ = -math.sin(fx.yaw), math.cos(fx.yaw)  # the front direction: the centre moves the other way, towards the back
    shift = 0.5 * (d - limit)
    return replace(fx, x=fx.x - fx_ * shift, y=fx.y - fy_ * shift, size=(w, limit, h))


def floor_fixture(node: VHNode, class_name: str, room_id: int, room: Rect) -> FixtureSpec | LeftOut:
    """The floor-standing fixture for `node`, moved inside its room's free floor."""
    if node.bottom > MAX_FLOOR_GAP and not fixture_class(class_name).wall_mounted:
        return LeftOut(node.id, node.class_name, Reason.WALL_MOUNTED, f"its box starts {node.bottom:.2f} m above the floor")
    yaw, (w, d, h) = orient(node, class_name, room)
    cw, cd, ch = fixture_class(class_name).size
    h = min(h, MAX_HEIGHT_RATIO * ch)
    w, d = max(w, MIN_SCALE * cw, MIN_SIDE), max(d, MIN_SCALE * cd, MIN_SIDE)
    fx = FixtureSpec(node.id, class_name, room_id, node.center[0], node.center[1], yaw, size=(w, d, h), prefab_name=node.prefab_name)
    if fixture_class(class_name).placement == "wall":
        fx = back_wall_run(fx)
    if not parts_fit(fx):  # grown to the class's own size where the box is smaller
        fx = replace(fx, size=(max(fx.size[0], cw), max(fx.size[1], cd), fx.size[2]))
    r = Footprint.of(fx).rect
    if r.width > room.width or r.depth > room.depth:
        return LeftOut(
            node.id,
            node.class_name,
            Reason.TOO_BIG,
            f"{r.width:.2f} x {r.depth:.2f} m in a {room.width:.2f} x {room.depth:.2f} m room",
        )
    dx = max(room.xmin - r.xmin, 0.0) + min(room.xmax - r.xmax, 0.0)
    dy = max(room.ymin - r.ymin, 0.0) + min(room.ymax - r.ymax, 0.0)
    return replace(fx, x=fx.x + dx, y=fx.y + dy)


def _overlap(a: Rect, b: Rect) -> Rect | None:
    r = Rect(max(a.xmin, b.xmin), max(a.ymin, b.ymin), min(a.xmax, b.xmax), min(a.ymax, b.ymax))
    return r if r.width > 1e-4 and r.depth > 1e-4 else None


def _trimmed(fx: FixtureSpec, kept: Rect) -> FixtureSpec | None:
    """`fx` shrunk on the side where it overlaps `kept`, along the shallower axis; None when that
    would take more than MAX_TRIM of its side."""
    mine = Footprint.of(fx).rect
    cut = _overlap(mine, kept)
    assert cut is not None
    options = []
    if cut.width <= MAX_TRIM * mine.width:
        x0, x1 = (mine.xmin, kept.xmin) if kept.center[0] > mine.center[0] else (kept.xmax, mine.xmax)
        options.append((cut.width, Rect(x0, mine.ymin, x1, mine.ymax)))
    if cut.depth <= MAX_TRIM * mine.depth:
        y0, y1 = (mine.ymin, kept.ymin) if kept.center[1] > mine.center[1] else (kept.ymax, mine.ymax)
        options.append((cut.depth, Rect(mine.xmin, y0, mine.xmax, y1)))
    if not options:
        return None
    r = min(options, key=lambda o: o[0])[1]
    w, d = (r.width, r.depth) if _quarter_even(fx.yaw) else (r.depth, r.width)
    w, d = w - CLEARANCE, d - CLEARANCE
    cw, cd, _ = fixture_class(fx.class_name).size
    out = replace(fx, x=r.center[0], y=r.center[1], size=(w, d, fx.size[2]))
    return out if w >= MIN_SCALE * cw and d >= MIN_SCALE * cd and parts_fit(out) else None


def _split_run(run: FixtureSpec, fitting: Rect, new_id: Callable[[], int]) -> list[FixtureSpec] | None:
    """The pieces of counter run `run` either side of `fitting` (a sink or dishwasher set into it),
    the first keeping the run's id; None when the fitting does not cut across the run."""
    mine = Footprint.of(run).rect
    along_x = _quarter_even(run.yaw)
    lo, hi = (mine.xmin, mine.xmax) if along_x else (mine.ymin, mine.ymax)
    a, b = (fitting.xmin, fitting.xmax) if along_x else (fitting.ymin, fitting.ymax)
    spans = [(lo, min(a, hi) - CLEARANCE), (max(b, lo) + CLEARANCE, hi)]
    spans = [(p, q) for p, q in spans if q - p >= MIN_RUN]
    if not spans:
        return None
    pieces = []
    for k, (p, q) in enumerate(spans):
        c = 0.5 * (p + q)
        x, y = (c, run.y) if along_x else (run.x, c)
        pieces.append(replace(run, id=run.id if k == 0 else new_id(), x=x, y=y, size=(q - p, run.size[1], run.size[2])))
    return pieces


def resolve_overlaps(
    fixtures: list[FixtureSpec], priority: dict[int, float], new_id: Callable[[], int]
) -> tuple[list[FixtureSpec], list[LeftOut], dict[int, list[int]]]:
    """Floor fixtures without overlaps, kept in order of `priority` (higher first), what was left
    out, and the pieces each counter run was split into (its id -> the pieces' ids)."""
    kept: list[FixtureSpec] = []
    left: list[LeftOut] = []
    pieces: dict[int, list[int]] = {}
    for fx in sorted(fixtures, key=lambda f: (-priority.get(f.id, 0.0), -Footprint.of(f).rect.width * Footprint.of(f).rect.depth, f.id)):
        for _ in range(4):  # trimming against one may leave an overlap with another
            hit = next((k for k in kept if _overlap(Footprint.of(fx).rect, Footprint.of(k).rect)), None)
            if hit is None:
                kept.append(fx)
                break
            trimmed = _trimmed(fx, Footprint.of(hit).rect)
            if trimmed is not None:
                fx = trimmed
                continue
            split = _split_run(hit, Footprint.of(fx).rect, new_id) if hit.class_name in RUNS and fx.class_name not in RUNS else None
            if split is None:
                left.append(LeftOut(fx.id, fx.class_name, Reason.OVERLAP, f"overlaps the {hit.class_name} ({hit.id})"))
                break
            kept = [k for k in kept if k is not hit] + split
            root = next((r for r, ids in pieces.items() if hit.id in ids), hit.id)
            pieces[root] = sorted({*pieces.get(root, [root]), *(p.id for p in split)})
        else:
            left.append(LeftOut(fx.id, fx.class_name, Reason.OVERLAP, "overlaps several fixtures"))
    return sorted(kept, key=lambda f: f.id), left, pieces


def mount(scene: SceneSpec, node: VHNode, class_name: str, host_ids: list[int]) -> FixtureSpec | LeftOut:
    """An appliance standing on the first host surface (of `host_ids`) with room for it beside the
    appliances already there, as near its box as that allows."""
    floor = {f.id: f for f in scene.fixtures if f.mounted_on is None}
    full = False
    for host_id in host_ids:
        host = floor.get(host_id)
        if host is None:
            continue
        for name, kind in region_names(scene, host_id):
            if kind != "surface":
                continue
            frame = region_frame(scene, host_id, name)
            even = _quarter_even(host.yaw)
            w, d = (node.size[0], node.size[1]) if even else (node.size[1], node.size[0])
            cw, cd, ch = fixture_class(class_name).size  # a box far larger than the class is more than it (a PC tower, not a monitor)
            w, d, h = min(w, MAX_DEPTH_RATIO * cw), min(d, MAX_DEPTH_RATIO * cd), min(max(node.size[2], MIN_SIDE), MAX_HEIGHT_RATIO * ch)
            w, d = min(max(w, MIN_SIDE), 2 * frame.half[0] - 0.01), min(max(d, MIN_SIDE), 2 * frame.half[1] - 0.01)
            u, v = frame.to_local(node.center[0], node.center[1])
            v = min(max(v, -frame.half[1] + 0.5 * d), frame.half[1] - 0.5 * d)
            if fixture_class(class_name).mount_front:  # its switch or opening is used: at the front edge, where the arm reaches
                v = frame.half[1] - 0.5 * d
            others = [Footprint.of(f).rect for f in scene.fixtures if f.mounted_on == host_id and f.surface == name]
            for cu in _along(u, frame.half[0] - 0.5 * w):
                x, y = frame.to_world(cu, v)
                fx = FixtureSpec(node.id, class_name, host.room_id, x, y, host.yaw, size=(w, d, h),
                                 mounted_on=host_id, surface=name, prefab_name=node.prefab_name)  # fmt: skip
                mine = Footprint.of(fx).rect.expanded(MOUNT_GAP)
                if not any(_overlap(mine, o) for o in others):
                    return fx
            full = True
    if full:
        return LeftOut(node.id, node.class_name, Reason.NO_FIT, "no room beside the appliances already on its host")
    return LeftOut(node.id, node.class_name, Reason.NO_HOST, "stands on nothing the scene kept")


def _along(u: float, limit: float, step: float = 0.05) -> list[float]:
    """Positions in [-limit, limit] (m), the one nearest `u` first."""
    n = int(limit / step)
    options = [min(max(u, -limit), limit)] + [k * step for k in range(-n, n + 1)]
    return sorted(options, key=lambda c: abs(c - u))


def host_ids(graph: VHGraph, node: VHNode, scene: SceneSpec) -> list[int]:
    """Where an appliance may stand: what its ON edges name, then a floor fixture it stands under
    (a PC tower under a desk goes on top of it, where the catalog's computer stands)."""
    x, y = node.center[0], node.center[1]
    under = [f.id for f in scene.fixtures if f.mounted_on is None and Footprint.of(f).rect.contains(x, y)]
    return graph.targets(node.id, Relation.ON) + [i for i in under if node.top < _top(scene, i)]


def _top(scene: SceneSpec, fixture_id: int) -> float:
    fx = scene.fixture(fixture_id)
    return (fx.size or fixture_class(fx.class_name).size)[2]
