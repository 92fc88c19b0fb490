"""Catalog invariants, parameterized over both registries: every class is built and tested."""

import pytest

from embodied.physics.world import World
from embodied.scene.catalog import (
    FIXTURE_CLASSES,
    PROP_CLASSES,
    UnknownClassError,
    canonical_class,
    fixture_class,
    prop_class,
)
from embodied.scene.draft import FACING, SceneDraft
from embodied.scene.validate import MAX_GRASP_WIDTH

VIRTUALHOME_PROPERTIES = {
    "SURFACES",
    "GRABBABLE",
    "SITTABLE",
    "LIEABLE",
    "HANGABLE",
    "DRINKABLE",
    "EATABLE",
    "RECIPIENT",
    "CUTTABLE",
    "POURABLE",
    "CAN_OPEN",
    "HAS_SWITCH",
    "READABLE",
    "LOOKABLE",
    "CONTAINERS",
    "CLOTHES",
    "PERSON",
    "BODY_PART",
    "COVER_OBJECT",
    "HAS_PLUG",
    "HAS_PAPER",
    "MOVABLE",
    "CREAM",
}


def test_catalog_sizes():
    assert len(FIXTURE_CLASSES) >= 15
    assert len(PROP_CLASSES) >= 25


@pytest.mark.parametrize("name", sorted(FIXTURE_CLASSES))
def test_fixture_properties_match_geometry(name):
    cls = FIXTURE_CLASSES[name]
    g = cls.geometry()
    assert cls.properties <= VIRTUALHOME_PROPERTIES
    assert ("CAN_OPEN" in cls.properties) == bool(g.articulations)
    assert ("HAS_SWITCH" in cls.properties) == (g.rocker is not None)
    interiors = g.interiors or any(a.interiors for a in g.articulations)
    assert ("CONTAINERS" in cls.properties) == bool(interiors)
    if g.surfaces:
        assert "SURFACES" in cls.properties
    for art in g.articulations:
        assert art.range[1] > art.range[0]
        assert art.handle.half[0] > 0


@pytest.mark.parametrize("name", sorted(PROP_CLASSES))
def test_prop_fits_gripper(name):
    cls = PROP_CLASSES[name]
    assert "GRABBABLE" in cls.properties
    assert 0 < cls.grasp_width <= MAX_GRASP_WIDTH
    assert cls.properties <= VIRTUALHOME_PROPERTIES
    assert all(h in FIXTURE_CLASSES for h in cls.hosts)


def _single_fixture_scene(name: str):
    cls = FIXTURE_CLASSES[name]
    draft = SceneDraft(f"only_{name}", rooms=[("kitchen", 5.0, 4.0)])
    if cls.placement == "mounted":
        host_name = cls.mount_hosts[0]
        y = 0.1 + FIXTURE_CLASSES[host_name].size[1] / 2
        host = draft.add_fixture(host_name, 2.5, y, FACING["+y"])
        fid = draft.add_fixture(name, 2.5, y, FACING["+y"], mounted_on=host)
    else:
        fid = draft.add_fixture(name, 2.5, 0.06 + cls.size[1] / 2, FACING["+y"])
    draft.place_robot(2.5, 3.0)
    return draft, fid


@pytest.mark.parametrize("name", sorted(FIXTURE_CLASSES))
def test_each_fixture_builds_settles_and_reads_back(name):
    draft, fid = _single_fixture_scene(name)
    world = World.from_spec(draft.finish())
    report = world.settle(0.5)
    assert report.finite and report.max_penetration < 0.005
    state = world.state()
    node = state.nodes[fid]
    cls = FIXTURE_CLASSES[name]
    if "CAN_OPEN" in cls.properties:
        assert "CLOSED" in node.states
    if "HAS_SWITCH" in cls.properties:
        assert "OFF" in node.states
    assert state.room_of(fid) == draft.room_id(0)


@pytest.mark.parametrize("name", sorted(PROP_CLASSES))
def test_each_prop_settles_on_a_table(name):
    draft = SceneDraft(f"prop_{name}", rooms=[("kitchen", 4.0, 4.0)])
    table = draft.add_fixture("kitchentable", 2.0, 2.0)
    pid = draft.add_prop(name, on=table, at=(0.1, -0.1), yaw=0.3)
    draft.place_robot(2.0, 0.8)
    world = World.from_spec(draft.finish())
    report = world.settle(2.0)
    assert report.max_drift < 0.01
    assert report.max_penetration < 0.005
    assert world.state().has(pid, "ON", table)


def test_unknown_class_lists_valid_names():
    with pytest.raises(UnknownClassError, match="valid fixture classes: .*fridge"):
        fixture_class("spaceship")
    with pytest.raises(UnknownClassError, match="valid prop classes: .*apple"):
        prop_class("spaceship")


@pytest.mark.parametrize(
    "alias,name",
    [
        ("coffe_maker", "coffeemaker"),
        ("kitchencabinets", "kitchencabinet"),
        ("coffee_table", "coffeetable"),
        ("food_apple", "apple"),
        ("remote_control", "remotecontrol"),
        ("fridge", "fridge"),
        ("spaceship", None),
    ],
)
def test_virtualhome_aliases(alias, name):
    assert canonical_class(alias) == name
