"""A physics-grounded MuJoCo benchmark for closed-loop, long-horizon household task planning.

Data flows one way: scene spec -> MuJoCo model -> physics -> symbolic state -> planner text.
"""

import os

# Headless offscreen rendering needs the GL backend chosen before mujoco is first imported.
os.environ.setdefault("MUJOCO_GL", "egl")

__version__ = "0.1.0"
