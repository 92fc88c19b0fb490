"""`ScriptFilePlanner`: the lines of a text file a person wrote, as a planner (for `embodied run`).

The file is read once, up front: a missing file, a folder, a binary file or one that is not
UTF-8 is refused with a one-line `UsageError`. Its lines are not checked here: a malformed or
absurdly long line is executed like any planner's, and comes back as a feedback sentence.
"""

from __future__ import annotations

from pathlib import Path

from embodied.errors import UsageError
from planner.base import PlannerInput


def read_plan_file(path: Path) -> list[str]:
    """The script lines of a plan file (blank lines and `#` comments dropped)."""
    path = Path(path)
    if not path.exists():
        raise UsageError(f"plan file {path} does not exist")
    if not path.is_file():
        raise UsageError(f"plan file {path} is not a file")
    data = path.read_bytes()
    if b"\0" in data:
        raise UsageError(f"plan file {path} is not a text file (it holds NUL bytes); write one script line per line")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise UsageError(f"plan file {path} is not UTF-8 text (byte 0x{data[e.start]:02x} at offset {e.start})") from None
    return [s for s in text.splitlines() if s.strip() and not s.strip().startswith("#")]


class ScriptFilePlanner:
    name = "script"

    def __init__(self, path: Path):
        self.lines = read_plan_file(path)

    def plan(self, inp: PlannerInput) -> list[str]:
        return list(self.lines)
