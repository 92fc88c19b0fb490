"""A built wheel works outside the repository: it carries the robot and the meshes, and a house
with the robot in it builds and steps from the installed files alone."""

import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from embodied.paths import REPO_ROOT

pytestmark = pytest.mark.slow  # builds a wheel (pip, setuptools from the index) and a house

PROBE = """
import sys
from pathlib import Path
import embodied, planner, skills
from embodied.paths import ROBOT_XML
site = Path(sys.argv[1]).resolve()
for module in (embodied, planner, skills):
    assert Path(module.__file__).resolve().is_relative_to(site), module.__file__
assert ROBOT_XML.resolve().is_relative_to(site) and ROBOT_XML.is_file(), ROBOT_XML
from embodied.physics.world import World
from embodied.scene.generator import generate_house
world = World.from_spec(generate_house(0))
report = world.settle(0.2)
assert report.stable, report
print("ok", len(world.state().nodes))
"""


def test_a_built_wheel_runs_from_outside_the_repository(tmp_path):
    dist = tmp_path / "dist"
    build = subprocess.run([sys.executable, "-m", "pip", "wheel", str(REPO_ROOT), "--no-deps", "-q", "-w", str(dist)],
                           capture_output=True, text=True, timeout=300)  # fmt: skip
    assert build.returncode == 0, build.stderr[-2000:]
    (wheel,) = dist.glob("embodied_eqplan-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    assert "embodied/assets/robot/robot.xml" in names and any(n.startswith("embodied/assets/meshes/") for n in names)
    site = tmp_path / "site"
    zipfile.ZipFile(wheel).extractall(site)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = {"PYTHONPATH": str(site), "MUJOCO_GL": "egl", "PATH": "/usr/bin:/bin", "HOME": str(tmp_path)}
    run = subprocess.run([sys.executable, "-c", PROBE, str(site)], cwd=elsewhere, env=env, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0 and run.stdout.startswith("ok"), run.stderr[-2000:]
    assert not Path(elsewhere).joinpath("assets").exists()
