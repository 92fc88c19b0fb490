"""Parametric fixture templates: (width, depth, height) + parameters -> `FixtureGeometry`.

Each template is a pure function registered in `TEMPLATES`; the catalog names one template and its
parameters per fixture class. Frames and units are described in `geometry.py`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from enum import StrEnum
from typing import Any

from embodied.scene.geometry import (
    HANDLE_RGBA,
    RGBA,
    Articulation,
    Box,
    Cylinder,
    FixtureGeometry,
    Interior,
    JointKind,
    Rocker,
    Surface,
    Vec3,
)

WALL = 0.02  # carcass panel thickness (m)
GAP = 0.003  # clearance between moving parts and the carcass (m)
HANDLE_STANDOFF = 0.045  # distance from a door face to the handle bar axis (m)
DARK = (0.2, 0.2, 0.22, 1.0)


def _handle_bar(center: Vec3, vertical: bool, length: float) -> tuple[Box, tuple[Box, ...]]:
    """A handle bar with two standoffs back to the face at y = center.y - HANDLE_STANDOFF."""
    cx, cy, cz = center
    r = 0.011
    half_len = 0.5 * length
    bar = Box(
        "handle",
        center,
        (r, r, half_len) if vertical else (half_len, r, r),
        HANDLE_RGBA,
    )
    standoff_half = (0.5 * HANDLE_STANDOFF - r) / 1.0
    sy = cy - HANDLE_STANDOFF + standoff_half
    ends = (-1.0, 1.0)
    offset = half_len - 0.015
    standoffs = tuple(
        Box(
            f"handle_mount{i}",
            (cx, sy, cz + s * offset) if vertical else (cx + s * offset, sy, cz),
            (0.007, standoff_half, 0.007),
            HANDLE_RGBA,
        )
        for i, s in enumerate(ends)
    )
    return bar, standoffs


def table(size: Vec3, params: dict[str, Any]) -> FixtureGeometry:
    """A slab on four legs; one surface 'top'."""
    w, d, h = size
    t = params.get("top_thickness", 0.04)
    leg = params.get("leg", 0.025)
    boxes = [Box("top", (0.0, 0.0, h - 0.5 * t), (0.5 * w, 0.5 * d, 0.5 * t))]
    lz = 0.5 * (h - t)
    for i, (sx, sy) in enumerate(((-1, -1), (1, -1), (-1, 1), (1, 1))):
        boxes.append(
            Box(
                f"leg{i}",
                (sx * (0.5 * w - 2 * leg), sy * (0.5 * d - 2 * leg), lz),
                (leg, leg, lz),
                params.get("leg_rgba"),
            )
        )
    surface = Surface("top", (0.0, 0.0, h), (0.5 * w - 0.02, 0.5 * d - 0.02))
    return FixtureGeometry(size, tuple(boxes), surfaces=(surface,))


class Closure(StrEnum):
    """What closes a cabinet's front."""

    DOOR = "door"  # hinged on the left edge of the opening, swinging outwards
    DRAWER = "drawer"  # one drawer at the top of the front, a closed base below it
    OPEN = "none"  # open shelves


class ControlStrip(StrEnum):
    """Where a cabinet's control strip (with a rocker switch) sits."""

    TOP = "top"  # across the front, below the top slab (a stove, a microwave)
    RIGHT = "right"  # a column at the right of the front (a washing machine)


@dataclasses.dataclass(frozen=True)
class CabinetParams:
    """The shape of a `cabinet`: its front, shelf levels, control strip and door or drawer (lengths in m)."""

    closure: Closure = Closure.DOOR
    levels: int = 1  # interior shelf levels
    plinth: float = 0.06
    top_surface: bool = True  # the top is a support surface
    control: ControlStrip | None = None
    strip: float = 0.1  # height of a TOP control strip
    strip_width: float | None = None  # width of a RIGHT control strip (None: 0.3 of the cabinet's width)
    drawer_height: float = 0.18
    drawer_travel: float = 0.9  # of the drawer's depth
    handle_z: float = 1.05  # the door handle's height cap
    handle_inset: float = 0.05  # the door handle's distance from the free edge
    door_range: float = 1.6  # rad
    top_rgba: RGBA | None = None
    burners: bool = False  # four burner rings on the top


