"""Free spots for props in a surface or interior region, shared by the generator and task edits.

A spot keeps `margin` from the region's edges and 3 cm from every prop or mounted appliance already
there; on a wall fixture's surface it lies within `surface_reach` of the front edge, and in an
interior within `interior_reach` of the opening (with room for the palm beside it), where the arm
reaches, and turned so that the side facing the opening fits between the fingers. Deterministic
given the generator state.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from embodied.scene.catalog import PropClass, fixture_class, prop_class
from embodied.scene.regions import OPEN_FRACTION_INITIAL, RegionFrame, fixture_geometry, fixture_size
from embodied.scene.spec import FixtureSpec, SceneSpec
from embodied.scene.validate import MAX_GRASP_WIDTH

INTERIOR_HEADROOM = 0.02  # m kept between a prop's top and its interior's ceiling


@dataclass(frozen=True)
class PlacementConfig:
    surface_reach: float = 0.28  # m from the front edge of a wall fixture within which props go (the arm reaches them from above)
    interior_reach: float = 0.3  # m from the opening of a container within which props go
    palm_clearance: float = 0.09  # m kept free beside a prop in an interior (not drawers)
    hand_clearance: float = 0.08  # m from a drawer prop's centre back to the carcass front (the hand grasps it from above)
    margin: float = 0.025  # m from the region's edges
    gap: float = 0.03  # m between props
    tries: int = 10


def occupied(scene: SceneSpec, frame: RegionFrame) -> list[tuple[float, float, float, float]]:
    """(u, v, half_u, half_v) of props and mounted appliances already in a region. An appliance at
    the front edge blocks the whole depth behind it too; one at the back keeps the strip in front of
    its switch free."""
    out = []
    for p in scene.props:
        if p.host_id == frame.node_id and p.region == frame.name:
            u, v = frame.to_local(p.position[0], p.position[1])
            hx, hy = prop_class(p.class_name).half_xy
            if abs(math.remainder(p.yaw - frame.yaw, math.pi)) > 0.1:
                hx, hy = hy, hx
            out.append((u, v, hx, hy))
    for f in scene.fixtures:
        if f.mounted_on == frame.node_id and f.surface == frame.name:
            u, v = frame.to_local(f.x, f.y)
            w, d, _ = fixture_size(f)
            if fixture_class(f.class_name).mount_front:  # nothing behind it either: the arm reaches over the front
                out.append((u, 0.0, w / 2 + 0.06, frame.half[1]))
            else:
                out.append((u, v, w / 2 + 0.06, d / 2 + 0.02))
                rocker = fixture_class(f.class_name).param("rocker")  # a block's switch (a cabinet's is on its control strip)
                if rocker is not None:  # a corridor from its switch to the front edge, for the hand
                    side = 1.0 if abs(math.remainder(f.yaw - frame.yaw, 2 * math.pi)) < 1.0 else -1.0
                    front = v + d / 2
                    out.append((u + side * rocker[0], 0.5 * (front + frame.half[1]), 0.1, 0.5 * (frame.half[1] - front)))
    return out


def _drawer_front_v(host: FixtureSpec, region: str) -> float:
    """Where the carcass front lies in a drawer region's own frame (m along the slide, from the
    region's centre) when the drawer is open by OPEN_FRACTION_INITIAL of its travel."""
    for art in fixture_geometry(host).articulations:
        for interior in art.interiors:
            if interior.name == region:
                shift = OPEN_FRACTION_INITIAL * (art.open - art.closed)
                return 0.5 * fixture_size(host)[1] - (interior.center[1] + shift)
    raise ValueError(f"{host.class_name} {host.id} has no drawer region {region!r}")


