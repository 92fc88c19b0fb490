"""Support faces and exact bottoms: the geometry behind the readout's ON test.

Every top an object can rest on is a support, not only the Surface regions (which the generator
and the skills shrink by a margin so that props are not put at the very edge): each collidable
box of a fixture (articulated parts included) whose local z axis points up offers its top face,
and each prop with SURFACES (a plate) offers the top of its box or cylinder. Faces are posed
from `data` at every read, so they follow doors, drawers and plates.

A prop rests on a face when its footprint (world bounding box in xy) overlaps it, not only when its
centre is over it: a prop hanging over an edge, held by friction or frozen there by sleeping, is
still on that top. A prop's bottom is its exact lowest point (per geom type, vertices for meshes), not the bottom of
its world bounding box: a rolled apple's box reaches up to 3 cm below the fruit.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from embodied.scene.bindings import SceneIndex

_BOX, _CYL = int(mujoco.mjtGeom.mjGEOM_BOX), int(mujoco.mjtGeom.mjGEOM_CYLINDER)
_SPHERE, _CAPSULE = int(mujoco.mjtGeom.mjGEOM_SPHERE), int(mujoco.mjtGeom.mjGEOM_CAPSULE)
_ELLIPSOID, _MESH = int(mujoco.mjtGeom.mjGEOM_ELLIPSOID), int(mujoco.mjtGeom.mjGEOM_MESH)


def _collides(model: mujoco.MjModel, g: int) -> bool:
    return bool(model.geom_contype[g] or model.geom_conaffinity[g])


@dataclass(frozen=True)
class SupportFaces:
    """The top faces of support geoms: geom ids (F,), owning node ids (F,), and whether each is
    a cylinder's round top (F,) rather than a box's rectangle."""

    geoms: np.ndarray
    nodes: np.ndarray
    disc: np.ndarray

    @classmethod
    def collect(cls, model: mujoco.MjModel, index: SceneIndex) -> SupportFaces:
        """Collidable boxes of fixtures, and the box or cylinder geoms of props with SURFACES."""
        geoms: list[int] = []
        for g in range(model.ngeom):
            node = index.body_owner.get(int(model.geom_bodyid[g]))
            info = index.nodes.get(node) if node is not None else None
            if info is None or not _collides(model, g):
                continue
            shape = int(model.geom_type[g])
            if (info.kind == "fixture" and shape == _BOX) or (
                info.kind == "prop" and "SURFACES" in info.properties and shape in (_BOX, _CYL)
            ):
                geoms.append(g)
        ids = np.asarray(geoms, dtype=int)
        nodes = np.array([index.body_owner[int(model.geom_bodyid[g])] for g in ids], dtype=int)
        return cls(ids, nodes, model.geom_type[ids] == _CYL)

    def find(self, model: mujoco.MjModel, data: mujoco.MjData, query: SupportQuery, cfg: FaceTest) -> np.ndarray:
        """Node id of the support under each query, or -1 (P,).

        A query rests on a face whose normal has a z component of at least `cfg.min_up` when its
        bottom is within `cfg.tolerance` of the face's plane and its centre is over the face, or
        within `cfg.touch` when its footprint only reaches the face (within `cfg.margin`): a prop
        hanging over an edge (held by friction, or frozen there by MuJoCo's sleeping) still rests
        on that top, if it touches it. Faces under the centre come first, then the nearest plane:
        a prop over a top rests on that one, not on the neighbour its footprint reaches.
        """
        out = np.full(len(query.centers), -1, dtype=int)
        if len(self.geoms) == 0 or len(query.centers) == 0:
            return out
        g = self.geoms
        rot = data.geom_xmat[g].reshape(-1, 3, 3)
        size = model.geom_size[g]
        up = np.sign(rot[:, 2, 2])  # a box turned upside down still has a top face
        foot = np.column_stack([query.centers[:, :2], query.bottoms])  # below the centre, at the bottom
        rel = foot[:, None, :] - data.geom_xpos[g][None, :, :]  # (P, F, 3)
        local = np.einsum("fji,pfj->pfi", rot, rel)  # in each geom's frame
        half_z = np.where(self.disc, size[:, 1], size[:, 2])
        gap = np.abs(up * local[..., 2] - half_z)
        under_centre = np.where(
            self.disc, np.hypot(local[..., 0], local[..., 1]) <= size[:, 0], np.all(np.abs(local[..., :2]) <= size[:, :2], axis=-1)
        )
        ok = _overlaps(rot, size, self.disc, rel, local, query.reach, cfg.margin) & (np.abs(rot[:, 2, 2]) >= cfg.min_up)
        ok &= (self.nodes[None, :] != query.owners[:, None]) & (gap <= np.where(under_centre, cfg.tolerance, cfg.touch))
        cost = np.where(ok, gap + np.where(under_centre, 0.0, 1.0), np.inf)  # 1 m outranks any gap
        best = np.argmin(cost, axis=1)
        hit = np.isfinite(cost[np.arange(len(best)), best])
        out[hit] = self.nodes[best[hit]]
        return out


@dataclass(frozen=True)
class FaceTest:
    """Thresholds of `SupportFaces.find` (m; `min_up` is a cosine), from `ReadoutConfig`."""

    tolerance: float
    touch: float
    margin: float
    min_up: float


@dataclass(frozen=True)
class SupportQuery:
    """What rests: centres (P, 3), bottom heights (P,), footprint half extents along world x and
    y (P, 2; zero for a point) and owning node ids (P,), whose own faces are skipped."""

    centers: np.ndarray
    bottoms: np.ndarray
    reach: np.ndarray
    owners: np.ndarray


def _overlaps(rot, size, disc, rel, local, reach, margin) -> np.ndarray:
    """(P, F): the world-aligned footprints (half `reach` (P, 2) about the query centres) overlap
    the faces: a separating-axis test for rectangles, the closest point for discs (plates)."""
    ax, ay = reach[:, None, 0], reach[:, None, 1]
    r = np.abs(rot[:, :2, :2])  # |world xy components of the face's x and y axes|
    face_x = r[:, 0, 0] * size[:, 0] + r[:, 0, 1] * size[:, 1]  # the face's half extent along world x
    face_y = r[:, 1, 0] * size[:, 0] + r[:, 1, 1] * size[:, 1]
    world = (np.abs(rel[..., 0]) <= ax + face_x + margin) & (np.abs(rel[..., 1]) <= ay + face_y + margin)
    along_u = np.abs(local[..., 0]) <= size[:, 0] + r[:, 0, 0] * ax + r[:, 1, 0] * ay + margin
    along_v = np.abs(local[..., 1]) <= size[:, 1] + r[:, 0, 1] * ax + r[:, 1, 1] * ay + margin
    dx, dy = np.maximum(np.abs(rel[..., 0]) - ax, 0.0), np.maximum(np.abs(rel[..., 1]) - ay, 0.0)
    return np.where(disc, np.hypot(dx, dy) <= size[:, 0] + margin, world & along_u & along_v)


class GeomBottoms:
    """Exact lowest world height of geoms: closed forms for primitives, vertices for meshes."""

    def __init__(self, model: mujoco.MjModel, geom_ids: np.ndarray):
        self.ids = np.asarray(geom_ids, dtype=int)
        self.types = model.geom_type[self.ids]
        self.size = model.geom_size[self.ids]
        mesh_rows = np.flatnonzero(self.types == _MESH)
        self._mesh_rows = mesh_rows
        verts = []
        for row in mesh_rows:
            mid = int(model.geom_dataid[self.ids[row]])
            adr, n = int(model.mesh_vertadr[mid]), int(model.mesh_vertnum[mid])
            verts.append(model.mesh_vert[adr : adr + n])  # in the geom frame (MuJoCo recentres meshes)
        self._verts = np.concatenate(verts) if verts else np.zeros((0, 3))
        self._vert_row = np.repeat(np.arange(len(mesh_rows)), [len(v) for v in verts]).astype(int)
        self._vert_starts = np.cumsum([0] + [len(v) for v in verts[:-1]]).astype(int)

    def __call__(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        """(n,) lowest z (m) of each geom at the current state."""
        rz = data.geom_xmat[self.ids].reshape(-1, 3, 3)[:, 2, :]  # world z of each local axis
        s, t = self.size, self.types
        aabb = model.geom_aabb[self.ids]
        depth = np.einsum("nj,nj->n", np.abs(rz), aabb[:, 3:]) - np.einsum("nj,nj->n", rz, aabb[:, :3])  # the box bound, a fallback
        depth = np.where(t == _BOX, np.einsum("nj,nj->n", np.abs(rz), s), depth)
        depth = np.where(t == _CYL, s[:, 0] * np.hypot(rz[:, 0], rz[:, 1]) + s[:, 1] * np.abs(rz[:, 2]), depth)
        depth = np.where(t == _SPHERE, s[:, 0], depth)
        depth = np.where(t == _CAPSULE, s[:, 0] + s[:, 1] * np.abs(rz[:, 2]), depth)
        depth = np.where(t == _ELLIPSOID, np.linalg.norm(rz * s, axis=1), depth)
        if len(self._mesh_rows):
            heights = np.einsum("vj,vj->v", self._verts, rz[self._mesh_rows][self._vert_row])
            depth[self._mesh_rows] = -np.minimum.reduceat(heights, self._vert_starts)
        return data.geom_xpos[self.ids, 2] - depth