def cabinet(size: Vec3, params: CabinetParams) -> FixtureGeometry:
    """A carcass with an open front, shelf levels and an optional door, drawer and rocker switch."""
    p = params
    w, d, h = size
    closure, levels, plinth, control, strip = p.closure, p.levels, p.plinth, p.control, p.strip
    t = WALL

    # Open region of the front: x in [x0, x1], z in [z0, z1].
    x0, x1 = -0.5 * w, 0.5 * w
    z0, z1 = plinth + t, h - t
    if control is ControlStrip.TOP:
        z1 = h - strip
    if control is ControlStrip.RIGHT:
        x1 = 0.5 * w - (p.strip_width if p.strip_width is not None else 0.3 * w)

    boxes: list[Box] = [
        Box("bottom", (0.0, 0.0, plinth + 0.5 * t), (0.5 * w, 0.5 * d, 0.5 * t)),
        Box("top", (0.0, 0.0, h - 0.5 * t), (0.5 * w, 0.5 * d, 0.5 * t), p.top_rgba),
        Box("side_left", (-0.5 * w + 0.5 * t, 0.0, 0.5 * (plinth + h)), (0.5 * t, 0.5 * d, 0.5 * (h - plinth))),
        Box("side_right", (0.5 * w - 0.5 * t, 0.0, 0.5 * (plinth + h)), (0.5 * t, 0.5 * d, 0.5 * (h - plinth))),
        Box("back", (0.0, -0.5 * d + 0.5 * t, 0.5 * (plinth + h)), (0.5 * w - t, 0.5 * t, 0.5 * (h - plinth))),
    ]
    if plinth > 0:
        boxes.append(Box("plinth", (0.0, -0.02, 0.5 * plinth), (0.5 * w - 0.02, 0.5 * d - 0.02, 0.5 * plinth), DARK))

    rocker = None
    if control is ControlStrip.TOP:
        boxes.append(
            Box("control_strip", (0.0, 0.5 * d - 0.5 * t, 0.5 * (z1 + t + h - t)), (0.5 * w - t, 0.5 * t, 0.5 * (h - z1 - 2 * t)), DARK)
        )
        boxes.append(Box("strip_floor", (0.0, 0.0, z1 + 0.5 * t), (0.5 * w - t, 0.5 * d - t, 0.5 * t)))
        rocker = Rocker((0.2 * w, 0.5 * d + 0.012, 0.5 * (z1 + h - t)))  # mid-strip, below the top slab
    elif control is ControlStrip.RIGHT:
        xs = 0.5 * (x1 + 0.5 * w)
        boxes.append(Box("divider", (x1 + 0.5 * t, 0.0, 0.5 * (z0 + z1)), (0.5 * t, 0.5 * d - t, 0.5 * (z1 - z0))))
        boxes.append(
            Box("control_strip", (xs, 0.5 * d - 0.5 * t, 0.5 * (z0 + z1)), (0.5 * (0.5 * w - x1) - t, 0.5 * t, 0.5 * (z1 - z0)), DARK)
        )
        rocker = Rocker((xs, 0.5 * d + 0.012, 0.5 * (z0 + z1)))

    inner_x0 = x0 + t + GAP
    inner_x1 = (x1 - GAP) if control is ControlStrip.RIGHT else (x1 - t - GAP)
    inner_y0 = -0.5 * d + t + GAP
    inner_y1 = 0.5 * d - GAP

    interiors: list[Interior] = []
    articulations: list[Articulation] = []

    if closure is Closure.DRAWER:
        dz = p.drawer_height
        za = z1 - dz  # divider between the drawer section and the closed base below it
        boxes.append(Box("divider", (0.0, 0.0, za - 0.5 * t), (0.5 * w - t, 0.5 * d - t, 0.5 * t)))
        boxes.append(Box("front_panel", (0.0, 0.5 * d - 0.5 * t, 0.5 * (z0 + za - t)), (0.5 * w - t, 0.5 * t, 0.5 * (za - t - z0))))
        articulations.append(_drawer(w, d, za, z1, p.drawer_travel))
    else:
        span = (z1 - z0) / levels
        for k in range(levels):
            floor = z0 + k * span
            if k > 0:
                boxes.append(
                    Box(
                        f"shelf{k}",
                        (0.5 * (inner_x0 + inner_x1), 0.5 * (inner_y0 - GAP + inner_y1), floor - 0.5 * t),
                        (0.5 * (inner_x1 - inner_x0) + GAP, 0.5 * (inner_y1 - inner_y0 + GAP), 0.5 * t),
                    )
                )
            ceiling = z0 + (k + 1) * span - (t if k < levels - 1 else 0.0)
            interiors.append(
                Interior(
                    f"interior{k}" if levels > 1 else "interior",
                    (0.5 * (inner_x0 + inner_x1), 0.5 * (inner_y0 + inner_y1), 0.5 * (floor + ceiling)),
                    (0.5 * (inner_x1 - inner_x0), 0.5 * (inner_y1 - inner_y0), 0.5 * (ceiling - floor)),
                )
            )
        if closure is Closure.DOOR:
            door_top = z1 if control is ControlStrip.TOP else h
            articulations.append(_door(x0, x1, plinth, door_top, d, p.handle_z, p.handle_inset, p.door_range))

    surfaces: tuple[Surface, ...] = ()
    if p.top_surface:
        surfaces = (Surface("top", (0.0, 0.0, h), (0.5 * w - 0.02, 0.5 * d - 0.02)),)
    decorations = (
        tuple(
            Cylinder(f"burner{i}", (sx * 0.18 * w, sy * 0.2 * d, h + 0.002), 0.075, 0.002, DARK)
            for i, (sx, sy) in enumerate(((-1, -1), (1, -1), (-1, 1), (1, 1)))
        )
        if p.burners
        else ()
    )
    return FixtureGeometry(size, tuple(boxes), surfaces, tuple(interiors), tuple(articulations), rocker, decorations)


