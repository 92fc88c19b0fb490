"""Run episodes in worker processes (`local`) or on a Ray cluster (`ray`), yielding records as they finish.

Both backends take the same job list and the same worker function, so results do not depend on
where they ran. `ray` connects to a running cluster when `RAY_ADDRESS` is set, and otherwise
starts a single-node Ray instance on this machine with `workers` CPUs (Ray 2.x has dropped the
old in-process `local_mode`; a local instance is how Ray is run on one machine and in the tests).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any

BACKENDS = ("local", "ray")


def run_jobs(fn: Callable[[Any], dict], jobs: list, workers: int = 1, backend: str = "local") -> Iterator[dict]:
    """Apply `fn` to every job; yield each result as soon as it is ready (in completion order)."""
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; valid backends: {', '.join(BACKENDS)}")
    if backend == "ray":
        yield from _ray(fn, jobs, workers)
    elif workers <= 1:
        for job in jobs:
            yield fn(job)
    else:
        with ProcessPoolExecutor(workers) as pool:
            futures = [pool.submit(fn, job) for job in jobs]
            for f in as_completed(futures):
                yield f.result()


def _ray(fn: Callable[[Any], dict], jobs: list, workers: int) -> Iterator[dict]:
    try:
        import ray
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise RuntimeError("the ray backend needs Ray: pip install 'embodied-eqplan[ray]'") from e
    started = False
    if not ray.is_initialized():
        import os

        if os.environ.get("RAY_ADDRESS"):
            ray.init(address=os.environ["RAY_ADDRESS"], log_to_driver=False)
        else:
            ray.init(num_cpus=max(1, workers), include_dashboard=False, log_to_driver=False)
        started = True
    try:
        remote = ray.remote(num_cpus=1)(fn)
        pending = [remote.remote(job) for job in jobs]
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            yield ray.get(done[0])
    finally:
        if started:
            ray.shutdown()
