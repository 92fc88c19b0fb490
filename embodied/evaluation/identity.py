"""What makes two evaluation episodes comparable: the run identity every record carries.

A resume reuses a finished episode only when its record's identity equals the current run's:
the planner (its checkpoint and options: checkpoint folder, inner-iteration cap, history, seed),
the world model (name and checkpoint hash, when the feedback mode uses one), the episode config
(mode, feedback, re-planning, corrections, step budget, goal feedback and any later option), the
dataset split's content, and the code version. The
workers, backend, video folder and episode count are not part of it: they change where and how
many episodes run, not what one episode does. Each record also carries its task's own
fingerprint, so a task rebuilt with other content is never reused under the same id.
"""

from __future__ import annotations

import hashlib
import os
import subprocess
from dataclasses import asdict, dataclass
from functools import cache
from pathlib import Path
from typing import Any

from embodied.manifest import digest
from embodied.paths import REPO_ROOT
from embodied.tasks.spec import TaskSpec


def task_fingerprint(task: TaskSpec) -> str:
    """Hash of everything a task is: goal, edits, expert plan, words, scene and its fingerprint."""
    return digest(task.to_json())


def dataset_fingerprint(tasks: list[TaskSpec]) -> str:
    """Hash of a whole split's tasks (order-independent), not just the episodes drawn from it."""
    return digest(sorted(task_fingerprint(t) for t in tasks))


CODE_PATHS = ("embodied", "planner", "skills", "assets", "pyproject.toml")  # what an episode's outcome can depend on


@cache
def code_version() -> str:
    """Package version plus a hash of the committed code trees (`CODE_PATHS`) and of any uncommitted
    change to them, so a commit that only touches docs or tests keeps the version."""
    from embodied import __version__

    git = ["git", "-C", str(REPO_ROOT)]
    try:
        tree = subprocess.run([*git, "ls-tree", "HEAD", *CODE_PATHS], capture_output=True, text=True, timeout=5)
        diff = subprocess.run([*git, "diff", "HEAD", "--", *CODE_PATHS], capture_output=True, text=True, timeout=10)
        new = subprocess.run([*git, "ls-files", "--others", "--exclude-standard", "--", *CODE_PATHS], capture_output=True, text=True,
                             timeout=5)  # fmt: skip
    except (OSError, subprocess.SubprocessError):
        return __version__
    if tree.returncode != 0 or not tree.stdout.strip():  # an installed package, not a checkout
        return __version__
    version = f"{__version__}+code{hashlib.sha1(tree.stdout.encode()).hexdigest()[:10]}"
    changes = diff.stdout + "".join(f"{p}\n{_content(REPO_ROOT / p)}" for p in new.stdout.split())
    if changes.strip():
        version += f".dirty{hashlib.sha1(changes.encode()).hexdigest()[:8]}"
    return version


def _content(path: Path) -> str:
    """What an untracked path holds: a link's target, or a file's bytes (hex)."""
    if path.is_symlink():
        return os.readlink(path)
    return path.read_bytes().hex() if path.is_file() else ""


@dataclass(frozen=True)
class RunIdentity:
    planner: str
    planner_checkpoint: str | None  # hash of the planner's weights, None for rule-based planners
    planner_options: dict  # the `PlannerOptions`, field by field
    world_model: dict | None  # {"name", "checkpoint"} of the world model; None when the feedback mode uses none
    episode: dict  # the resolved `EpisodeConfig`, field by field
    split: str
    dataset: str  # `dataset_fingerprint` of the split
    code: str  # `code_version()`

    def to_json(self) -> dict:
        return asdict(self)

    def differences(self, other: dict) -> list[str]:
        """`field: theirs -> ours` for every field where a stored identity `other` differs."""
        ours = _flatten(self.to_json())
        theirs = _flatten(other) if isinstance(other, dict) else {}
        keys = sorted(set(ours) | set(theirs))
        return [f"{k}: {theirs.get(k, 'absent')} -> {ours.get(k, 'absent')}" for k in keys if ours.get(k) != theirs.get(k)]


def _flatten(d: dict, prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out |= _flatten(v, f"{prefix}{k}.")
        else:
            out[f"{prefix}{k}"] = v
    return out
