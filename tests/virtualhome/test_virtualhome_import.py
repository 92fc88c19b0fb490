"""The VirtualHome importer: rooms and walls from floor tiles, furniture from boxes, props on their
hosts, and the real apartments holding in physics (the last group skips without the data)."""

from __future__ import annotations

import math

import pytest

from embodied.errors import UsageError
from embodied.physics.world import World
from embodied.scene.builder import _cut_doorways
from embodied.scene.catalog import fixture_class
from embodied.scene.draft import FACING, SceneDraft
from embodied.scene.generator import GeneratorConfig
from embodied.scene.spec import FixtureSpec, Rect
from embodied.tasks.spec import scene_fingerprint
from embodied.virtualhome.door_pockets import POCKET_AREA, door_floor, hang_doors_clear_of_pockets
from embodied.virtualhome.furniture import (
    MAX_DEPTH_RATIO,
    Footprint,
    back_wall_run,
    floor_fixture,
    orient,
    resolve_overlaps,
)
from embodied.virtualhome.graph import VHEdge, VHGraph, VHNode, scene_number, unity_to_world
from embodied.virtualhome.left_out import LeftOut, Reason
from embodied.virtualhome.rooms import build_layout
from skills.navigation import house_floor
from skills.occupancy import GridConfig, OccupancyGrid


def node(i, cls, center, size, category="Furniture", states=()):
    return VHNode(i, cls, category, center, size, frozenset(states), frozenset(), cls)


def two_rooms() -> VHGraph:
    """A kitchen (x 0..5) and a bedroom (x 5..10), 2.5 m tiles, y 0..5; a doorjamb on the shared wall at y = 2.5."""
    nodes = {
        1: node(1, "kitchen", (2.5, 2.5, 1.25), (5.5, 5.5, 2.5), "Rooms"),
        2: node(2, "bedroom", (7.5, 2.5, 1.25), (5.5, 5.5, 2.5), "Rooms"),
    }
    edges: list[VHEdge] = []
    k = 10
    for room, x0 in ((1, 0.0), (2, 5.03)):  # the neighbour's tiles start 3 cm off, as in VirtualHome's data
        for i in range(2):
            for j in range(2):
                nodes[k] = node(k, "floor", (x0 + 1.25 + 2.5 * i, 1.25 + 2.5 * j, 0.0), (2.5, 2.5, 0.0), "Floor")
                edges.append(VHEdge(k, "INSIDE", room))
                k += 1
    nodes[30] = node(30, "doorjamb", (5.0, 2.5, 1.03), (0.12, 0.93, 2.06), "Doors")
    nodes[31] = node(31, "door", (5.0, 2.5, 0.5), (0.93, 0.93, 1.0), "Doors", states=("OPEN",))
    return VHGraph("Test", nodes, edges)


def test_unity_axes_map_to_world_z_up():
    assert unity_to_world([1.0, 2.0, 3.0]) == (1.0, 3.0, 2.0)


def test_scene_names_are_checked():
    assert scene_number("TestScene3") == 3 and scene_number("5") == 5
    with pytest.raises(UsageError, match="valid scenes"):
        scene_number("TestScene9")


def test_layout_has_one_wall_between_rooms_with_the_doorway_on_it():
    layout = build_layout(two_rooms())
    kitchen, bedroom = layout.rooms
    assert kitchen.rect.xmax < bedroom.rect.xmin and not kitchen.rect.intersects(bedroom.rect)
    assert len(layout.doorways) == 1 and layout.doorways[0].door_id == 31 and layout.doorways[0].rooms == (1, 2)
    shared = [w for w in layout.walls if w.axis == "y" and 4.9 < w.start[0] < 5.1]
    assert len(shared) == 1  # the two rooms' sides 3 cm apart became one wall
    cut = _cut_doorways(shared[0].start, shared[0].end, shared[0].axis, shared[0].thickness, layout.doorways)
    assert len(cut) == 2  # the builder cuts the doorway out of that wall
    assert len(layout.walls) == 7  # 3 outer sides per room + the shared one


