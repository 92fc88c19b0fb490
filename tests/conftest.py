"""Shared fixtures: small hand-built scenes. MUJOCO_GL must be set before mujoco is imported."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import pytest  # noqa: E402

from embodied.scene.draft import FACING, SceneDraft  # noqa: E402


@pytest.fixture
def kitchen_draft() -> SceneDraft:
    """A 5 x 4 m kitchen with a table in the middle and a cabinet on the south wall."""
    draft = SceneDraft("test_kitchen", rooms=[("kitchen", 5.0, 4.0)])
    draft.table = draft.add_fixture("kitchentable", 2.5, 2.2)
    draft.cabinet = draft.add_fixture("kitchencabinet", 1.0, 0.38, FACING["+y"], states={"CLOSED"})
    draft.place_robot(2.5, 1.1, 0.0)
    return draft
