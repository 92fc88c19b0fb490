"""A labelled top-down floor plan: an orthographic render with room, fixture and prop labels."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from embodied.render.renderer import RenderConfig, SceneRenderer  # noqa: E402
from embodied.scene.builder import CompiledScene  # noqa: E402

PIXELS_PER_METRE = 90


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
    box = {"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.75}
    for fx in scene.spec.fixtures:
        xy = data.xpos[scene.index.nodes[fx.id].body_id][:2]
        u, v = to_px(*xy)
        ax.text(u, v, f"<{fx.class_name}> ({fx.id})", ha="center", va="center", fontsize=7, bbox=box)
    for d in scene.spec.doorways:
        if d.door_id is not None:
            u, v = to_px(*d.center)
            ax.text(u, v, f"<door> ({d.door_id})", ha="center", va="center", fontsize=6, bbox=box)
    if label_props:
        for pid, prop in scene.index.props.items():
            x, y = data.xpos[prop.body_id][:2]
            u, v = to_px(x, y)
            ax.plot(u, v, "o", ms=3, color="crimson")
            ax.annotate(
                f"{scene.index.nodes[pid].class_name} ({pid})",
                (u, v),
                xytext=(3, 3),
                textcoords="offset points",
                fontsize=5.5,
                color="crimson",
            )
    bx, by = data.xpos[scene.index.robot.base_body_id][:2]
    yaw = data.qpos[scene.index.robot.joint_qpos_adr["base_yaw"]]
    u, v = to_px(bx, by)
    ax.annotate(
        "", xy=(u + 25 * np.cos(yaw), v - 25 * np.sin(yaw)), xytext=(u, v), arrowprops={"arrowstyle": "-|>", "color": "tab:blue", "lw": 2}
    )
    ax.text(u, v + 14, f"robot ({scene.index.robot.node_id})", color="tab:blue", fontsize=8, ha="center")
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return out
