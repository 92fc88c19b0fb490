"""Offscreen rendering: camera images, presets and the labelled floor plan."""

import imageio.v3 as iio
import numpy as np
import pytest

from embodied.physics.world import World
from embodied.render.floorplan import render_floor_plan
from embodied.render.renderer import PRESETS, RenderConfig, SceneRenderer, apply_preset
from embodied.scene.generator import generate_house

pytestmark = pytest.mark.slow  # physics throughout: the quick tier (-m 'not slow') leaves it out


@pytest.fixture(scope="module")
def world() -> World:
    return World.from_spec(generate_house(0))


@pytest.mark.parametrize("camera", ["follow", "overview", "robot/head", "robot/wrist"])
def test_camera_images(world, camera):
    with SceneRenderer(world.model, RenderConfig(160, 120)) as r:
        img = r.render(world.data, camera)
    assert img.shape == (120, 160, 3) and img.dtype == np.uint8
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 1  # not a blank frame (a robot camera may face a bare wall)
    if not camera.startswith("robot/"):
        assert img.std() > 5  # the scene cameras see the house


def test_unknown_camera_names_the_valid_ones(world):
    with SceneRenderer(world.model, RenderConfig(64, 48)) as r, pytest.raises(ValueError, match="valid cameras: .*follow"):
        r.render(world.data, "nope")


@pytest.mark.parametrize("preset", sorted(PRESETS))
def test_presets(world, preset):
    apply_preset(world.model, preset)
    assert bool(world.model.light_castshadow.all()) == PRESETS[preset].shadows
    assert world.model.vis.quality.offsamples == PRESETS[preset].offsamples
    with pytest.raises(ValueError, match="valid presets"):
        apply_preset(world.model, "cinematic")
    apply_preset(world.model, "fast")


def test_floor_plan_png(world, tmp_path):
    out = render_floor_plan(world.scene, world.data, tmp_path / "plan.png")
    img = iio.imread(out)
    assert img.shape[0] > 200 and img.shape[1] > 200
