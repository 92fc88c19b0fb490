"""Offscreen rendering: camera images, labelled floor plans and captioned videos."""

from embodied.render.renderer import PRESETS, RenderConfig, SceneRenderer, apply_preset

__all__ = ["PRESETS", "RenderConfig", "SceneRenderer", "apply_preset"]
