"""Physics -> symbols on hand-built configurations, each settled under physics first."""

import mujoco
import numpy as np
import pytest

from embodied.physics.world import World
from embodied.scene.draft import FACING, SceneDraft


def _settled(draft: SceneDraft, seconds: float = 1.0) -> World:
    world = World.from_spec(draft.finish())
    world.settle(seconds)
    return world


def test_cup_on_table(kitchen_draft):
    cup = kitchen_draft.add_prop("cup", on=kitchen_draft.table)
    s = _settled(kitchen_draft).state()
    assert s.has(cup, "ON", kitchen_draft.table)
    assert s.has(cup, "INSIDE", kitchen_draft.room_id(0))
    assert s.targets(cup, "INSIDE") == [kitchen_draft.room_id(0)]


@pytest.mark.parametrize("state", ["OPEN", "CLOSED"])
def test_cup_in_cabinet(state):
    draft = SceneDraft("cab", rooms=[("kitchen", 4.0, 4.0)])
    cab = draft.add_fixture("kitchencabinet", 2.0, 0.38, FACING["+y"], states={state})
    cup = draft.add_prop("cup", inside=cab)
    draft.place_robot(2.0, 2.5)
    s = _settled(draft).state()
    assert s.has(cup, "INSIDE", cab)
    assert not s.targets(cup, "ON")
    assert state in s.states_of(cab)
    assert ({"OPEN", "CLOSED"} - {state}).isdisjoint(s.states_of(cab))


def test_cup_on_the_floor(kitchen_draft):
    cup = kitchen_draft.add_prop("cup", on=kitchen_draft.table)
    world = World.from_spec(kitchen_draft.finish())
    adr = world.scene.index.props[cup].qpos_adr
    world.data.qpos[adr : adr + 3] = [1.5, 2.5, 0.002]
    mujoco.mj_forward(world.model, world.data)
    world.settle(1.0)
    s = world.state()
    floor = world.scene.spec.rooms[0].floor_id
    assert s.targets(cup, "ON") == [floor]


def test_apple_on_plate_on_table(kitchen_draft):
    plate = kitchen_draft.add_prop("plate", on=kitchen_draft.table)
    apple = kitchen_draft.add_prop("apple", on=plate)
    s = _settled(kitchen_draft).state()
    assert s.has(plate, "ON", kitchen_draft.table)
    assert s.targets(apple, "ON") == [plate]


def test_door_half_open_and_closed():
    draft = SceneDraft("doors", rooms=[("kitchen", 4.0, 4.0), ("livingroom", 4.0, 4.0)], door_between=True, door_states={"CLOSED"})
    world = _settled(draft, 0.2)
    door = world.scene.spec.doorways[0].door_id
    assert "CLOSED" in world.state().states_of(door)
    art = world.scene.index.articulations[door][0]
    world.data.qpos[art.qpos_adr] = 0.5 * (art.closed_q + art.open_q)
    mujoco.mj_forward(world.model, world.data)
    world.settle(0.5)
    assert art.open_fraction(world.data.qpos) == pytest.approx(0.5, abs=0.02)  # friction holds it
    s = world.state()
    assert "OPEN" in s.states_of(door)
    assert {r.id for r in world.scene.spec.rooms} == set(s.targets(door, "INSIDE"))


def test_drawer_interior_moves_with_the_drawer():
    draft = SceneDraft("drawer", rooms=[("bedroom", 4.0, 4.0)])
    ns = draft.add_fixture("nightstand", 2.0, 0.3, FACING["+y"], states={"OPEN"})
    phone = draft.add_prop("cellphone", inside=ns)
    draft.place_robot(2.0, 2.5)
    world = _settled(draft)
    s = world.state()
    assert s.has(phone, "INSIDE", ns) and "OPEN" in s.states_of(ns)
    art = world.scene.index.articulations[ns][0]
    world.data.qpos[art.qpos_adr] = art.closed_q  # shut the drawer (teleport): the phone stays inside
    body = world.scene.index.props[phone]
    world.data.qpos[body.qpos_adr + 1] -= art.open_q - art.closed_q
    mujoco.mj_forward(world.model, world.data)
    world.settle(0.5)
    s = world.state()
    assert s.has(phone, "INSIDE", ns) and "CLOSED" in s.states_of(ns)


@pytest.mark.parametrize("state", ["ON", "OFF"])
def test_switch_state_from_rocker_angle(state):
    draft = SceneDraft("tv", rooms=[("livingroom", 4.0, 4.0)])
    stand = draft.add_fixture("tvstand", 2.0, 0.3, FACING["+y"])
    tv = draft.add_fixture("tv", 2.0, 0.3, FACING["+y"], mounted_on=stand, states={state})
    draft.place_robot(2.0, 2.5)
    world = _settled(draft)
    s = world.state()
    assert state in s.states_of(tv)
    assert s.has(tv, "ON", stand)
    sw = world.scene.index.switches[tv]
    world.data.qpos[sw.qpos_adr] *= -1  # flip the rocker
    mujoco.mj_forward(world.model, world.data)
    world.settle(0.3)
    assert ({"ON", "OFF"} - {state}) <= world.state().states_of(tv)


