"""The procedural house generator: determinism, structure and declared relations."""

import dataclasses
import math

import numpy as np
import pytest

from embodied.scene.builder import build_scene
from embodied.scene.catalog import FIXTURE_CLASSES, fixture_class, prop_class
from embodied.scene.draft import SceneDraft
from embodied.scene.generator import GeneratorConfig, generate_house
from embodied.scene.placement import free_spot
from embodied.scene.regions import (
    OPEN_FRACTION_INITIAL,
    fixture_footprint,
    front_zone,
    open_leaves,
    region_frame,
    region_names,
    room_door_leaf,
)
from embodied.scene.validate import MAX_GRASP_WIDTH, MIN_DOORWAY_WIDTH, validate_scene

SEEDS = range(8)


def test_same_seed_same_house():
    assert dataclasses.asdict(generate_house(3)) == dataclasses.asdict(generate_house(3))
    assert dataclasses.asdict(generate_house(3)) != dataclasses.asdict(generate_house(4))


@pytest.mark.parametrize("seed", SEEDS)
def test_house_structure(seed):
    spec = generate_house(seed)
    validate_scene(spec)
    assert 3 <= len(spec.rooms) <= 6
    assert {"kitchen", "livingroom"} <= {r.class_name for r in spec.rooms}
    assert all(d.width >= MIN_DOORWAY_WIDTH for d in spec.doorways)
    assert len(spec.doorways) >= len(spec.rooms) - 1
    floor = [f for f in spec.fixtures if f.mounted_on is None]
    for i, a in enumerate(floor):
        for b in floor[i + 1 :]:
            assert fixture_footprint(a).intersection(fixture_footprint(b)).area < 1e-6
    closed_containers = {f.id for f in spec.fixtures if "CLOSED" in f.states}
    assert any(p.relation == "INSIDE" and p.host_id in closed_containers for p in spec.props)
    assert any(p.relation == "ON" for p in spec.props)
    assert any(f.mounted_on is not None for f in spec.fixtures)
    for f in spec.fixtures:
        states = fixture_class(f.class_name).states
        assert set(f.states) <= set(states)
    assert spec.room(spec.robot.room_id).rect.contains(spec.robot.x, spec.robot.y)


def test_rooms_are_connected_through_doorways():
    for seed in SEEDS:
        spec = generate_house(seed)
        reached, frontier = {spec.rooms[0].id}, [spec.rooms[0].id]
        while frontier:
            room = frontier.pop()
            for a, b in (d.rooms for d in spec.doorways):
                for here, there in ((a, b), (b, a)):
                    if here == room and there not in reached:
                        reached.add(there)
                        frontier.append(there)
        assert reached == {r.id for r in spec.rooms}


def test_initial_states_vary_across_seeds():
    seen = set()
    for seed in SEEDS:
        spec = generate_house(seed)
        seen |= {s for f in spec.fixtures for s in f.states}
        seen |= {s for p in spec.props for s in p.states}
    assert {"OPEN", "CLOSED", "ON", "OFF", "CLEAN", "DIRTY"} <= seen


def test_fixtures_face_into_their_room():
    spec = generate_house(1)
    for f in spec.fixtures:
        if f.mounted_on is not None or fixture_class(f.class_name).placement != "wall":
            continue
        front = (f.x - math.sin(f.yaw) * 0.6, f.y + math.cos(f.yaw) * 0.6)
        assert spec.room(f.room_id).rect.contains(*front)


def test_spec_exports_a_virtualhome_graph():
    from embodied.state.declared import scene_graph

    spec = generate_house(0)
    g = scene_graph(spec)
    ids = {n["id"] for n in g["nodes"]}
    assert ids == set(spec.node_ids())
    by_id = {n["id"]: n for n in g["nodes"]}
    for p in spec.props:
        box = by_id[p.id]["bounding_box"]
        assert abs(box["center"][2] - box["size"][2] / 2 - p.position[2]) < 1e-9
        assert {"from_id": p.id, "to_id": p.host_id, "relation_type": p.relation} in g["edges"]
    fridge = next(f for f in spec.fixtures if f.class_name == "fridge")
    assert set(by_id[fridge.id]["properties"]) >= {"CAN_OPEN", "CONTAINERS"}
    assert set(by_id[fridge.id]["states"]) & {"OPEN", "CLOSED"}


def _panel_midpoint(compiled, door_id: int):
    data = compiled.make_data()
    return data.geom_xpos[compiled.model.geom(f"door_{door_id}/door/panel").id][:2]


