"""The command line: the demo job, rendering and the world benchmark's JSON keys."""

import json

from embodied.bench.world_bench import WorldBenchConfig, run_world_bench
from embodied.cli import main

BENCH_KEYS = {
    "seeds",
    "settle_max_drift_m",
    "max_penetration_m",
    "predicate_agreement",
    "steps_per_s_house",
    "steps_per_s_robot_only",
    "render_fps_640x480",
    "build_s",
}


def test_demo_writes_its_outputs(tmp_path, capsys):
    assert main(["demo", "--seed", "1", "--out", str(tmp_path)]) == 0
    for name in ("floorplan.png", "follow.png", "state.json", "summary.json", "run_manifest.json"):
        assert (tmp_path / name).exists(), name
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["predicate_agreement"] == 1.0
    manifest = json.loads((tmp_path / "run_manifest.json").read_text())
    assert manifest["seed"] == 1 and manifest["versions"]["mujoco"]
    assert "The robot is in" in capsys.readouterr().out


def test_render_command(tmp_path):
    out = tmp_path / "house.png"
    assert main(["render", "--seed", "0", "--out", str(out)]) == 0
    assert out.stat().st_size > 10_000


def test_world_bench_reports_every_figure():
    result = run_world_bench(WorldBenchConfig(seeds=(0,), speed_steps=200, render_frames=5))
    assert set(result) >= BENCH_KEYS
    assert result["predicate_agreement"] == 1.0
    assert result["steps_per_s_house"] > 0 and result["render_fps_640x480"] > 0
