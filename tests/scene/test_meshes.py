"""The committed prop meshes are exactly what the mesh script generates."""

import numpy as np
import pytest
import trimesh

from embodied.scene.meshes import MESH_BUILDERS, mesh_path, write_meshes


@pytest.mark.parametrize("name", sorted(MESH_BUILDERS))
def test_committed_mesh_matches_generator(name, tmp_path):
    write_meshes(tmp_path)
    fresh = trimesh.load(tmp_path / f"{name}.obj", force="mesh")
    committed = trimesh.load(mesh_path(name), force="mesh")
    assert np.allclose(fresh.vertices, committed.vertices)
    lo, hi = committed.bounds
    assert np.allclose(lo, [-1, -1, 0], atol=1e-5) and np.allclose(hi, [1, 1, 2], atol=1e-5)
