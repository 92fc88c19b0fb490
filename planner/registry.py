"""The planner registry: name -> factory. `make_planner` names the valid choices on a typo.

The equilibrium planner registers here when it lands (its own issue).
"""

from __future__ import annotations

from collections.abc import Callable

from planner.base import Planner
from planner.baselines import KeywordPlanner, NoopPlanner
from planner.oracle import OraclePlanner

PLANNERS: dict[str, Callable[[], Planner]] = {
    "oracle": OraclePlanner,
    "keyword": KeywordPlanner,
    "noop": NoopPlanner,
}


def make_planner(name: str) -> Planner:
    if name not in PLANNERS:
        raise KeyError(f"unknown planner {name!r}; valid planners: {', '.join(sorted(PLANNERS))}")
    return PLANNERS[name]()


def planner_checkpoint(name: str) -> str | None:
    """A hash of the planner's learned weights (part of an evaluation's run identity), or None for
    planners without any. Learned planners expose it as a `checkpoint_hash` attribute."""
    return getattr(make_planner(name), "checkpoint_hash", None)
