"""Generated houses settle, stay finite, and read back exactly the relations they declare."""

import dataclasses

import pytest

from embodied.physics.world import World
from embodied.scene.builder import PhysicsConfig, build_scene
from embodied.scene.generator import generate_house
from embodied.state.declared import declared_state
from embodied.state.symbolic import agreement, disagreements

pytestmark = pytest.mark.slow  # physics throughout: the quick tier (-m 'not slow') leaves it out


@pytest.mark.parametrize("seed", [0, 1, 2, 5])
@pytest.mark.parametrize("sleep", [True, False])
def test_house_settles_and_agrees(seed, sleep):
    spec = generate_house(seed)
    world = World(build_scene(spec, dataclasses.replace(PhysicsConfig(), sleep=sleep)))
    report = world.settle(2.0)
    assert report.finite
    assert report.max_drift <= 0.01
    assert report.max_penetration <= 0.005
    declared, observed = declared_state(spec), world.state()
    assert agreement(declared, observed) == 1.0, disagreements(declared, observed)


def test_same_seed_same_physics():
    a, b = World.from_spec(generate_house(4)), World.from_spec(generate_house(4))
    a.step(300)
    b.step(300)
    assert (a.data.qpos == b.data.qpos).all()


def test_reset_restores_the_initial_state():
    world = World.from_spec(generate_house(2))
    before = world.data.qpos.copy()
    world.data.qpos[world.scene.index.robot.joint_qpos_adr["base_x"]] += 0.5
    world.step(50)
    world.reset()
    assert (world.data.qpos == before).all() and world.time == 0.0
