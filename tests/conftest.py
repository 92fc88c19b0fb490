"""Shared fixtures: small hand-built scenes. MUJOCO_GL must be set before mujoco is imported."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import pytest  # noqa: E402

from embodied.scene.draft import FACING, SceneDraft  # noqa: E402


@pytest.fixture(scope="session")
def small_dataset(tmp_path_factory) -> str:
    """`DatasetConfig.small()` built once for the session (three houses, every split)."""
    from embodied.tasks.dataset import DatasetConfig, build_dataset

    out = tmp_path_factory.mktemp("small_dataset")
    build_dataset(out, DatasetConfig.small())
    return str(out)


@pytest.fixture
def kitchen_draft() -> SceneDraft:
    """A 5 x 4 m kitchen with a table in the middle and a cabinet on the south wall."""
    draft = SceneDraft("test_kitchen", rooms=[("kitchen", 5.0, 4.0)])
    draft.table = draft.add_fixture("kitchentable", 2.5, 2.2)
    draft.cabinet = draft.add_fixture("kitchencabinet", 1.0, 0.38, FACING["+y"], states={"CLOSED"})
    draft.place_robot(2.5, 1.1, 0.0)
    return draft


# ---- VirtualHome's own executor and data (tests/execution/test_peer.py, from_graph on its scenes) -------
VIRTUALHOME_PIN = "virtualhome==2.3.0"  # only simulation/evolving_graph is used; its pins are old, so --no-deps


@pytest.fixture(scope="session")
def virtualhome_executor():
    """VirtualHome's evolving-graph package. A clean clone lacks it (it is not a project
    dependency), so it is installed here with --no-deps; the test skips if that fails."""
    import importlib.util
    import subprocess
    import sys

    from embodied.execution.virtualhome_peer import PeerUnavailable, load_evolving_graph

    if importlib.util.find_spec("virtualhome") is None:
        cmd = [sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", VIRTUALHOME_PIN]
        try:
            subprocess.run(cmd, check=True, timeout=300, capture_output=True)
        except (subprocess.SubprocessError, OSError) as e:
            pytest.skip(f"VirtualHome's executor is missing and `pip install --no-deps {VIRTUALHOME_PIN}` failed: {e}")
        importlib.invalidate_caches()
    try:
        return load_evolving_graph()
    except PeerUnavailable as e:
        pytest.skip(str(e))


@pytest.fixture(scope="session")
def virtualhome_data():
    """The VirtualHome data directory (scenes/, resources/, programs.jsonl), or skip."""
    from embodied.paths import virtualhome_dir

    root = virtualhome_dir()
    if not (root / "scenes").is_dir() or not (root / "resources").is_dir():
        pytest.skip(f"no VirtualHome data at {root}; set $VIRTUALHOME_DIR or put it at ../shared/virtualhome")
    return root
