"""Captioned MP4 rollouts: a frame hook that renders a camera every few control steps.

Attach a `VideoRecorder` to a skill controller's `frame_hooks`; the caption passed to the hook
(the current action, then the step's outcome: green when it succeeded, red when it failed) is
drawn on each frame, and `card` ends the video on a still with the episode's outcome. The
default camera, `SmoothFollow`, looks down steeply on the point between the base and the hand
(so the hand stays in view above an open door) and turns with the base only slowly, instead of
the base-mounted `follow` camera's swing. Written with imageio-ffmpeg (H.264). Given a `path`,
frames stream to the encoder as they are rendered, so long episodes need no memory for frames;
without one they are buffered until `save(path)`.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import imageio.v2 as imageio
import mujoco
import numpy as np
from PIL import Image, ImageDraw, ImageFont

from embodied.render.renderer import RenderConfig, SceneRenderer

OK_COLOR, FAIL_COLOR, TEXT_COLOR = (120, 230, 120), (255, 120, 110), (255, 255, 255)


class SmoothFollow:
    """A free camera over the robot: looks at the middle of its base, its hand and the bodies the
    current action is about (`focus`: the fridge a chicken goes into), from behind the base, tilted
    `elevation` degrees down and far enough back that all of them are in view; it follows with time
    constant `lag` seconds of simulated time, so a turn of the base becomes a slow pan, not a swing."""

    def __init__(self, model: mujoco.MjModel, distance: float = 3.0, elevation: float = -62.0, lag: float = 0.8):
        self.base = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "robot/base")
        self.hand = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "robot/grasp")
        self.cam = mujoco.MjvCamera()
        self.cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        self.cam.distance, self.cam.elevation, self.lag = distance, elevation, lag
        self.near = distance  # m: the closest it comes
        self.fovy = float(model.vis.global_.fovy)  # degrees: a free camera's field of view
        self.focus: tuple[int, ...] = ()  # body ids the current action is about
        self._time: float | None = None

    def _aim(self, data: mujoco.MjData) -> tuple[np.ndarray, float]:
        """(the point to look at, the distance that keeps the base, the hand and the focus in view)."""
        points = np.array([data.xpos[self.base], data.site_xpos[self.hand], *(data.xpos[b] for b in self.focus)])
        centre = points.mean(axis=0)
        spread = float(np.max(np.linalg.norm(points - centre, axis=1)))
        return centre, max(self.near, 1.3 * spread / np.tan(np.radians(0.5 * self.fovy)))

    def update(self, data: mujoco.MjData) -> mujoco.MjvCamera:
        """The camera for this frame, moved towards where it should be by the time since the last one."""
        target, distance = self._aim(data)
        yaw = np.degrees(np.arctan2(data.xmat[self.base][3], data.xmat[self.base][0]))  # the base's heading
        if self._time is None or data.time < self._time:  # the first frame, or the world was reset
            self.cam.lookat[:], self.cam.distance, self.cam.azimuth = target, distance, yaw
        else:
            a = 1.0 - np.exp(-(data.time - self._time) / self.lag)
            self.cam.lookat[:] = self.cam.lookat + a * (target - self.cam.lookat)
            self.cam.distance += a * (distance - self.cam.distance)
            self.cam.azimuth += a * ((yaw - self.cam.azimuth + 180.0) % 360.0 - 180.0)
        self._time = data.time
        return self.cam


class VideoRecorder:
    """Collects frames from `camera` at `fps` of simulated time; `save()` writes the MP4."""

    def __init__(
        self,
        model: mujoco.MjModel,
        camera: str | None = None,
        fps: int = 15,
        config: RenderConfig | None = None,
        control_dt: float = 0.02,
        max_frames: int = 20000,
        path: Path | str | None = None,
    ):
        self.renderer = SceneRenderer(model, config or RenderConfig(640, 480))
        self.camera = camera  # a named camera of the model; None: a `SmoothFollow`
        self.follow = SmoothFollow(model) if camera is None else None
        self.fps = fps
        self.every = max(1, int(round(1.0 / (fps * control_dt))))
        self.frames: list[np.ndarray] = []
        self.frame_count = 0
        self.max_frames = max_frames
        self.path = Path(path) if path is not None else None
        self._writer = None
        self._count = 0
        self.note = ""  # extra line: the step's outcome sentence
        self.note_ok = False  # the note says a step succeeded (green) rather than failed (red)
        self._last: np.ndarray | None = None  # the last rendered frame, for the closing card
        self._font = ImageFont.load_default()

    def __call__(self, world, caption: str) -> None:
        self._count += 1
        if self._count % self.every:
            return
        self.add_frame(world.data, caption)

    def set_focus(self, bodies: tuple[int, ...]) -> None:
        """What the next frames should keep in view besides the robot (the current action's objects)."""
        if self.follow is not None:
            self.follow.focus = tuple(b for b in bodies if b > 0)

    def add_frame(self, data: mujoco.MjData, caption: str, repeat: int = 1) -> None:
        if self.frame_count >= self.max_frames:
            return
        camera = self.follow.update(data) if self.follow is not None else self.camera
        self._last = self.renderer.render(data, camera)
        self._emit(self._captioned(self._last, caption), repeat)

    def card(self, lines: list[str], ok: bool, seconds: float = 3.0) -> None:
        """End on a still: the last frame dimmed, `lines` (the episode's outcome) over it."""
        if self._last is None or self.frame_count >= self.max_frames:
            return
        img = Image.fromarray((self._last * 0.35).astype(np.uint8))
        draw = ImageDraw.Draw(img)
        wrapped = [w for line in lines for w in (textwrap.wrap(line, 80) or [""])]
        top = max(10, img.height // 2 - 8 * len(wrapped))
        for i, line in enumerate(wrapped):
            color = (OK_COLOR if ok else FAIL_COLOR) if i == 0 else TEXT_COLOR
            draw.text((20, top + 16 * i), line, fill=color, font=self._font)
        self._emit(np.asarray(img), max(1, int(round(seconds * self.fps))))

    def _emit(self, frame: np.ndarray, repeat: int) -> None:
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
        noted = set(textwrap.wrap(self.note, 90)) if self.note else set()
        for i, line in enumerate(lines):
            color = (OK_COLOR if self.note_ok else FAIL_COLOR) if line in noted else TEXT_COLOR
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
