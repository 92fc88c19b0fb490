"""A labelled top-down floor plan: an orthographic render with room, fixture, door, prop and robot labels.

Labels are placed inside the image and apart from each other (`place_labels`): an appliance
standing on its host (a TV on its stand) gets its own line instead of printing over the host's.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from embodied.render.renderer import RenderConfig, SceneRenderer  # noqa: E402
from embodied.scene.builder import CompiledScene  # noqa: E402

PIXELS_PER_METRE = 90
POINT_PX = 100 / 72  # pixels per typographic point at the figure's 100 dpi


@dataclass(frozen=True)
class Label:
    """A text to draw near pixel (u, v) of the plan, at `size` points."""

    text: str
    u: float
    v: float
    size: float

    def box(self, u: float, v: float) -> tuple[float, float, float, float]:
        """(left, top, right, bottom) in pixels of the text centred on (u, v), its padding included."""
        half_w = 0.5 * (0.62 * len(self.text) + 0.6) * self.size * POINT_PX
        half_h = 0.5 * 1.5 * self.size * POINT_PX
        return u - half_w, v - half_h, u + half_w, v + half_h


def place_labels(labels: list[Label], width: int, height: int, step: float = 4.0) -> list[tuple[float, float]]:
    """A centre for each label, in order: inside the image, and moved up or down from its anchor
    (nearest first) until it overlaps no label placed before it."""
    placed: list[tuple[float, float, float, float]] = []
    out = []
    for lab in labels:
        left, top, right, bottom = lab.box(0.0, 0.0)
        u = min(max(lab.u, -left), width - right)  # keep the whole text inside the image
        for k in range(400):
            dv = step * ((k + 1) // 2) * (1 if k % 2 else -1)
            v = min(max(lab.v + dv, -top), height - bottom)
            b = lab.box(u, v)
            if not any(b[0] < p[2] and p[0] < b[2] and b[1] < p[3] and p[1] < b[3] for p in placed):
                break
        placed.append(lab.box(u, v))
        out.append((u, v))
    return out


def render_floor_plan(scene: CompiledScene, data: mujoco.MjData, out: Path, preset: str = "fast", label_props: bool = True) -> Path:
    """Write a PNG floor plan of the current state to `out` and return the path."""
    ext = scene.spec.extent()
    model = scene.model
    cam = model.camera("floorplan")
    height_m = float(model.cam_fovy[cam.id])
    width_m = ext.width + 0.4
    h = int(height_m * PIXELS_PER_METRE)
    w = int(width_m * PIXELS_PER_METRE)
    with SceneRenderer(model, RenderConfig(w, h, preset)) as renderer:  # type: ignore[arg-type]
        image = renderer.render(data, "floorplan")
    cx, cy = ext.center

    def to_px(x: float, y: float) -> tuple[float, float]:
        return (w / 2 + (x - cx) * h / height_m, h / 2 - (y - cy) * h / height_m)

    fig = plt.figure(figsize=(w / 100, h / 100), dpi=100)
    ax = fig.add_axes((0, 0, 1, 1))
    ax.imshow(image)
    ax.set_axis_off()
    for room in scene.spec.rooms:
        u, v = to_px(*room.rect.center)
        ax.text(u, v, f"{room.class_name} ({room.id})", ha="center", va="center", fontsize=15, weight="bold", color="black", alpha=0.35)
    box = {"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.8}
    labels: list[tuple[Label, dict]] = []
    for fx in scene.spec.fixtures:
        u, v = to_px(*data.xpos[scene.index.nodes[fx.id].body_id][:2])
        labels.append((Label(f"<{fx.class_name}> ({fx.id})", u, v, 7), {"bbox": box}))
    for d in scene.spec.doorways:
        if d.door_id is not None:
            labels.append((Label(f"<door> ({d.door_id})", *to_px(*d.center), 6), {"bbox": box}))
    bx, by = data.xpos[scene.index.robot.base_body_id][:2]
    yaw = data.qpos[scene.index.robot.joint_qpos_adr["base_yaw"]]
    ru, rv = to_px(bx, by)
    robot_box = {"boxstyle": "round,pad=0.2", "fc": "white", "ec": "tab:blue", "alpha": 0.9}  # readable on dark floors too
    labels.append((Label(f"robot ({scene.index.robot.node_id})", ru, rv + 16, 8), {"bbox": robot_box, "color": "tab:blue"}))
    if label_props:
        for pid, prop in scene.index.props.items():
            u, v = to_px(*data.xpos[prop.body_id][:2])
            ax.plot(u, v, "o", ms=3, color="crimson")
            text = f"{scene.index.nodes[pid].class_name} ({pid})"
            labels.append((Label(text, u + 4 + 0.31 * len(text) * 5.5 * POINT_PX, v - 7, 5.5), {"color": "crimson"}))
    for (lab, style), (u, v) in zip(labels, place_labels([lab for lab, _ in labels], w, h), strict=True):
        ax.text(u, v, lab.text, ha="center", va="center", fontsize=lab.size, **style)
    ax.annotate(
        "",
        xy=(ru + 25 * np.cos(yaw), rv - 25 * np.sin(yaw)),
        xytext=(ru, rv),
        arrowprops={"arrowstyle": "-|>", "color": "tab:blue", "lw": 2},
    )
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return out
