"""Malformed specs are rejected with errors that say what is wrong and what is valid."""

import dataclasses

import pytest

from embodied.scene.builder import build_scene
from embodied.scene.draft import FACING, SceneDraft
from embodied.scene.spec import PropSpec
from embodied.scene.validate import SceneSpecError, validate_scene


def _problems(spec) -> str:
    with pytest.raises(SceneSpecError) as err:
        validate_scene(spec)
    return str(err.value)


def test_valid_draft_passes(kitchen_draft):
    kitchen_draft.add_prop("cup", on=kitchen_draft.table)
    validate_scene(kitchen_draft.finish())


def test_unknown_fixture_class(kitchen_draft):
    kitchen_draft.add_fixture("spaceship", 4.0, 3.0)
    msg = _problems(kitchen_draft.finish())
    assert "unknown fixture class 'spaceship'" in msg and "fridge" in msg


def test_unknown_prop_class(kitchen_draft):
    spec = kitchen_draft.finish()
    cup = PropSpec(99, "spaceship", kitchen_draft.room_id(0), "ON", kitchen_draft.table, "top", (2.5, 2.2, 0.75))
    msg = _problems(dataclasses.replace(spec, props=[cup]))
    assert "unknown prop class 'spaceship'" in msg and "apple" in msg


def test_overlapping_furniture(kitchen_draft):
    kitchen_draft.add_fixture("kitchentable", 2.8, 2.4)
    msg = _problems(kitchen_draft.finish())
    assert "furniture overlaps" in msg and "kitchentable" in msg


def test_prop_on_a_non_surface():
    draft = SceneDraft("bad", rooms=[("kitchen", 4.0, 4.0)])
    fridge = draft.add_fixture("fridge", 2.0, 0.4, FACING["+y"])
    draft.place_robot(2.0, 2.5)
    spec = draft.finish()
    p = PropSpec(50, "cup", spec.rooms[0].id, "ON", fridge, "top", (2.0, 0.4, 1.75))
    msg = _problems(dataclasses.replace(spec, props=[p]))
    assert "which is not a surface" in msg and "valid surface classes" in msg and "kitchentable" in msg


def test_prop_inside_a_non_container(kitchen_draft):
    spec = kitchen_draft.finish()
    p = PropSpec(50, "cup", spec.rooms[0].id, "INSIDE", kitchen_draft.table, "top", (2.5, 2.2, 0.75))
    msg = _problems(dataclasses.replace(spec, props=[p]))
    assert "not a container" in msg and "fridge" in msg


def test_unknown_region_and_floating_prop(kitchen_draft):
    spec = kitchen_draft.finish()
    wrong_region = PropSpec(50, "cup", spec.rooms[0].id, "INSIDE", kitchen_draft.cabinet, "attic", (1.0, 0.38, 0.1))
    floating = PropSpec(51, "cup", spec.rooms[0].id, "ON", kitchen_draft.table, "top", (2.5, 2.2, 1.2))
    msg = _problems(dataclasses.replace(spec, props=[wrong_region, floating]))
    assert "region 'attic'" in msg and "interior" in msg
    assert "supports it at z=0.750" in msg


def test_narrow_doorway_and_bad_state():
    draft = SceneDraft("narrow", rooms=[("kitchen", 4.0, 4.0), ("bedroom", 4.0, 4.0)])
    draft.doorways[0].width = 0.6
    draft.add_fixture("kitchentable", 2.0, 2.0, states={"OPEN"})
    msg = _problems(draft.finish())
    assert "0.60 m wide" in msg and "at least 0.8" in msg
    assert "cannot be ['OPEN']" in msg


def test_builder_validates(kitchen_draft):
    kitchen_draft.add_fixture("kitchentable", 2.8, 2.4)
    with pytest.raises(SceneSpecError):
        build_scene(kitchen_draft.finish())
