"""The task suites: which source a run's tasks come from. Kept apart and import-free so that the
command line names them without loading the task machinery."""

from __future__ import annotations

from enum import StrEnum


class Suite(StrEnum):
    """A task source: the procedural houses and their templates, or VirtualHome's programs in its apartments."""

    PROCEDURAL = "procedural"  # `embodied.tasks.dataset` over `embodied.tasks.templates`
    VIRTUALHOME = "virtualhome"  # `embodied.tasks.virtualhome_suite` over `embodied.tasks.virtualhome_programs`


SUITES: tuple[str, ...] = tuple(s.value for s in Suite)  # as the command line offers them
