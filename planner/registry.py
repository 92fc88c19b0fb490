"""The planner registry: name -> factory taking `PlannerOptions`. `make_planner` names the valid
choices on a typo.

Rule-based planners ignore the options; language-model planners read their checkpoint folder,
inner-iteration cap and feedback history from them.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from embodied.errors import UsageError
from planner.base import Planner
from planner.baselines import KeywordPlanner, NoopPlanner
from planner.oracle import OraclePlanner


@dataclass(frozen=True)
class PlannerOptions:
    checkpoint: str | None = None  # a checkpoint folder (`embodied train ...`); None: the planner's committed default
    max_iters: int = 20  # inner-loop cap of iterative planners (the paper: 10 while training, 20 at test time)
    history: int = 3  # feedback sentences kept in the prompt (the last K)
    seed: int = 0  # sampling seed of the first draft
    constrained: bool = True  # decode only well-formed lines over the scene's objects (language-model planners)
    # Language-model planners: a plan that repeats one already tried is solved again from a sampled draft, up to this many
    # times per call. 0 is the paper's protocol (a repeated equilibrium ends the episode).
    restarts: int = 0


def _language_model(cls_name: str) -> Callable[[PlannerOptions], Planner]:
    """A factory that imports torch only when a language-model planner is asked for."""

    def make(options: PlannerOptions) -> Planner:
        try:
            from planner import lm_planner
        except ImportError as e:  # the base install has no torch
            raise UsageError(f"the language-model planners need the planner extra ({e.name} is missing): "
                             "pip install torch==2.13.0 && pip install -e '.[planner]'") from e  # fmt: skip
        return getattr(lm_planner, cls_name)(options)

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
        raise KeyError(f"unknown planner {name!r}; valid planners: {', '.join(sorted(PLANNERS))}")
    return PLANNERS[name](options or PlannerOptions())


def planner_checkpoint(name: str, options: PlannerOptions | None = None) -> str | None:
    """A hash of the planner's learned weights (part of an evaluation's run identity), or None for
    planners without any. Learned planners expose it as a `checkpoint_hash` attribute."""
    return getattr(make_planner(name, options), "checkpoint_hash", None)
