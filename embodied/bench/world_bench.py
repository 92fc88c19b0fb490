"""`embodied bench world`: settling, predicate agreement, simulation and rendering speed.

For each seed: generate and build the house (`build_s`), settle it for 2 s twice (with MuJoCo
sleeping on, the default, and off) recording prop drift and contact penetration, and compare the
physics readout with the generator's declared relations (`predicate_agreement`). Speed is measured
with the arm moving (a slow sinusoid on every arm joint), for the house and for the robot alone
in an empty room, and offscreen rendering with the fast preset from the follow camera.
"""

from __future__ import annotations

import math
import statistics
import time
from dataclasses import dataclass, replace
from pathlib import Path

import mujoco
import numpy as np
from tqdm import tqdm

from embodied.bench.results import write_bench
from embodied.physics.world import World
from embodied.render.renderer import RenderConfig, SceneRenderer
from embodied.scene.builder import CompiledScene, PhysicsConfig, build_scene
from embodied.scene.draft import SceneDraft
from embodied.scene.generator import generate_house
from embodied.state.declared import declared_state
from embodied.state.symbolic import agreement, disagreements

ARM_JOINTS = ("shoulder_pan", "shoulder_lift", "elbow", "forearm_roll", "wrist_pitch", "wrist_roll")


@dataclass(frozen=True)
class WorldBenchConfig:
    seeds: tuple[int, ...] = tuple(range(20))
    settle_seconds: float = 2.0
    speed_steps: int = 3000
    render_frames: int = 120
    render_width: int = 640
    render_height: int = 480

    @classmethod
    def quick(cls) -> WorldBenchConfig:
        return cls(seeds=(0, 1, 2), speed_steps=1000, render_frames=40)


def _moving_arm_steps_per_s(scene: CompiledScene, steps: int) -> float:
    """Steps per wall second while every arm joint tracks a slow sinusoid."""
    model, data = scene.model, scene.make_data()
    acts = [scene.index.robot.actuator_ids[j] for j in ARM_JOINTS]
    ctrl0 = data.ctrl[acts].copy()
    dt = model.opt.timestep
    t0 = time.perf_counter()
    for k in range(steps):
        data.ctrl[acts] = ctrl0 + 0.3 * math.sin(2 * math.pi * 0.25 * k * dt)
        mujoco.mj_step(model, data)
    return steps / (time.perf_counter() - t0)


def _render_fps(scene: CompiledScene, cfg: WorldBenchConfig) -> float:
    data = scene.make_data()
    with SceneRenderer(scene.model, RenderConfig(cfg.render_width, cfg.render_height, "fast")) as r:
        r.render(data, "follow")  # warm-up (context, textures)
        t0 = time.perf_counter()
        for _ in range(cfg.render_frames):
            mujoco.mj_step(scene.model, data)
            r.render(data, "follow")
        return cfg.render_frames / (time.perf_counter() - t0)


def robot_only_scene() -> CompiledScene:
    draft = SceneDraft("robot_only", rooms=[("livingroom", 6.0, 6.0)])
    return build_scene(draft.finish())


def run_world_bench(cfg: WorldBenchConfig) -> dict:
    per_seed = []
    for seed in tqdm(cfg.seeds, desc="bench world", unit="house"):
        t0 = time.perf_counter()
        spec = generate_house(seed)
        scene = build_scene(spec)
        build_s = time.perf_counter() - t0
        world = World(scene)
        settle_sleep = world.settle(cfg.settle_seconds)
        observed = world.state()
        declared = declared_state(spec)
        strict = World(build_scene(spec, replace(PhysicsConfig(), sleep=False)))
        settle_strict = strict.settle(cfg.settle_seconds)
        agree = agreement(declared, observed)
        per_seed.append(
            {
                "seed": seed,
                "rooms": len(spec.rooms),
                "fixtures": len(spec.fixtures),
                "props": len(spec.props),
                "build_s": build_s,
                "settle_drift_m": max(settle_sleep.max_drift, settle_strict.max_drift),
                "settle_drift_m_no_sleep": settle_strict.max_drift,
                "max_penetration_m": max(settle_sleep.max_penetration, settle_strict.max_penetration),
                "finite": settle_sleep.finite and settle_strict.finite,
                "predicate_agreement": agree,
                "disagreements": {k: [list(f) for f in v] for k, v in disagreements(declared, observed).items()},
                "steps_per_s": _moving_arm_steps_per_s(scene, cfg.speed_steps),
                "steps_per_s_no_sleep": _moving_arm_steps_per_s(strict.scene, cfg.speed_steps),
            }
        )
    robot_sps = _moving_arm_steps_per_s(robot_only_scene(), cfg.speed_steps)
    fps = _render_fps(build_scene(generate_house(cfg.seeds[0])), cfg)
    return {
        "seeds": list(cfg.seeds),
        "settle_max_drift_m": max(r["settle_drift_m"] for r in per_seed),
        "max_penetration_m": max(r["max_penetration_m"] for r in per_seed),
        "all_finite": all(r["finite"] for r in per_seed),
        "predicate_agreement": float(np.mean([r["predicate_agreement"] for r in per_seed])),
        "predicate_agreement_min": min(r["predicate_agreement"] for r in per_seed),
        "steps_per_s_house": statistics.median(r["steps_per_s"] for r in per_seed),
        "steps_per_s_house_no_sleep": statistics.median(r["steps_per_s_no_sleep"] for r in per_seed),
        "steps_per_s_robot_only": robot_sps,
        "render_fps_640x480": fps,
        "build_s": max(r["build_s"] for r in per_seed),
        "build_s_median": statistics.median(r["build_s"] for r in per_seed),
        "timestep_s": PhysicsConfig().timestep,
        "per_seed": per_seed,
    }


def main(quick: bool, out: Path, workers: int | None = None) -> dict:
    """The bench's entry point (`embodied.bench.BENCHES`); it runs in this process, so `workers` is unused."""
    cfg = WorldBenchConfig.quick() if quick else WorldBenchConfig()
    result = run_world_bench(cfg)
    return write_bench(out, "world", cfg, list(cfg.seeds), result)
