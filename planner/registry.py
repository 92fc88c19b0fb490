"""The planner registry: name -> factory taking `PlannerOptions`. `make_planner` names the valid
choices on a typo.

Rule-based planners ignore the options; language-model planners read their checkpoint folder,
inner-iteration cap and feedback history from them.
"""

from __future__ import annotations

from collections.abc import Callable

from embodied.errors import UsageError
from planner.base import Planner, PlannerOptions
from planner.baselines import KeywordPlanner, NoopPlanner
from planner.oracle import OraclePlanner


def _language_model(cls_name: str) -> Callable[[PlannerOptions], Planner]:
    """A factory that imports torch only when a language-model planner is asked for."""

    def make(options: PlannerOptions) -> Planner:
        try:
            from planner.lm import planners
        except ImportError as e:  # the base install has no torch
            raise UsageError(f"the language-model planners need the planner extra ({e.name} is missing): "
                             "pip install torch==2.13.0 && pip install -e '.[planner]'") from e  # fmt: skip
        return getattr(planners, cls_name)(options)

    return make


PLANNERS: dict[str, Callable[[PlannerOptions], Planner]] = {
    "oracle": lambda options: OraclePlanner(),
    "keyword": lambda options: KeywordPlanner(),
    "noop": lambda options: NoopPlanner(),
    "supervised": _language_model("SupervisedPlanner"),
    "self-refine": _language_model("SelfRefinePlanner"),
    "equilibrium": _language_model("EquilibriumPlanner"),
}


def make_planner(name: str, options: PlannerOptions | None = None) -> Planner:
    if name not in PLANNERS:
        raise UsageError(f"unknown planner {name!r}; valid planners: {', '.join(sorted(PLANNERS))}")
    return PLANNERS[name](options or PlannerOptions())


def planner_checkpoint(name: str, options: PlannerOptions | None = None) -> str | None:
    """A hash of the planner's learned weights (part of an evaluation's run identity), or None for
    planners without any. Learned planners expose it as a `checkpoint_hash` attribute."""
    return getattr(make_planner(name, options), "checkpoint_hash", None)
