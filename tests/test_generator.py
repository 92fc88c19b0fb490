"""The procedural house generator: determinism, structure and declared relations."""

import dataclasses
import math

import pytest

from embodied.scene.catalog import fixture_class
from embodied.scene.generator import generate_house
from embodied.scene.regions import fixture_footprint
from embodied.scene.validate import MIN_DOORWAY_WIDTH, validate_scene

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
