"""Geometry records that fixture templates produce and the MuJoCo builder consumes.

All coordinates are in the fixture's local frame: metres, origin on the floor (or on the host
surface, for a mounted appliance) under the centre of the footprint, +x along the width, +y out of
the front face, +z up. Parts of an articulation are given in the part's own frame, whose origin is
the joint anchor.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from enum import StrEnum
from typing import Literal

Vec3 = tuple[float, float, float]
RGBA = tuple[float, float, float, float]

HANDLE_RGBA: RGBA = (0.18, 0.18, 0.2, 1.0)


@dataclass(frozen=True)
class Box:
    """A box geom: centre and half sizes (m). `rgba=None` takes the fixture class colour."""

    name: str
    center: Vec3
    half: Vec3
    rgba: RGBA | None = None
    collide: bool = True


@dataclass(frozen=True)
class Cylinder:
    """A visual-only cylinder (burners, lamp shades): centre, radius and half height (m)."""

    name: str
    center: Vec3
    radius: float
    half_height: float
    rgba: RGBA | None = None


@dataclass(frozen=True)
class Surface:
    """A horizontal support rectangle: `center[2]` is the plane height, `half` its xy half extents."""

    name: str
    center: Vec3
    half: tuple[float, float]


@dataclass(frozen=True)
class Interior:
    """A container volume (box). Its floor, where props rest, is at `center[2] - half[2]`."""

    name: str
    center: Vec3
    half: Vec3

    @property
    def floor_z(self) -> float:
        return self.center[2] - self.half[2]


class JointKind(StrEnum):
    """How an articulated part moves."""

    HINGE = "hinge"  # a door, about an axis through `anchor`
    SLIDE = "slide"  # a drawer, along `axis`


@dataclass(frozen=True)
class Articulation:
    """A hinged door or sliding drawer with a graspable handle. Closed at `range[0]`."""

    name: str
    joint: JointKind
    anchor: Vec3
    axis: Vec3
    range: tuple[float, float]
    boxes: tuple[Box, ...]
    handle: Box
    handle_orientation: Literal["vertical", "horizontal"]
    interiors: tuple[Interior, ...] = ()
    back_handle: Box | None = None  # a handle on the far face (room doors)
    double_acting: bool = False  # swings both ways; closed at 0, open at either end of `range`

    @property
    def closed(self) -> float:
        return 0.0 if self.double_acting else self.range[0]

    @property
    def open(self) -> float:
        return self.range[1]


@dataclass(frozen=True)
class Rocker:
    """A two-position rocker switch on a vertical face. Rotation > 0 (top pressed in) is ON.

    The paddle rotates about local +x through `anchor`; `range` bounds the joint (rad).
    """

    anchor: Vec3
    paddle_half: Vec3 = (0.025, 0.008, 0.035)
    range: tuple[float, float] = (-0.3, 0.3)


@dataclass(frozen=True)
class FixtureGeometry:
    """Everything the builder needs to create one fixture."""

    size: Vec3
    boxes: tuple[Box, ...]
    surfaces: tuple[Surface, ...] = ()
    interiors: tuple[Interior, ...] = ()
    articulations: tuple[Articulation, ...] = ()
    rocker: Rocker | None = None
    decorations: tuple[Cylinder, ...] = field(default_factory=tuple)

    def region_names(self) -> list[str]:
        """Names of every surface and interior (articulated interiors included)."""
        names = [s.name for s in self.surfaces] + [i.name for i in self.interiors]
        for art in self.articulations:
            names += [i.name for i in art.interiors]
        return names


def _flip(v: Vec3) -> Vec3:
    return (-v[0], v[1], v[2])


def _flip_box(b: Box) -> Box:
    return replace(b, center=_flip(b.center))


def mirror_geometry(g: FixtureGeometry) -> FixtureGeometry:
    """`g` mirrored left to right (local x -> -x): doors hinged on the other edge, swinging the
    other way. A hinge axis `a` becomes (a_x, -a_y, -a_z), so a positive angle still opens the
    door outwards; a slide axis becomes (-a_x, a_y, a_z)."""

    def art(a: Articulation) -> Articulation:
        axis = (a.axis[0], -a.axis[1], -a.axis[2]) if a.joint == JointKind.HINGE else _flip(a.axis)
        return replace(
            a,
            anchor=_flip(a.anchor),
            axis=axis,
            boxes=tuple(_flip_box(b) for b in a.boxes),
            handle=_flip_box(a.handle),
            back_handle=None if a.back_handle is None else _flip_box(a.back_handle),
            interiors=tuple(replace(i, center=_flip(i.center)) for i in a.interiors),
        )

    return replace(
        g,
        boxes=tuple(_flip_box(b) for b in g.boxes),
        surfaces=tuple(replace(s, center=_flip(s.center)) for s in g.surfaces),
        interiors=tuple(replace(i, center=_flip(i.center)) for i in g.interiors),
        articulations=tuple(art(a) for a in g.articulations),
        rocker=None if g.rocker is None else replace(g.rocker, anchor=_flip(g.rocker.anchor)),
        decorations=tuple(replace(c, center=_flip(c.center)) for c in g.decorations),
    )