@pytest.mark.parametrize("side", ["right", "left"])
@pytest.mark.parametrize("into", [0, 1])
def test_room_door_opens_where_the_spec_says(into, side):
    """The built leaf stands where `room_door_leaf` draws it: in the room it opens into, hinged on
    the named edge (seen from that room, the hinge of a "right" door is on the right)."""
    draft = SceneDraft("doors", rooms=[("kitchen", 4.0, 4.0), ("bedroom", 4.0, 4.0)], door_between=True)
    draft.place_robot(1.0, 1.0, 0.0)
    spec = draft.finish()
    doorway = spec.doorways[0]
    doorway.opens_into, doorway.hinge_side = doorway.rooms[into], side
    room = spec.room(doorway.opens_into).rect
    leaf = room_door_leaf(doorway, room.center)
    mid = _panel_midpoint(build_scene(spec), doorway.door_id)
    assert math.dist(mid, leaf.interpolate(0.5, normalized=True).coords[0]) < 0.03
    assert room.contains(*mid)
    hinge = np.array(leaf.coords[0]) - np.array(doorway.center)
    facing = np.array(doorway.center) - np.array(room.center)  # looking from the room at the door
    right = np.cross(np.append(facing, 0.0), [0.0, 0.0, 1.0])[:2]
    assert (float(np.dot(hinge, right)) > 0) == (side == "right")


@pytest.mark.parametrize("seed", [12, 17])
def test_generated_doors_open_out_of_the_way(seed):
    """Each room door is hung so that, open, its leaf (as built) keeps clear of every fixture's
    approach zone. In these houses the default hanging blocked a dishwasher, or a passage."""
    spec = generate_house(seed)
    for d in spec.doorways:
        d.door_states = {"OPEN"}  # as tasks start them
    compiled = build_scene(spec)
    zones = [front_zone(fx, 0.6) for fx in spec.fixtures if fx.mounted_on is None and fixture_class(fx.class_name).placement != "center"]
    for d in spec.doorways:
        if d.door_id is None:
            continue
        leaf = room_door_leaf(d, spec.room(d.opens_into).rect.center)
        assert math.dist(_panel_midpoint(compiled, d.door_id), leaf.interpolate(0.5, normalized=True).coords[0]) < 0.03
        assert all(leaf.intersection(z).length < 1e-6 for z in zones), d


HINGED = [n for n, c in FIXTURE_CLASSES.items() if any(a.joint == "hinge" for a in c.geometry().articulations)]


@pytest.mark.parametrize("class_name", HINGED)
def test_mirrored_fixture_door_hinges_on_the_other_edge_and_opens_outwards(class_name):
    """A mirrored fixture's door, built and opened, stands where `open_leaves` draws it: hinged on
    the other edge, swung out of the front (+y) into the room."""
    for mirrored in (False, True):
        draft = SceneDraft("mirror", rooms=[("kitchen", 5.0, 5.0)])
        fx = draft.add_fixture(class_name, 2.5, 2.5, states={"OPEN"})
        draft.place_robot(1.0, 1.0, 0.0)
        spec = draft.finish()
        spec.fixture(fx).mirrored = mirrored
        compiled = build_scene(spec)
        data = compiled.make_data()
        art = compiled.index.articulations[fx][0]
        (leaf,) = open_leaves(spec.fixture(fx))
        hinge, tip = np.array(leaf.coords[0]), np.array(leaf.coords[1])
        assert (hinge[0] > 2.5) == mirrored  # the class hinges its doors on the local -x edge
        assert tip[1] > hinge[1] + 0.3  # swung out of the front
        panel = data.geom_xpos[compiled.model.geom(f"{class_name}_{fx}/door/panel").id][:2]
        assert math.dist(panel, 0.5 * (hinge + tip)) < 0.03
        assert art.open_fraction(data.qpos) == pytest.approx(OPEN_FRACTION_INITIAL, abs=0.02)


def _interior_cases() -> list[tuple[str, str]]:
    """(prop class, host class) for every prop that may go inside a fixture with a non-drawer interior."""
    from embodied.scene.catalog import PROP_CLASSES

    hosts = {}
    for name in FIXTURE_CLASSES:
        d = SceneDraft("probe", rooms=[("kitchen", 4.0, 4.0)])
        fid = d.add_fixture(name, 2.0, 2.0)
        spec = d.finish()
        if any(k == "interior" and n != "drawer" for n, k in region_names(spec, fid)):
            hosts[name] = True
    return [(p.name, h) for p in PROP_CLASSES.values() for h in p.hosts if h in hosts and min(p.half_xy) * 2 <= MAX_GRASP_WIDTH]