def spot_bounds(
    scene: SceneSpec, frame: RegionFrame, cls: PropClass, quarter: float, cfg: PlacementConfig | None = None
) -> tuple[float, float, float, float] | None:
    """(u_lo, u_hi, v_lo, v_hi): where in `frame`'s own coordinates (m) the centre of a prop of
    `cls` turned by `quarter` (0 or pi/2 from the frame) may go; None when it cannot fit."""
    cfg = cfg or PlacementConfig()
    if too_tall(frame, cls):
        return None
    host = scene.fixture(frame.node_id)
    hx, hy = cls.half_xy if quarter == 0.0 else cls.half_xy[::-1]
    m = cfg.margin
    lo_v = -frame.half[1] + hy + m
    if frame.kind == "surface" and fixture_class(host.class_name).placement == "wall":
        lo_v = max(lo_v, frame.half[1] - cfg.surface_reach)
    lo_u = -frame.half[0] + hx + m
    if frame.kind == "interior":  # keep props near the opening, where the arm can reach
        lo_v = max(lo_v, frame.half[1] - cfg.interior_reach)
        if frame.name != "drawer":
            lo_u = max(lo_u, -frame.half[0] + hx + cfg.palm_clearance)  # leave room for the palm beside the prop
        else:  # the back of an open drawer stays under the carcass: keep the hand clear of its front
            lo_v = max(lo_v, -frame.half[1] + hy + 0.1, _drawer_front_v(host, frame.name) + cfg.hand_clearance)
    hi_v = frame.half[1] - hy - m
    if -lo_u < lo_u or hi_v < lo_v:
        return None
    return lo_u, -lo_u, lo_v, hi_v


def grasp_quarters(frame: RegionFrame, cls: PropClass) -> list[float]:
    """The turns (0, pi/2 from the frame) a prop may take in `frame`: in a front-opening interior,
    only those whose side across the opening fits between the fingers (all, when none does)."""
    both = [0.0, math.pi / 2]
    if frame.kind != "interior" or frame.name == "drawer":
        return both
    fits = [q for q, across in ((0.0, cls.half_xy[0]), (math.pi / 2, cls.half_xy[1])) if 2 * across <= MAX_GRASP_WIDTH]
    return fits or both


def too_tall(frame: RegionFrame, cls: PropClass) -> bool:
    """Whether a prop of `cls` is too tall for interior `frame` (2 cm kept above it)."""
    return frame.kind == "interior" and cls.height > 2 * frame.half[2] - INTERIOR_HEADROOM


def is_free(taken: list[tuple[float, float, float, float]], cls: PropClass, u: float, v: float, quarter: float, gap: float) -> bool:
    """Whether a prop of `cls` at (u, v) of a region, turned by `quarter`, keeps `gap` (m) from what
    is there (`taken`: `occupied(scene, frame)`)."""
    hx, hy = cls.half_xy if quarter == 0.0 else cls.half_xy[::-1]
    return all(abs(u - a) > hx + ax + gap or abs(v - b) > hy + ay + gap for a, b, ax, ay in taken)


def free_spot(
    scene: SceneSpec, frame: RegionFrame, cls: PropClass, rng: np.random.Generator, cfg: PlacementConfig | None = None
) -> tuple[float, float, float] | None:
    """World (x m, y m, yaw rad) for a prop of `cls` in `frame`, or None when nothing fits."""
    cfg = cfg or PlacementConfig()
    if too_tall(frame, cls):
        return None  # before drawing anything, so that the generator's draws stay as they were
    quarter = float(rng.choice([0.0, math.pi / 2]))
    fits = grasp_quarters(frame, cls)
    if quarter not in fits:
        quarter = fits[0]
    bounds = spot_bounds(scene, frame, cls, quarter, cfg)
    if bounds is None:
        return None
    u_lo, u_hi, v_lo, v_hi = bounds
    taken = occupied(scene, frame)
    for _ in range(cfg.tries):
        u = float(rng.uniform(u_lo, u_hi))
        v = float(rng.uniform(v_lo, v_hi))
        if is_free(taken, cls, u, v, quarter, cfg.gap):
            x, y = frame.to_world(u, v)
            return x, y, frame.yaw + quarter
    return None


def spot_near(
    scene: SceneSpec, frame: RegionFrame, cls: PropClass, x: float, y: float, rng: np.random.Generator, cfg: PlacementConfig | None = None
) -> tuple[float, float, float] | None:
    """World (x m, y m, yaw rad) for a prop of `cls` in `frame` as near the wanted world point (x, y) as the
    placement rules allow, else a free spot (`free_spot`), else None."""
    cfg = cfg or PlacementConfig()
    u, v = frame.to_local(x, y)
    taken = occupied(scene, frame)
    for quarter in grasp_quarters(frame, cls):
        bounds = spot_bounds(scene, frame, cls, quarter, cfg)
        if bounds is None:
            continue
        cu, cv = min(max(u, bounds[0]), bounds[1]), min(max(v, bounds[2]), bounds[3])
        if is_free(taken, cls, cu, cv, quarter, cfg.gap):
            wx, wy = frame.to_world(cu, cv)
            return wx, wy, frame.yaw + quarter
    return free_spot(scene, frame, cls, rng, cfg)
