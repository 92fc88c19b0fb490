"""How every bench ends: its figures as JSON at `out` and the run's manifest beside it."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from embodied.manifest import manifest_beside, write_manifest


def write_bench(out: Path | str, name: str, cfg: Any, seed: Any, result: dict, indent: int = 2) -> dict:
    """Write `result` to `out` (its folder made) and `<out stem>.manifest.json` with the resolved
    `cfg` and `seed`, as `embodied bench NAME`; returns `result`."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=indent) + "\n")
    write_manifest(manifest_beside(out), f"bench {name}", cfg, seed)
    return result
