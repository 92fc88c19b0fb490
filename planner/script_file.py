"""`ScriptFilePlanner`: the lines of a text file a person wrote, as a planner (for `embodied run`)."""

from __future__ import annotations

from pathlib import Path

from planner.base import PlannerInput


class ScriptFilePlanner:
    name = "script"

    def __init__(self, path: Path):
        if not Path(path).exists():
            raise FileNotFoundError(f"plan file {path} does not exist")
        self.lines = [s for s in Path(path).read_text().splitlines() if s.strip() and not s.strip().startswith("#")]

    def plan(self, inp: PlannerInput) -> list[str]:
        return list(self.lines)
