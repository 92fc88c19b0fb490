"""Benchmark commands (`embodied bench NAME`): speed and correctness figures as JSON.

`BENCHES` is the explicit registry: name -> module. Each module has
`main(quick: bool, out: Path, workers: int | None) -> dict`, writes `out` and a manifest beside it,
and returns the figures it wrote. Modules are imported only when their bench runs.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from pathlib import Path

BENCHES: dict[str, str] = {
    "world": "embodied.bench.world_bench",
    "skills": "embodied.bench.skills_bench",
    "symbolic": "embodied.bench.symbolic_bench",
    "readout": "embodied.bench.readout_bench",
    "peer": "embodied.bench.peer_bench",
    "world-model": "embodied.bench.world_model_bench",
    "feedback": "embodied.bench.feedback_bench",
    "planners": "embodied.bench.planners_bench",
    "tokenizer": "embodied.bench.tokenizer_bench",
}


def bench_main(name: str) -> Callable[[bool, Path, int | None], dict]:
    """The `main` of bench `name`; the error lists the valid names."""
    if name not in BENCHES:
        raise KeyError(f"unknown bench {name!r}; valid benches: {', '.join(sorted(BENCHES))}")
    return importlib.import_module(BENCHES[name]).main