@pytest.mark.parametrize(("prop", "host"), _interior_cases())
def test_props_inside_furniture_face_the_opening_with_a_side_the_gripper_spans(prop, host):
    """A prop inside a cabinet or on a shelf is grasped from the front, across the opening: the
    placement turns it so that side fits between the fingers, whatever the random draw."""
    d = SceneDraft("inside", rooms=[("kitchen", 4.0, 4.0)])
    fid = d.add_fixture(host, 2.0, 2.0)
    spec = d.finish()
    for name, kind in region_names(spec, fid):
        if kind != "interior" or name == "drawer":
            continue
        frame = region_frame(spec, fid, name)
        for seed in range(8):
            spot = free_spot(spec, frame, prop_class(prop), np.random.default_rng(seed))
            if spot is None:
                continue
            turn = abs(math.remainder(spot[2] - frame.yaw, math.pi)) > 0.1
            across = prop_class(prop).half_xy[1 if turn else 0]
            assert 2 * across <= MAX_GRASP_WIDTH + 1e-9, (name, seed, spot)


@pytest.mark.parametrize("seed", [*SEEDS, 12, 19])
def test_open_fixture_doors_leave_the_neighbours_fronts_free(seed):
    """A hinged fixture door opened as far as tasks open it never walls off where the robot works
    at another fixture (two fixtures at right angles in a corner used to)."""
    cfg = GeneratorConfig()
    scene = generate_house(seed)
    floor = [f for f in scene.fixtures if f.mounted_on is None]
    for f in floor:
        for other in floor:
            if other.id == f.id:
                continue
            if fixture_class(other.class_name).placement == "center":
                foot = fixture_footprint(other)
                zone = foot.buffer(cfg.approach_depth, join_style=2).difference(foot)
            else:
                zone = front_zone(other, cfg.approach_depth)
            covered = sum(leaf.buffer(cfg.leaf_clearance).intersection(zone).area for leaf in open_leaves(f, cfg.task_open_fraction))
            assert covered <= cfg.hinge_conflict_area, (f.class_name, f.id, other.class_name, other.id, covered)


@pytest.mark.parametrize("cabinet_x, mirrored, crowded", [(1.27, False, True), (0.3, False, False), (1.27, True, False)])
def test_a_door_that_cuts_off_its_own_front_is_caught(cabinet_x, mirrored, crowded):
    """A dishwasher on the east wall whose door, swung open, leaves only a pocket between itself
    and a cabinet on the north wall (house 106 of the previous generator). Moving the cabinet
    away, or hanging the door on the other edge, gives the robot floor in front again."""
    from shapely.geometry import box
    from shapely.ops import unary_union

    from embodied.scene.generator import _House
    from embodied.scene.spec import FixtureSpec

    cfg = GeneratorConfig()
    house = _House(np.random.default_rng(0), cfg, 0)
    dishwasher = FixtureSpec(id=2, class_name="dishwasher", room_id=1, x=2.7, y=1.5, yaw=math.pi / 2, mirrored=mirrored)
    cabinet = box(cabinet_x, 1.77, cabinet_x + 0.8, 2.4)  # footprint on the north wall
    obstacles = unary_union([fixture_footprint(dishwasher), cabinet]).buffer(cfg.robot_radius)
    house.free = box(-2.0, -1.0, 3.0, 2.4).buffer(-cfg.robot_radius).difference(obstacles)
    assert house.front_is_crowded(dishwasher) is crowded


@pytest.mark.parametrize("counter, mirrored, walled_in", [(True, False, True), (False, False, False), (True, True, False)])
def test_a_door_that_walls_in_the_robot_pulling_it_is_caught(counter, mirrored, walled_in):
    """A fridge on the south wall hinged on its west edge, a counter on the west wall beside it:
    pulled open, the door leaves the robot in the gap between its leaf, the wall and the
    counter. Without the counter, or hinged on the east edge, the robot stands in the open room."""
    from shapely.geometry import box
    from shapely.ops import unary_union

    from embodied.scene.generator import _House
    from embodied.scene.spec import FixtureSpec

    cfg = GeneratorConfig()
    house = _House(np.random.default_rng(0), cfg, 0)
    fridge = FixtureSpec(id=2, class_name="fridge", room_id=1, x=6.03, y=0.41, yaw=0.0, mirrored=mirrored)
    feet = [fixture_footprint(fridge)] + ([box(4.5, 1.91, 5.70, 2.67)] if counter else [])
    house.free = box(4.5, 0.05, 8.9, 4.3).buffer(-cfg.robot_radius).difference(unary_union(feet).buffer(cfg.robot_radius))
    assert house.pull_walls_in(fridge) is walled_in


