"""Run jobs in worker processes (`local`) or on a Ray cluster (`ray`), yielding outcomes as they finish.

Both backends take the same job list and the same worker function, so results do not depend on
where they ran. The local pool supervises its workers: a worker that dies (killed, out of
memory, a crash in native code) loses only the job it was running, which comes back as a
`JobOutcome` with `lost` set; the other workers' jobs go on, and a fresh worker takes its place.
Workers are spawned, not forked, so they start from a clean interpreter whatever the parent has
imported or started (threads, GL contexts), and they ignore Ctrl-C, which the parent handles by
stopping them. `ray` connects to a running cluster when `RAY_ADDRESS` is set, and otherwise starts
a single-node Ray instance on this machine with `workers` CPUs.
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import signal
from collections import deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from multiprocessing.connection import wait
from typing import Any

BACKENDS = ("local", "ray")
STOP_GRACE_S = 5.0  # how long a worker gets to exit after being told to stop, before it is killed


@dataclass(frozen=True)
class JobOutcome:
    index: int  # position of the job in the list given to `run_jobs`
    result: dict | None  # what the worker function returned; None when the job was lost
    lost: str | None = None  # why no result came back (the worker died), as a sentence


def run_jobs(fn: Callable[[Any], dict], jobs: list, workers: int = 1, backend: str = "local") -> Iterator[JobOutcome]:
    """Apply `fn` to every job; yield each outcome as soon as it is ready (in completion order)."""
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; valid backends: {', '.join(BACKENDS)}")
    if backend == "ray":
        yield from _ray(fn, jobs, workers)
    elif workers <= 1:
        for i, job in enumerate(jobs):
            yield JobOutcome(i, fn(job))
    else:
        yield from _supervised(fn, jobs, workers)


def _serve(fn: Callable[[Any], dict], conn) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent stops us on Ctrl-C
    while (msg := conn.recv()) is not None:
        index, job = msg
        conn.send((index, fn(job)))


class _Worker:
    def __init__(self, ctx, fn: Callable[[Any], dict]):
        self.conn, child = ctx.Pipe()
        self.proc = ctx.Process(target=_serve, args=(fn, child), daemon=True)
        self.proc.start()
        child.close()
        self.job: int | None = None

    def give(self, index: int, job: Any) -> None:
        self.job = index
        self.conn.send((index, job))

    def stop(self) -> None:
        with contextlib.suppress(BrokenPipeError, OSError):  # it may be dead already
            self.conn.send(None)
        self.proc.join(STOP_GRACE_S if self.job is None else 0.0)
        if self.proc.is_alive():
            self.proc.kill()
            self.proc.join()
        self.conn.close()


def death_sentence(proc) -> str:
    code = proc.exitcode
    how = f"killed by {signal.Signals(-code).name}" if code is not None and code < 0 else f"exited with status {code}"
    return f"its worker process (pid {proc.pid}) died ({how}) while running it"


def _supervised(fn: Callable[[Any], dict], jobs: list, workers: int) -> Iterator[JobOutcome]:
    ctx = mp.get_context("spawn")
    pending = deque(enumerate(jobs))
    pool = [_Worker(ctx, fn) for _ in range(min(workers, len(jobs)))]
    try:
        for w in pool:
            w.give(*pending.popleft())
        while busy := [w for w in pool if w.job is not None]:
            ready = set(wait([w.conn for w in busy] + [w.proc.sentinel for w in busy]))
            for k, w in enumerate(pool):
                if w.job is None or (w.conn not in ready and w.proc.sentinel not in ready):
                    continue
                try:  # a result that arrived before the worker died still counts
                    outcome = JobOutcome(*w.conn.recv()) if w.conn.poll() else None
                except (EOFError, OSError):
                    outcome = None
                if outcome is None:
                    w.proc.join()
                    outcome = JobOutcome(w.job, None, death_sentence(w.proc))
                    w.job = None
                    w.stop()
                    pool[k] = w = _Worker(ctx, fn)
                w.job = None
                yield outcome
                if pending:
                    w.give(*pending.popleft())
    finally:
        for w in pool:
            w.stop()


def _ray(fn: Callable[[Any], dict], jobs: list, workers: int) -> Iterator[JobOutcome]:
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
        refs = {remote.remote(job): i for i, job in enumerate(jobs)}
        pending = list(refs)
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            try:
                yield JobOutcome(refs[done[0]], ray.get(done[0]))
            except ray.exceptions.RayError as e:  # a worker that crashed past Ray's own retries
                yield JobOutcome(refs[done[0]], None, f"its Ray worker failed ({type(e).__name__})")
    finally:
        if started:
            ray.shutdown()
