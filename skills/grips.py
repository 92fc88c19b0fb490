"""Where the gripper takes hold of a door or drawer to move it: a handle site, or the free
vertical edge of a hinged leaf (for a door whose handle faces a wall or a neighbour)."""

from __future__ import annotations

import numpy as np

from embodied.scene.bindings import ArticulationBinding
from embodied.state.readout import world_aabb
from skills.context import SkillContext


def handle_frame(ctx: SkillContext, art: ArticulationBinding, site: int) -> tuple[np.ndarray, np.ndarray]:
    """(handle position (3,), gripper rotation (3, 3)) for grasping the handle at `site`."""
    d = ctx.world.data
    pos = d.site_xpos[site].copy()
    part = d.xmat[art.body_id].reshape(3, 3)
    normal = part[:, 1] if site == art.handle_site_id else -part[:, 1]  # out of the face the handle is on
    x = -np.array([normal[0], normal[1], 0.0])
    x /= np.linalg.norm(x)
    if art.handle_orientation == "vertical":
        y = np.cross([0.0, 0.0, 1.0], x)
    else:
        y = np.array([0.0, 0.0, 1.0])
    return pos, np.column_stack([x, y, np.cross(x, y)])


EDGE = -2  # stands for "the leaf's free edge" where a handle site id is expected
EDGE_MIN_FRACTION = 0.25  # a door must stand this far open for its free edge to be clear of the carcass


def edge_frame(ctx: SkillContext, art: ArticulationBinding) -> tuple[np.ndarray, np.ndarray]:
    """(point (3,), gripper rotation (3, 3)) for pinching a hinged leaf's free vertical edge at
    handle height, approaching edge-on: the way to pull a door shut whose handle faces a wall."""
    m, d = ctx.world.model, ctx.world.data
    leaf = [g for g in range(m.ngeom) if int(m.geom_bodyid[g]) == art.body_id and "handle" not in (m.geom(g).name or "")]
    g = max(leaf, key=lambda g: float(np.prod(m.geom_size[g])))
    rot, half, center = d.geom_xmat[g].reshape(3, 3), m.geom_size[g], d.geom_xpos[g]
    anchor = d.xanchor[art.joint_id]
    horizontal = [k for k in range(3) if abs(rot[2, k]) < 0.5]
    width = max(horizontal, key=lambda k: half[k])  # the leaf's long horizontal axis
    out = rot[:, width] * np.sign(float(np.dot(rot[:, width], center - anchor)))
    point = center + out * (half[width] - 0.025)  # the fingers overlap the leaf by 2.5 cm
    # Above the handle (a handle near the edge would be in the fingers' way), else below it.
    up = max(range(3), key=lambda k: abs(rot[2, k]))
    leaf_lo, leaf_hi = center[2] - half[up] + 0.05, center[2] + half[up] - 0.05
    handle_lo, handle_hi = world_aabb(m, d, [art.handle_geom_id])
    above, below = float(handle_hi[2]) + 0.06, float(handle_lo[2]) - 0.06
    point[2] = above if above <= min(leaf_hi, 1.3) else max(below, leaf_lo)
    x = -np.array([out[0], out[1], 0.0])
    x /= np.linalg.norm(x)
    y = np.cross([0.0, 0.0, 1.0], x)
    return point, np.column_stack([x, y, np.cross(x, y)])


def grip_frame(ctx: SkillContext, art: ArticulationBinding, site: int) -> tuple[np.ndarray, np.ndarray]:
    """Where and how the gripper takes hold: a handle site, or the leaf's free edge (`EDGE`)."""
    return edge_frame(ctx, art) if site == EDGE else handle_frame(ctx, art, site)