def test_wall_fixture_backs_onto_the_nearest_wall_along_its_long_side():
    room = Rect(0.0, 0.0, 5.0, 4.0)
    counter = node(40, "kitchencounter", (2.5, 3.6, 0.45), (3.0, 0.7, 0.9))  # along the y = 4 wall
    yaw, (w, d, _) = orient(counter, "kitchencounter", room)
    assert yaw == pytest.approx(math.pi) and (w, d) == pytest.approx((3.0, 0.7))
    bed = node(41, "bed", (0.95, 2.0, 0.3), (1.9, 1.4, 0.6))  # deeper than wide: its short side is on the x = 0 wall
    yaw, (w, d, _) = orient(bed, "bed", room)
    assert yaw == pytest.approx(-math.pi / 2) and (w, d) == pytest.approx((1.4, 1.9))


def test_l_shaped_run_keeps_its_back_wall_leg():
    cls = fixture_class("kitchencounter")
    fx = FixtureSpec(1, "kitchencounter", 1, 2.0, 2.0, 0.0, size=(3.0, 3.0, 0.9))
    out = back_wall_run(fx)
    assert out.size[1] == pytest.approx(MAX_DEPTH_RATIO * cls.size[1])
    assert out.y - 0.5 * out.size[1] == pytest.approx(0.5)  # its back stays where the box's back was (yaw 0: back at -y)


def test_wall_mounted_box_is_left_out_and_sizes_never_exceed_the_room():
    room = Rect(0.0, 0.0, 4.0, 4.0)
    upper = floor_fixture(node(5, "kitchencabinets", (2.0, 3.8, 2.0), (2.0, 0.4, 0.7)), "kitchencabinet", 1, room)
    assert isinstance(upper, LeftOut) and upper.reason is Reason.WALL_MOUNTED
    huge = floor_fixture(node(6, "sofa", (2.0, 2.0, 0.4), (6.0, 0.9, 0.8)), "sofa", 1, room)
    assert isinstance(huge, LeftOut) and huge.reason is Reason.TOO_BIG
    poking = floor_fixture(node(7, "desk", (3.9, 2.0, 0.4), (1.2, 0.6, 0.75)), "desk", 1, room)
    assert isinstance(poking, FixtureSpec) and room.contains_rect(Footprint.of(poking).rect, margin=-1e-9)


def test_overlaps_are_trimmed_when_shallow_and_left_out_when_deep():
    table = FixtureSpec(1, "kitchentable", 1, 2.0, 2.0, 0.0, size=(1.2, 0.8, 0.75))
    nightstand = FixtureSpec(2, "nightstand", 1, 2.85, 2.0, 0.0, size=(0.6, 0.45, 0.5))  # 5 cm into the table
    chair = FixtureSpec(3, "chair", 1, 2.0, 2.1, 0.0, size=(0.45, 0.45, 0.9))  # under it
    kept, left, _ = resolve_overlaps([table, nightstand, chair], {1: 3.0}, iter(range(100, 200)).__next__)
    assert [f.id for f in kept] == [1, 2] and [lo.node for lo in left] == [3] and left[0].reason is Reason.OVERLAP
    a, b = (Footprint.of(f).rect for f in kept)
    assert not (a.intersects(b)) and kept[1].size[0] < 0.6


def test_a_sink_splits_the_counter_run_it_is_set_into():
    counter = FixtureSpec(1, "kitchencounter", 1, 2.0, 0.4, 0.0, size=(3.0, 0.7, 0.9))
    sink = FixtureSpec(2, "sink", 1, 2.0, 0.4, 0.0, size=(0.8, 0.6, 0.9))
    kept, left, pieces = resolve_overlaps([counter, sink], {1: 5.0}, iter(range(100, 200)).__next__)
    assert not left and pieces == {1: [1, 100]}
    rects = [Footprint.of(f).rect for f in kept]
    assert all(not r.intersects(s) for i, r in enumerate(rects) for s in rects[i + 1 :])
    assert sum(f.size[0] for f in kept if f.class_name == "kitchencounter") == pytest.approx(2.2, abs=0.01)


