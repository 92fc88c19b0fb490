"""Captioned MP4 rollouts: a frame hook that renders a camera every few control steps.

Attach a `VideoRecorder` to a skill controller's `frame_hooks`; the caption passed to the hook
(the current action, then any failure sentence) is drawn on each frame. Written with
imageio-ffmpeg (H.264). Given a `path`, frames stream to the encoder as they are rendered, so
long episodes need no memory for frames; without one they are buffered until `save(path)`.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import imageio.v2 as imageio
import mujoco
import numpy as np
from PIL import Image, ImageDraw, ImageFont

from embodied.render.renderer import RenderConfig, SceneRenderer


class VideoRecorder:
    """Collects frames from `camera` at `fps` of simulated time; `save()` writes the MP4."""

    def __init__(
        self,
        model: mujoco.MjModel,
        camera: str = "follow",
        fps: int = 15,
        config: RenderConfig | None = None,
        control_dt: float = 0.02,
        max_frames: int = 20000,
        path: Path | str | None = None,
    ):
        self.renderer = SceneRenderer(model, config or RenderConfig(640, 480))
        self.camera = camera
        self.fps = fps
        self.every = max(1, int(round(1.0 / (fps * control_dt))))
        self.frames: list[np.ndarray] = []
        self.frame_count = 0
        self.max_frames = max_frames
        self.path = Path(path) if path is not None else None
        self._writer = None
        self._count = 0
        self.note = ""  # extra line (e.g. the last failure sentence)
        self._font = ImageFont.load_default()

    def __call__(self, world, caption: str) -> None:
        self._count += 1
        if self._count % self.every:
            return
        self.add_frame(world.data, caption)

    def add_frame(self, data: mujoco.MjData, caption: str, repeat: int = 1) -> None:
        if self.frame_count >= self.max_frames:
            return
        frame = self._captioned(self.renderer.render(data, self.camera), caption)
        self.frame_count += repeat
        if self.path is None:
            self.frames.extend([frame] * repeat)
            return
        if self._writer is None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._writer = imageio.get_writer(self.path, fps=self.fps, macro_block_size=1, codec="libx264", quality=6)
        for _ in range(repeat):
            self._writer.append_data(frame)

    def _captioned(self, frame: np.ndarray, caption: str) -> np.ndarray:
        lines = [ln for text in (caption, self.note) if text for ln in textwrap.wrap(text, 90)]
        if not lines:
            return frame
        img = Image.fromarray(frame)
        draw = ImageDraw.Draw(img)
        h = 14 * len(lines) + 8
        draw.rectangle((0, 0, img.width, h), fill=(0, 0, 0))
        for i, line in enumerate(lines):
            color = (255, 120, 110) if self.note and line in textwrap.wrap(self.note, 90) else (255, 255, 255)
            draw.text((6, 4 + 14 * i), line, fill=color, font=self._font)
        return np.asarray(img)

    def save(self, path: Path | None = None) -> Path | None:
        """Finish the MP4 and return its path (None when no frame was recorded)."""
        if self._writer is not None:
            self._writer.close()
            self._writer = None
            return self.path
        path = path or self.path
        if not self.frames or path is None:
            return None
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        imageio.mimwrite(path, self.frames, fps=self.fps, macro_block_size=1, codec="libx264", quality=6)
        return path

    def close(self) -> None:
        if self._writer is not None:
            self._writer.close()
            self._writer = None
        self.renderer.close()
