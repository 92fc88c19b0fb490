"""Locations of the repository's assets and of external data (configurable by env variables)."""

from __future__ import annotations

import os
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]
ASSETS_DIR = Path(os.environ.get("EMBODIED_ASSETS", REPO_ROOT / "assets"))
ROBOT_XML = ASSETS_DIR / "robot" / "robot.xml"


def virtualhome_dir() -> Path:
    """VirtualHome data directory: $VIRTUALHOME_DIR, else `../shared/virtualhome` beside the repo."""
    return Path(os.environ.get("VIRTUALHOME_DIR", REPO_ROOT.parent / "shared" / "virtualhome"))
