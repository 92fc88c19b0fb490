"""The command line: the demo job (plan, execute physically, report, video), rendering, state and
the world benchmark's JSON keys."""

import json

import pytest

from embodied.bench.world_bench import WorldBenchConfig, run_world_bench
from embodied.cli import DEMO_TASK, main

pytestmark = pytest.mark.slow  # physics throughout: the quick tier (-m 'not slow') leaves it out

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


def test_demo_plans_executes_and_reports(tmp_path, capsys):
    assert main(["demo", "--out", str(tmp_path)]) == 0
    for name in ("episode.mp4", "report.md", "summary.json", "episode.json", "floorplan.png", "run_manifest.json", "success_by_split.png"):
        assert (tmp_path / name).exists(), name
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["episodes"] == 1 and {"sr", "gcr", "exec"} <= summary.keys()
    episode = json.loads((tmp_path / "episode.json").read_text())
    assert episode["mode"] == "physical" and episode["env_interactions"] > 0 and episode["sim_seconds"] > 0
    manifest = json.loads((tmp_path / "run_manifest.json").read_text())
    assert manifest["config"]["task"] == DEMO_TASK and manifest["versions"]["mujoco"]
    out = capsys.readouterr().out
    assert "[WALK]" in out and "goal" in out
    assert "equilibrium call 1:" in out and "world model: " in out  # the planning, not only the execution
    wrote = next(line for line in out.splitlines() if line.startswith("wrote "))
    assert all(name in wrote for name in ("run_manifest.json", "report.md", "failure_kinds.png", "episode.mp4"))
    assert main(["demo", "--planner", "oracle", "--out", str(tmp_path)]) == 0  # a second demo into the same folder says so
    assert "holds an earlier demo; its files are replaced" in capsys.readouterr().err
    assert manifest["config"]["planner"] == "equilibrium" and episode["feedback"] == "env+wm"  # the committed checkpoints
    assert "inner iterations" in (tmp_path / "report.md").read_text()  # each call's equilibrium and its iterations


def test_state_command(tmp_path, capsys):
    assert main(["state", "--seed", "1", "--json", str(tmp_path / "s.json")]) == 0
    graph = json.loads((tmp_path / "s.json").read_text())
    assert graph["nodes"] and graph["edges"] and "The robot is in" in capsys.readouterr().out


def test_render_command(tmp_path):
    out = tmp_path / "house.png"
    assert main(["render", "--seed", "0", "--out", str(out)]) == 0
    assert out.stat().st_size > 10_000


def test_world_bench_reports_every_figure():
    result = run_world_bench(WorldBenchConfig(seeds=(0,), speed_steps=200, render_frames=5))
    assert set(result) >= BENCH_KEYS
    assert result["predicate_agreement"] == 1.0
    assert result["steps_per_s_house"] > 0 and result["render_fps_640x480"] > 0
