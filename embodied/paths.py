"""Locations of the repository's assets and of external data (configurable by env variables)."""

from __future__ import annotations

import os
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]  # the checkout (for an installed package: the folder above it)
# `embodied/assets` is a link to the top-level `assets/`, and a wheel carries its files as package
# data, so the same path works in a checkout, an editable install and an installed wheel.
ASSETS_DIR = Path(os.environ.get("EMBODIED_ASSETS") or Path(__file__).resolve().parent / "assets")
ROBOT_XML = ASSETS_DIR / "robot" / "robot.xml"


def virtualhome_dir() -> Path:
    """VirtualHome data directory: $VIRTUALHOME_DIR, else `../shared/virtualhome` beside the repo."""
    return Path(os.environ.get("VIRTUALHOME_DIR", REPO_ROOT.parent / "shared" / "virtualhome"))
