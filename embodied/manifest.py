"""Run manifests: every run saves its resolved config, seed, versions and machine next to results."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import platform
import subprocess
import sys
from importlib import metadata
from pathlib import Path
from typing import Any

from embodied.paths import REPO_ROOT

PACKAGES = ("mujoco", "mink", "numpy", "trimesh", "shapely", "torch", "transformers")


def versions() -> dict[str, str | None]:
    """Versions of Python and the key packages (None when a package is not installed)."""
    out: dict[str, str | None] = {"python": sys.version.split()[0], "embodied": _own_version()}
    for name in PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


def _own_version() -> str:
    from embodied import __version__

    return __version__


def git_commit() -> str | None:
    try:
        out = subprocess.run(["git", "-C", str(REPO_ROOT), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5)
        dirty = subprocess.run(["git", "-C", str(REPO_ROOT), "status", "--porcelain"], capture_output=True, text=True, timeout=5)
    except (OSError, subprocess.SubprocessError):
        return None
    if out.returncode != 0:
        return None
    return out.stdout.strip() + ("+dirty" if dirty.stdout.strip() else "")


def machine() -> dict[str, Any]:
    return {
        "platform": platform.platform(),
        "processor": platform.processor() or platform.machine(),
        "cpu_count": os.cpu_count(),
        "mujoco_gl": os.environ.get("MUJOCO_GL"),
    }


def to_jsonable(obj: Any) -> Any:
    """Dataclasses, paths, sets and tuples -> JSON-compatible structures."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: to_jsonable(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, set | frozenset):
        return sorted(to_jsonable(v) for v in obj)
    if isinstance(obj, Path):
        return str(obj)
    if hasattr(obj, "item") and callable(obj.item):  # numpy scalars
        return obj.item()
    return obj


def manifest_beside(out: Path) -> Path:
    """Where the manifest of a run whose result is the JSON file `out` sits: `<out stem>.manifest.json`."""
    out = Path(out)
    return out.with_name(out.stem + ".manifest.json")


def write_manifest(path: Path, command: str, config: Any, seed: int | list[int] | None) -> Path:
    """Write `run_manifest.json`-style metadata to `path` and return it."""
    record = {
        "command": command,
        "argv": sys.argv,
        "seed": seed,
        "config": to_jsonable(config),
        "versions": versions(),
        "git_commit": git_commit(),
        "machine": machine(),
    }
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(record, indent=2) + "\n")
    return path


def digest(obj: Any, length: int = 16) -> str:
    """A short, stable hash of a JSON-serialisable object (sorted keys)."""
    return hashlib.sha1(json.dumps(obj, sort_keys=True, default=str).encode()).hexdigest()[:length]
