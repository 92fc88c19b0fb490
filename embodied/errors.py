"""Errors that are the user's input, not the code's fault: the CLI prints their one-line message
on stderr and exits with status 2, with no traceback.

Raise `UsageError` (or a subclass) for a bad flag, a missing or malformed file, a stale dataset;
the message names what is wrong and what is valid. Anything else escaping a command is a bug.
"""

from __future__ import annotations


class UsageError(ValueError):
    """Bad input: a flag, a file or a dataset that cannot be used. The message is one line."""


class RunConflict(UsageError):
    """An output path that holds, or is being written by, a different run."""


class Interrupted(Exception):
    """Ctrl-C during a run that keeps its results as it goes; `saved` of them are on disk."""

    def __init__(self, saved: int):
        super().__init__(f"interrupted: {saved} episodes saved; run the same command again to resume")
        self.saved = saved