def _door(x0: float, x1: float, zb: float, zt: float, d: float, handle_z: float, handle_inset: float, door_range: float) -> Articulation:
    """A door panel hinged on the left edge of the opening; it swings outwards (towards +y) through
    `door_range` (rad); its handle `handle_inset` (m) from the free edge, at most `handle_z` (m) high."""
    dw = x1 - x0
    zc = 0.5 * (zb + zt)
    panel = Box("panel", (0.5 * dw, 0.0, zc), (0.5 * dw - GAP, 0.01, 0.5 * (zt - zb) - GAP))
    handle_z = min(zc, handle_z) if (zt - zb) > 0.5 else zc
    handle_len = min(0.22, 0.6 * (zt - zb))
    bar, mounts = _handle_bar((dw - handle_inset, HANDLE_STANDOFF, handle_z), True, handle_len)
    return Articulation(
        name="door",
        joint=JointKind.HINGE,
        anchor=(x0, 0.5 * d + 0.012, 0.0),
        axis=(0.0, 0.0, 1.0),
        range=(0.0, door_range),
        boxes=(panel, *mounts),
        handle=bar,
        handle_orientation="vertical",
    )


def _drawer(w: float, d: float, za: float, z1: float, travel: float) -> Articulation:
    """A drawer in the section za..z1 of the carcass front; it slides out along +y, `travel` of its depth."""
    t = WALL
    ix = 0.5 * w - t - 2 * GAP  # drawer box outer half width
    y_back = -0.5 * d + t + 0.01
    y_front = 0.5 * d
    zb, zt = za + GAP, z1 - GAP
    depth = y_front - y_back
    yc = 0.5 * (y_back + y_front)
    front = Box("front", (0.0, y_front + 0.01, 0.5 * (zb + zt)), (0.5 * w - GAP, 0.01, 0.5 * (zt - zb)))
    boxes = (
        front,
        Box("drawer_bottom", (0.0, yc, zb + 0.006), (ix, 0.5 * depth, 0.006)),
        Box("drawer_left", (-ix + 0.006, yc, 0.5 * (zb + zt) - 0.01), (0.006, 0.5 * depth, 0.5 * (zt - zb) - 0.01)),
        Box("drawer_right", (ix - 0.006, yc, 0.5 * (zb + zt) - 0.01), (0.006, 0.5 * depth, 0.5 * (zt - zb) - 0.01)),
        Box("drawer_back", (0.0, y_back + 0.006, 0.5 * (zb + zt) - 0.01), (ix - 0.012, 0.006, 0.5 * (zt - zb) - 0.01)),
    )
    interior = Interior(
        "drawer",
        (0.0, yc + 0.003, 0.5 * (zb + 0.012 + zt - 0.02)),
        (ix - 0.014, 0.5 * depth - 0.015, 0.5 * (zt - 0.02 - zb - 0.012)),
    )
    bar, mounts = _handle_bar((0.0, y_front + 0.02 + HANDLE_STANDOFF, 0.5 * (zb + zt)), False, min(0.2, 0.6 * w))
    return Articulation(
        name="drawer",
        joint=JointKind.SLIDE,
        anchor=(0.0, 0.0, 0.0),
        axis=(0.0, 1.0, 0.0),
        range=(0.0, travel * depth),
        boxes=(*boxes, *(Box(m.name, (m.center[0], m.center[1] + 0.02, m.center[2]), m.half, m.rgba) for m in mounts)),
        handle=Box(bar.name, bar.center, bar.half, bar.rgba),
        handle_orientation="horizontal",
        interiors=(interior,),
    )