@pytest.mark.parametrize("stove_x, fridge_y, walled_in", [(2.30, 1.13, True), (None, 1.13, False), (2.30, 2.60, False)])
def test_a_door_pulled_open_along_a_wall_that_pins_the_robot_is_caught(stove_x, fridge_y, walled_in):
    """A fridge on the east wall of a kitchen, hinged on its south edge near the south wall, a
    stove on that wall: pulled open, the door lies along the wall, too close to it for the base's
    usual stand, and the base ends squeezed between leaf and wall with the stove closing the way
    round the tip (walled in, in house 1018 and fresh house 172010760; the fridge stuck part-way,
    in house 15). Without the stove the base walks out round the tip; with the fridge further
    north it stands in the open room."""
    from shapely.geometry import box
    from shapely.ops import unary_union

    from embodied.scene.generator import _House
    from embodied.scene.spec import FixtureSpec

    cfg = GeneratorConfig()
    house = _House(np.random.default_rng(0), cfg, 0)
    fridge = FixtureSpec(id=2, class_name="fridge", room_id=1, x=4.06, y=fridge_y, yaw=math.pi / 2)
    feet = [fixture_footprint(fridge)] + ([box(stove_x - 0.38, 0.06, stove_x + 0.38, 0.71)] if stove_x else [])
    room = box(0.05, 0.05, 4.42, 4.48)
    house.free = room.buffer(-cfg.robot_radius).difference(unary_union(feet).buffer(cfg.robot_radius))
    s = cfg.squeeze_radius
    house.free_squeezed = room.buffer(-s).difference(unary_union(feet).buffer(s))
    assert house.pull_walls_in(fridge) is walled_in


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1001, 1016])  # training houses whose open fixture doors walled fixtures off
def test_an_open_fixture_door_leaves_every_fixture_reachable(seed):
    """With the room doors open and any one floor fixture's doors open as far as OPEN opens them,
    the base can still drive to every floor fixture, that one included (the skills' own grid and
    approach poses, not the generator's floor polygons). Before the rule, a fridge door opened in
    house 1001 and a bathroom cabinet's in house 1016 cut the robot off from the rest of the
    house."""
    from embodied.physics.world import World
    from embodied.tasks.spec import StateEdit, apply_edits
    from skills.executor import SkillExecutor
    from skills.locomotion import node_bounds
    from skills.navigation import approach_poses, can_dock_from, reachable_region

    house = generate_house(seed)
    doors = tuple(StateEdit(d.door_id, "OPEN") for d in house.doorways if d.door_id is not None)
    floor = [f for f in house.fixtures if f.mounted_on is None]
    cut_off = []
    for fx in (f for f in floor if open_leaves(f)):
        ctx = SkillExecutor(World.from_spec(apply_edits(house, (*doors, StateEdit(fx.id, "OPEN"))))).ctx
        grid, here = ctx.grid(), ctx.base_pose()
        region = reachable_region(grid, here.xy, ctx.config.nav, here.yaw)
        for other in floor:
            lo, hi = node_bounds(ctx, other.id)
            if not any(can_dock_from(region, grid, p) for p in approach_poses(grid, lo[:2], hi[:2], ctx.config.nav, here)):
                cut_off.append(f"{other.class_name} {other.id} with {fx.class_name} {fx.id} open")
    assert not cut_off, cut_off


@pytest.mark.slow
def test_the_robot_walks_to_each_fixture_of_training_house_5_with_its_doors_open():
    """As tasks start (room doors open, a fixture's doors open), WALK reaches that fixture. Before
    the own-front rule of `leaves_cut_off`, house 5's stove door, opened beside a room door's
    leaf, left its front a pocket the base collided its way into; a kitchen cabinet in a fresh
    house the same, where WALK found no path."""
    from embodied.physics.world import World
    from embodied.tasks.spec import StateEdit, apply_edits
    from skills.actions import Action
    from skills.executor import SkillExecutor

    house = generate_house(5)
    doors = tuple(StateEdit(d.door_id, "OPEN") for d in house.doorways if d.door_id is not None)
    failed = []
    for fx in (f for f in house.fixtures if f.mounted_on is None and open_leaves(f)):
        world = World.from_spec(apply_edits(house, (*doors, StateEdit(fx.id, "OPEN"))))
        world.settle(0.3)
        result = SkillExecutor(world).execute(Action("WALK", (fx.id,)))
        if not result.success:
            failed.append(result.message)
    assert not failed, failed