def test_close_depends_on_distance(kitchen_draft):
    cup = kitchen_draft.add_prop("cup", on=kitchen_draft.table)
    world = _settled(kitchen_draft, 0.2)
    s = world.state()
    assert s.has(s.robot_id, "CLOSE", cup) and s.has(s.robot_id, "CLOSE", kitchen_draft.table)
    kitchen_draft.place_robot(4.5, 3.5)
    far = _settled(kitchen_draft, 0.2).state()
    assert not far.has(far.robot_id, "CLOSE", cup)
    assert far.room_of(far.robot_id) == kitchen_draft.room_id(0)


def test_cup_held_between_the_fingers(kitchen_draft):
    """Pinch a cup in the air: HOLDS from finger contacts, and no support relation."""
    cup = kitchen_draft.add_prop("cup", on=kitchen_draft.table)
    kitchen_draft.place_robot(1.0, 1.0, 0.0, torso_lift=0.4)
    world = World.from_spec(kitchen_draft.finish())
    m, d, idx = world.model, world.data, world.scene.index
    q = idx.robot.joint_qpos_adr
    pose = {
        "shoulder_pan": 0.0,
        "shoulder_lift": 0.0,
        "elbow": 0.0,
        "forearm_roll": 0.0,
        "wrist_pitch": 0.0,
        "wrist_roll": 0.0,
        "left_finger": 0.038,
        "right_finger": 0.038,
    }
    for j, v in pose.items():
        d.qpos[q[j]] = v
        d.ctrl[idx.robot.actuator_ids[j]] = v
    mujoco.mj_forward(m, d)
    site = d.site_xpos[idx.robot.grasp_site_id].copy()
    adr = idx.props[cup].qpos_adr
    d.qpos[adr : adr + 3] = site - [0, 0, 0.05]  # cup frame is at its bottom centre
    d.qpos[adr + 3 : adr + 7] = [1, 0, 0, 0]
    d.ctrl[idx.robot.actuator_ids["left_finger"]] = 0.0
    d.ctrl[idx.robot.actuator_ids["right_finger"]] = 0.0
    mujoco.mj_forward(m, d)
    world.step(500)
    s = world.state()
    assert s.held() == [cup]
    assert not s.targets(cup, "ON")
    assert abs(d.xpos[idx.props[cup].body_id][2] - (site[2] - 0.05)) < 0.02
    # Opening the hand drops it: no longer held.
    d.ctrl[idx.robot.actuator_ids["left_finger"]] = 0.06
    d.ctrl[idx.robot.actuator_ids["right_finger"]] = 0.06
    world.step(400)
    assert world.state().held() == []
    assert np.isfinite(d.qpos).all()


# ---- support faces: every top an object can rest on (issue #15) ------------------------------


def _put(world: World, prop: int, pos, quat=(1.0, 0.0, 0.0, 0.0)) -> None:
    """Teleport a prop (body origin = bottom centre when upright) and recompute the kinematics."""
    adr = world.scene.index.props[prop].qpos_adr
    world.data.qpos[adr : adr + 7] = [*pos, *quat]
    world.data.qvel[world.scene.index.props[prop].dof_adr : world.scene.index.props[prop].dof_adr + 6] = 0.0
    mujoco.mj_forward(world.model, world.data)


def _placement(world: World, prop: int) -> tuple[list[int], list[int]]:
    """(ON targets, INSIDE targets other than rooms) of a prop in the current state."""
    s = world.state()
    rooms = {r.id for r in world.scene.spec.rooms}
    return s.targets(prop, "ON"), [t for t in s.targets(prop, "INSIDE") if t not in rooms]


def _settled_at(draft: SceneDraft, prop: int, pos) -> tuple[World, tuple[list[int], list[int]]]:
    """The draft's world (the robot out of the way) with `prop` put at `pos` and settled, and where it is read to be."""
    draft.place_robot(2.0, 2.8)
    world = World.from_spec(draft.finish())
    _put(world, prop, pos)
    world.settle(1.0)
    return world, _placement(world, prop)


def test_cup_past_the_old_region_edge_reads_on_the_table(kitchen_draft):
    """The table's region stops 2 cm inside its 0.60 m half-width top; a cup centred 1.5 cm past
    the region's edge (5 mm inside the physical edge) rests on the table."""
    cup = kitchen_draft.add_prop("cup", on=kitchen_draft.table)
    world = World.from_spec(kitchen_draft.finish())
    _put(world, cup, (2.5 + 0.58 + 0.015, 2.2, 0.751))
    world.settle(1.0)
    assert _placement(world, cup) == ([kitchen_draft.table], [])


