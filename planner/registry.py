"""The planner registry: name -> factory taking `PlannerOptions`. `make_planner` names the valid
choices on a typo.

Rule-based planners ignore the options; language-model planners read their checkpoint folder,
inner-iteration cap and feedback history from them. Beside the built-in names, a planner may be
`package.module:Name` or an installed package's entry point (`planner.plugins`).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable

from embodied.errors import UsageError
from planner import plugins
from planner.base import Planner, PlannerOptions
from planner.baselines import KeywordPlanner, NoopPlanner
from planner.openai_compatible import OpenAICompatiblePlanner
from planner.oracle import OraclePlanner
from planner.plans_file import PlansFilePlanner


def _language_model(cls_name: str, module: str = "planner.lm.planners") -> Callable[[PlannerOptions], Planner]:
    """A factory that imports torch only when a language-model planner is asked for."""

    def make(options: PlannerOptions) -> Planner:
        try:
            planners = importlib.import_module(module)
        except ImportError as e:  # the base install has no torch
            raise UsageError(f"the language-model planners need the planner extra ({e.name} is missing): "
                             "pip install torch==2.13.0 && pip install -e '.[planner]'") from e  # fmt: skip
        return getattr(planners, cls_name)(options)

    return make


PLANNERS: dict[str, Callable[[PlannerOptions], Planner]] = {
    "oracle": lambda options: OraclePlanner(),
    "keyword": lambda options: KeywordPlanner(),
    "noop": lambda options: NoopPlanner(),
    "plans": PlansFilePlanner,
    "openai-compatible": OpenAICompatiblePlanner,
    "supervised": _language_model("SupervisedPlanner"),
    "self-refine": _language_model("SelfRefinePlanner"),
    "equilibrium": _language_model("EquilibriumPlanner"),
    "tree-planner": _language_model("TreePlanner", "planner.lm.tree_planner"),
}


def planner_names() -> list[str]:
    """The built-in planners and the installed plug-ins' names."""
    return sorted({*PLANNERS, *plugins.installed(plugins.PLANNER_GROUP)})


def planner_factory(name: str) -> Callable[[PlannerOptions], Planner]:
    """The factory of planner `name`; an unknown name is refused with the valid ones."""
    if name in PLANNERS:
        return PLANNERS[name]
    factory = plugins.find(name, plugins.PLANNER_GROUP)
    if factory is None:
        raise UsageError(f"unknown planner {name!r}; valid planners: {', '.join(planner_names())} (or package.module:Name)")
    return factory


def make_planner(name: str, options: PlannerOptions | None = None) -> Planner:
    factory, options = planner_factory(name), options or PlannerOptions()
    if name in PLANNERS:
        return factory(options)
    planner = plugins.build(factory, options, name)
    plugins.check_planner(planner, name)
    return planner


def planner_checkpoint(name: str, options: PlannerOptions | None = None) -> str | None:
    """A hash of the planner's learned weights (part of an evaluation's run identity), or None for
    planners without any. Learned planners expose it as a `checkpoint_hash` attribute."""
    return getattr(make_planner(name, options), "checkpoint_hash", None)
