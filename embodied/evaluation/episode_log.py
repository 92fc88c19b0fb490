"""The per-episode JSONL of one evaluation output: read it back safely, append to it, lock it.

Episodes are appended as they finish, so a killed run leaves at worst a half-written last line;
`read` drops that line (with a warning on stderr) and cuts it from the file, so the episode runs
again and the next record starts on a line of its own. A broken line anywhere else is not an
interrupted write, and is refused with its file and line number. `locked` holds an exclusive
lock for the whole run, so a second run on the same output path is refused instead of
duplicating work and lines (the lock dies with its process, so a killed run never leaves it stuck;
a run that ends removes its lock file).
"""

from __future__ import annotations

import json
import os
import shutil
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from embodied.errors import RunConflict, UsageError


class EpisodeLog:
    def __init__(self, path: Path):
        self.path = Path(path)
        self.lock_path = self.path.with_name(self.path.name + ".lock")

    def read(self) -> list[dict]:
        """Every complete record, oldest first."""
        if not self.path.exists():
            return []
        raw = self.path.read_bytes()
        lines = raw.split(b"\n")
        records, good_bytes = [], 0
        for i, line in enumerate(lines):
            if not line.strip():
                good_bytes += len(line) + 1
                continue
            try:
                record = json.loads(line)
                if not isinstance(record, dict):
                    raise ValueError("not a JSON object")
            except (ValueError, UnicodeDecodeError) as e:
                if any(rest.strip() for rest in lines[i + 1 :]):
                    raise UsageError(f"{self.path}:{i + 1}: not an episode record ({e}); fix or delete that line, or use --fresh") from None
                print(f"warning: {self.path}:{i + 1}: dropped a half-written last line; that episode runs again", file=sys.stderr)
                with self.path.open("r+b") as f:
                    f.truncate(min(good_bytes, len(raw)))
                break
            records.append(record)
            good_bytes += len(line) + 1
        return records

    def append(self, record: dict) -> None:
        with self.path.open("a") as f:
            f.write(json.dumps(record) + "\n")
            f.flush()
            os.fsync(f.fileno())

    def move_aside(self) -> Path | None:
        """Start over: the old log becomes `<log>.prev` (replacing an older one); returns its path."""
        if not self.path.exists():
            return None
        prev = self.path.with_name(self.path.name + ".prev")
        shutil.move(self.path, prev)
        return prev

    @contextmanager
    def locked(self) -> Iterator[None]:
        """Hold the output's lock for the block; `RunConflict` when another process holds it."""
        import fcntl

        self.lock_path.parent.mkdir(parents=True, exist_ok=True)
        with self.lock_path.open("a+") as f:
            try:
                fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                f.seek(0)
                owner = f.read().strip() or "another process"
                raise RunConflict(f"{self.path} is being written by {owner}; wait for it to finish, or use another --json path") from None
            f.seek(0)
            f.truncate()
            f.write(f"pid {os.getpid()}")
            f.flush()
            try:
                yield
            finally:
                self.lock_path.unlink(missing_ok=True)  # removed while still held, so no run that follows finds it stale
                fcntl.flock(f, fcntl.LOCK_UN)
