"""Offscreen RGB rendering of named cameras with a fast (default) or quality preset.

Set `MUJOCO_GL=egl` for headless machines (`embodied.render` does so unless it is already set).
The fast preset turns off shadows and multisampling and draws coarser primitives: on a CPU-only
machine (Mesa llvmpipe) that is the difference between a few and over a hundred frames per second
at 640x480 (see BENCHMARKS.md). The preset changes only the model's visual options.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Literal

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

Preset = Literal["fast", "quality"]


@dataclass(frozen=True)
class RenderConfig:
    width: int = 640
    height: int = 480
    preset: Preset = "fast"


@dataclass(frozen=True)
class PresetSettings:
    """Render quality knobs. `numquads` subdivides box faces, slices/stacks round shapes."""

    shadows: bool
    offsamples: int
    shadowsize: int
    numquads: int
    numslices: int
    numstacks: int


PRESETS: dict[str, PresetSettings] = {
    "fast": PresetSettings(shadows=False, offsamples=0, shadowsize=0, numquads=1, numslices=12, numstacks=8),
    "quality": PresetSettings(shadows=True, offsamples=4, shadowsize=4096, numquads=4, numslices=28, numstacks=16),
}


def apply_preset(model: mujoco.MjModel, preset: Preset) -> None:
    """Set the visual options of `model` for `preset` (only rendering fields are touched)."""
    if preset not in PRESETS:
        raise ValueError(f"unknown render preset '{preset}'; valid presets: {', '.join(PRESETS)}")
    s = PRESETS[preset]
    model.vis.quality.offsamples = s.offsamples
    model.vis.quality.shadowsize = s.shadowsize
    model.vis.quality.numquads = s.numquads
    model.vis.quality.numslices = s.numslices
    model.vis.quality.numstacks = s.numstacks
    model.light_castshadow[:] = s.shadows


class SceneRenderer:
    """Renders cameras of one model into (height, width, 3) uint8 arrays."""

    def __init__(self, model: mujoco.MjModel, config: RenderConfig | None = None):
        self.config = config or RenderConfig()
        apply_preset(model, self.config.preset)
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, self.config.width)
        model.vis.global_.offheight = max(model.vis.global_.offheight, self.config.height)
        self.model = model
        self._renderer = mujoco.Renderer(model, self.config.height, self.config.width)
        self._option = mujoco.MjvOption()

    def camera_names(self) -> list[str]:
        return [self.model.camera(i).name for i in range(self.model.ncam)]

    def render(self, data: mujoco.MjData, camera: str | int | mujoco.MjvCamera) -> np.ndarray:
        """RGB image from a named camera, a camera id or a free `MjvCamera`."""
        if isinstance(camera, str) and mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_CAMERA, camera) < 0:
            raise ValueError(f"unknown camera '{camera}'; valid cameras: {', '.join(self.camera_names())}")
        self._renderer.update_scene(data, camera=camera, scene_option=self._option)
        return self._renderer.render()

    def close(self) -> None:
        self._renderer.close()

    def __enter__(self) -> SceneRenderer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