def test_apple_on_a_closed_fridge_reads_on_the_fridge():
    draft = SceneDraft("fridge_top", rooms=[("kitchen", 4.0, 4.0)])
    fridge = draft.add_fixture("fridge", 2.0, 0.45, FACING["+y"], states={"CLOSED"})
    apple = draft.add_prop("apple", inside=fridge)
    _, placement = _settled_at(draft, apple, (2.1, 0.4, 1.751))
    assert placement == ([fridge], [])


def test_cellphone_on_the_microwave_roof_reads_on_the_microwave():
    draft = SceneDraft("microwave_roof", rooms=[("kitchen", 4.0, 4.0)])
    counter = draft.add_fixture("kitchencounter", 2.0, 0.35, FACING["+y"])
    microwave = draft.add_fixture("microwave", 2.0, 0.35, FACING["+y"], mounted_on=counter, states={"CLOSED"})
    phone = draft.add_prop("cellphone", inside=microwave)
    world, placement = _settled_at(draft, phone, (1.95, 0.38, 1.201))
    assert placement == ([microwave], [])
    assert world.state().has(microwave, "ON", counter)


def test_soap_on_the_sink_rim_reads_on_the_sink():
    draft = SceneDraft("sink_rim", rooms=[("bathroom", 4.0, 4.0)])
    sink = draft.add_fixture("sink", 2.0, 0.35, FACING["+y"])
    soap = draft.add_prop("barsoap", inside=sink)
    _, placement = _settled_at(draft, soap, (2.0 - 0.305, 0.35, 0.901))  # on the left rim, 0.19 m wide beside the basin
    assert placement == ([sink], [])


def test_a_prop_held_above_the_table_reads_on_nothing(kitchen_draft):
    """Gravity-compensated 3 cm over the top: no support, however close its footprint is."""
    cup = kitchen_draft.add_prop("cup", on=kitchen_draft.table, at=(0.3, 0.1))
    world = World.from_spec(kitchen_draft.finish())
    world.model.body_gravcomp[world.scene.index.props[cup].body_id] = 1.0
    _put(world, cup, (2.8, 2.3, 0.78))
    world.settle(0.5)
    assert _placement(world, cup) == ([], [])


def test_a_cup_on_its_side_reads_on_the_table(kitchen_draft):
    """Lying on its side and turned 45 degrees about its axis, a cup's world box reaches 1.5 cm
    below the cup: its exact bottom rests on the table."""
    cup = kitchen_draft.add_prop("cup", on=kitchen_draft.table)
    world = World.from_spec(kitchen_draft.finish())
    quat = np.zeros(4)
    mujoco.mju_mulQuat(quat, np.array([np.cos(np.pi / 4), np.sin(np.pi / 4), 0, 0]), np.array([np.cos(np.pi / 8), 0, 0, np.sin(np.pi / 8)]))
    _put(world, cup, (2.5, 2.2 + 0.05, 0.75 + 0.035 + 0.0005), quat)  # the origin sits on the cup's axis, half a length from its end
    world.settle(0.5)
    assert _placement(world, cup) == ([kitchen_draft.table], [])


def test_a_book_hanging_over_the_edge_reads_on_the_table(kitchen_draft):
    """Its centre 1 cm past the table's edge (friction or sleeping keeps it there): its footprint
    still lies on the top it touches."""
    book = kitchen_draft.add_prop("book", on=kitchen_draft.table)
    world = World.from_spec(kitchen_draft.finish())
    _put(world, book, (2.5 + 0.61, 2.2, 0.75))
    assert _placement(world, book) == ([kitchen_draft.table], [])


def test_a_bar_lying_across_the_basin_rim_is_on_the_sink_not_in_it():
    """A flat prop on the rim with its centre 5 mm over the basin is within the basin's margin,
    but its bottom is at the rim's height: it is on the sink."""
    draft = SceneDraft("sink_edge", rooms=[("kitchen", 4.0, 4.0)])
    sink = draft.add_fixture("sink", 2.0, 0.35, FACING["+y"])
    bar = draft.add_prop("candybar", inside=sink)
    draft.place_robot(2.0, 2.8)
    world = World.from_spec(draft.finish())
    _put(world, bar, (2.0 - 0.21 + 0.005, 0.37, 0.8995))  # sunk 0.5 mm into the rim, as resting contacts are
    assert _placement(world, bar) == ([sink], [])


@pytest.mark.slow
def test_readout_bench_quick_is_right_on_every_placement():
    from dataclasses import replace

    from embodied.bench.readout_bench import ReadoutBenchConfig, run_readout_bench

    result = run_readout_bench(replace(ReadoutBenchConfig.quick(), classes=("kitchentable", "microwave")))
    assert result["placements"] >= 40
    assert result["wrong"] == [] and result["wrong_fixtures"] == []