def _corner_dishwasher(with_fridge: bool, nightstand_x: float | None = None):
    """A dishwasher 0.9 m from the kitchen's left wall, hinged on its left edge as drawn; with
    `with_fridge`, a fridge on that wall closes the gap above the open door into a pocket; a
    nightstand at `nightstand_x` stands beyond the door's other edge, level with the open leaf's tip."""
    d = SceneDraft("corner_dishwasher", rooms=[("kitchen", 4.0, 4.0)])
    dishwasher = d.add_fixture("dishwasher", 1.25, 0.35, FACING["+y"])
    if with_fridge:
        d.add_fixture("fridge", 0.45, 1.75, FACING["+x"])
    if nightstand_x is not None:
        d.add_fixture("nightstand", nightstand_x, 1.16, FACING["-x"])
    d.place_robot(3.0, 3.0)
    return d.finish(), dishwasher


def _door_floor(scene, node):
    world, grid = World.from_spec(scene), GridConfig()
    return door_floor(world, node, house_floor(OccupancyGrid(world, grid)), GeneratorConfig(), grid)


def test_a_door_that_opened_walls_a_pocket_in_is_hung_on_its_other_edge():
    scene, dishwasher = _corner_dishwasher(with_fridge=True)
    before = _door_floor(scene, dishwasher)
    assert before.front_joined and before.pocket_area > POCKET_AREA and not before.workable
    assert hang_doors_clear_of_pockets(scene) == [dishwasher]
    assert next(f for f in scene.fixtures if f.id == dishwasher).mirrored
    assert _door_floor(scene, dishwasher).workable


def test_a_door_is_not_re_hung_where_the_pull_would_end_boxed_in():
    """Hung on its other edge the corner dishwasher's door would cut no pocket, but the robot would
    end the pull squeezed between the open leaf and a nightstand: it keeps its hinge. With the
    nightstand 20 cm further off, the same door is re-hung."""
    scene, dishwasher = _corner_dishwasher(with_fridge=True, nightstand_x=2.3)
    assert hang_doors_clear_of_pockets(scene) == []
    scene, dishwasher = _corner_dishwasher(with_fridge=True, nightstand_x=2.5)
    assert hang_doors_clear_of_pockets(scene) == [dishwasher]


def test_a_door_with_open_floor_beside_it_keeps_its_hinge():
    scene, dishwasher = _corner_dishwasher(with_fridge=False)
    assert _door_floor(scene, dishwasher).workable
    assert hang_doors_clear_of_pockets(scene) == []
    assert not next(f for f in scene.fixtures if f.id == dishwasher).mirrored


# ---- the real apartments (skip without the data) ----------------------------------------------


@pytest.fixture(scope="module")
def apartments(virtualhome_data):
    from embodied.virtualhome.importer import cached_apartment

    return [cached_apartment(str(virtualhome_data), n) for n in range(1, 8)]


def test_every_apartment_imports_and_accounts_for_every_node(apartments):
    for apt in apartments:
        imported, left = apt.imported_ids(), {lo.node for lo in apt.left_out}
        assert not imported & left
        floors = {t for r in apt.scene.rooms for t in [r.floor_id]}
        others = {n.id for n in apt.graph.nodes.values() if n.class_name == "floor"} - floors
        assert set(apt.graph.nodes) - imported - left <= others | {lo.node for lo in apt.left_out}, apt.scene.name
        assert {f.class_name for f in apt.scene.fixtures} >= {"fridge"} or apt.scene.name == "TestScene6"


def test_import_is_deterministic(virtualhome_data):
    from embodied.virtualhome.importer import import_apartment

    assert scene_fingerprint(import_apartment(virtualhome_data, 2).scene) == scene_fingerprint(import_apartment(virtualhome_data, 2).scene)


@pytest.mark.parametrize("number", [1, 5, 6])
def test_apartment_settles_and_reads_back_its_edges(apartments, number):
    from embodied.virtualhome.check import check_apartment

    check = check_apartment(apartments[number - 1])
    assert check.stable and check.props > 20
    assert check.settled_fraction >= 0.98, check.unsettled
    assert check.relation_agreement >= 0.95, check.relations_missed


def test_props_sit_where_the_arm_reaches(apartments):
    from shapely.geometry import Point

    from embodied.scene.regions import region_frame
    from embodied.virtualhome.props import MAX_SUPPORT_Z, REACH_RADIUS, standing_floor

    for apt in apartments:
        floor = standing_floor(apt.scene)
        for p in apt.scene.props:
            assert region_frame(apt.scene, p.host_id, p.region).support_z <= MAX_SUPPORT_Z
            assert floor.distance(Point(p.position[:2])) <= REACH_RADIUS + 1e-9