def sink(size: Vec3, params: dict[str, Any]) -> FixtureGeometry:
    """A counter with a rectangular basin; interior 'basin'."""
    w, d, h = size
    bw, bd, bh = params.get("basin", (0.42, 0.34, 0.16))
    t = 0.03
    floor = h - bh
    by = 0.02  # basin centre offset towards the front
    boxes = [
        Box("base", (0.0, 0.0, 0.5 * (floor - t)), (0.5 * w, 0.5 * d, 0.5 * (floor - t))),
        Box("basin_floor", (0.0, by, floor - 0.5 * t), (0.5 * bw, 0.5 * bd, 0.5 * t), (0.75, 0.77, 0.8, 1.0)),
        Box("rim_left", (-0.25 * (w + bw), 0.0, floor + 0.5 * (bh - t)), (0.25 * (w - bw), 0.5 * d, 0.5 * (bh + t))),
        Box("rim_right", (0.25 * (w + bw), 0.0, floor + 0.5 * (bh - t)), (0.25 * (w - bw), 0.5 * d, 0.5 * (bh + t))),
        Box(
            "rim_front",
            (0.0, 0.5 * (by + 0.5 * bd + 0.5 * d), floor + 0.5 * (bh - t)),
            (0.5 * bw, 0.5 * (0.5 * d - by - 0.5 * bd), 0.5 * (bh + t)),
        ),
        Box(
            "rim_back",
            (0.0, 0.5 * (by - 0.5 * bd - 0.5 * d), floor + 0.5 * (bh - t)),
            (0.5 * bw, 0.5 * (0.5 * d + by - 0.5 * bd), 0.5 * (bh + t)),
        ),
        Box("faucet", (0.0, -0.5 * d + 0.06, h + 0.12), (0.015, 0.015, 0.12), (0.7, 0.72, 0.75, 1.0)),
        Box("spout", (0.0, -0.5 * d + 0.12, h + 0.23), (0.012, 0.06, 0.012), (0.7, 0.72, 0.75, 1.0)),
    ]
    interior = Interior("basin", (0.0, by, floor + 0.5 * bh), (0.5 * bw - 0.01, 0.5 * bd - 0.01, 0.5 * bh))
    return FixtureGeometry(size, tuple(boxes), interiors=(interior,))


def block(size: Vec3, params: dict[str, Any]) -> FixtureGeometry:
    """Solid furniture made of named boxes given as fractions of the size.

    `params['boxes']`: list of (name, center_frac, half_frac[, rgba]) where fractions multiply
    (w, d, h). `params['surface']`: (name, box name) whose top face becomes a support surface.
    """
    w, d, h = size
    boxes = []
    for spec in params["boxes"]:
        name, c, hf = spec[0], spec[1], spec[2]
        rgba = spec[3] if len(spec) > 3 else None
        boxes.append(Box(name, (c[0] * w, c[1] * d, c[2] * h), (hf[0] * w, hf[1] * d, hf[2] * h), rgba))
    surfaces = []
    if "surface" in params:
        sname, bname = params["surface"]
        b = next(b for b in boxes if b.name == bname)
        surfaces.append(Surface(sname, (b.center[0], b.center[1], b.center[2] + b.half[2]), (b.half[0] - 0.03, b.half[1] - 0.03)))
    rocker = None
    if "rocker" in params:  # on the front face of the frontmost box behind that spot
        fx, fz = params["rocker"]
        x, z = fx * w, fz * h
        behind = [b for b in boxes if abs(x - b.center[0]) <= b.half[0] and abs(z - b.center[2]) <= b.half[2]]
        front = max((b.center[1] + b.half[1] for b in behind), default=0.5 * d)
        rocker = Rocker((x, front + 0.012, z))
    return FixtureGeometry(size, tuple(boxes), tuple(surfaces), rocker=rocker)


def door_leaf(size: Vec3, params: dict[str, Any]) -> FixtureGeometry:
    """A room door: an empty carcass with one hinged leaf (used by doorways, not by the catalog)."""
    w, d, h = size
    leaf = _door(-0.5 * w, 0.5 * w, 0.01, h, 0.0, handle_z=1.0, handle_inset=0.16, door_range=params.get("door_range", 1.6))
    # A second handle on the far face, so the door can be worked from either room.
    hc = leaf.handle.center
    back, mounts = _handle_bar((hc[0], -HANDLE_STANDOFF, hc[2]), True, 2 * leaf.handle.half[2])
    mounts = tuple(Box(f"back_{m.name}", (m.center[0], -m.center[1], m.center[2]), m.half, m.rgba) for m in mounts)
    swing = params.get("door_range", 1.6)
    leaf = dataclasses.replace(
        leaf,
        boxes=(*leaf.boxes, *mounts),
        back_handle=Box("handle_back", back.center, back.half, back.rgba),
        range=(-swing, swing),
        double_acting=True,
    )
    return FixtureGeometry(size, (), articulations=(leaf,))


Template = Callable[[Vec3, Any], FixtureGeometry]  # (size, the class's params: a dict; a cabinet's, CabinetParams)
TEMPLATES: dict[str, Template] = {
    "table": table,
    "cabinet": cabinet,
    "sink": sink,
    "block": block,
    "door": door_leaf,
}
