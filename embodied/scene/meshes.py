"""Prop meshes made with trimesh, written to `assets/meshes/` as OBJ files.

Every mesh is normalised to the unit prop frame: x and y span [-1, 1], z spans [0, 2] (origin at
the centre of the bottom). The builder scales it by the prop class's half extents. Run
`python -m embodied.scene.meshes` to regenerate the committed files; a test checks they match.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import trimesh

from embodied.paths import ASSETS_DIR

MESH_DIR = ASSETS_DIR / "meshes"


def _normalise(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    lo, hi = mesh.bounds
    scale = np.array([2.0 / (hi[0] - lo[0]), 2.0 / (hi[1] - lo[1]), 2.0 / (hi[2] - lo[2])])
    v = (mesh.vertices - lo) * scale - np.array([1.0, 1.0, 0.0])
    return trimesh.Trimesh(np.round(v, 6), mesh.faces, process=True)


def _flat_bottom(points: np.ndarray, cut: float) -> trimesh.Trimesh:
    """Convex hull of `points` with everything below z = cut flattened onto that plane."""
    p = points.copy()
    p[:, 2] = np.maximum(p[:, 2], cut)
    return trimesh.Trimesh(p).convex_hull


def fruit() -> trimesh.Trimesh:
    """A sphere with a flat base, so that it rests without rolling."""
    return _normalise(_flat_bottom(trimesh.creation.icosphere(subdivisions=2).vertices, -0.75))


def pear() -> trimesh.Trimesh:
    lower = trimesh.creation.icosphere(subdivisions=2, radius=1.0).vertices
    upper = trimesh.creation.icosphere(subdivisions=2, radius=0.6).vertices + [0, 0, 1.2]
    return _normalise(_flat_bottom(np.vstack([lower, upper]), -0.8))


def banana() -> trimesh.Trimesh:
    """Convex hull of a curved tube (a bunch of bananas seen as one convex piece)."""
    ring = trimesh.creation.icosphere(subdivisions=1, radius=0.25).vertices
    arc = [(0.9 * np.sin(a) * 0.4, np.sin(a) * 1.6, 0.0) for a in np.linspace(-1.2, 1.2, 9)]
    pts = np.vstack([ring + [x, y, z] for x, y, z in arc])
    pts[:, 0] = pts[:, 0] - pts[:, 0].mean()
    return _normalise(_flat_bottom(pts, -0.2))


def wineglass() -> trimesh.Trimesh:
    """Revolved goblet profile (foot, stem, bowl); MuJoCo collides with its convex hull."""
    profile = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 0.05], [0.15, 0.15], [0.12, 0.9], [0.6, 1.1], [0.95, 1.5], [1.0, 2.0], [0.0, 2.0]])
    mesh = trimesh.creation.revolve(profile, sections=24)
    return _normalise(mesh)


MESH_BUILDERS = {"fruit": fruit, "pear": pear, "banana": banana, "wineglass": wineglass}


def mesh_path(name: str) -> Path:
    return MESH_DIR / f"{name}.obj"


def write_meshes(out_dir: Path = MESH_DIR) -> list[Path]:
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, make in MESH_BUILDERS.items():
        path = out_dir / f"{name}.obj"
        make().export(path, file_type="obj", digits=6, include_normals=False)
        paths.append(path)
    return paths


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=MESH_DIR)
    for path in write_meshes(parser.parse_args().out):
        print(path)


if __name__ == "__main__":
    main()
