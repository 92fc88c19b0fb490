"""Planners and world models from outside the package: `package.module:Name`, or an installed
package's entry points.

`--planner my_lab.planners:TreeSearch` imports `my_lab.planners` (from the current folder too, as
`python -m` would) and takes `TreeSearch`: a class or a factory called with the `PlannerOptions`
(a class that takes no options is called without). An installed package registers names in the
entry-point groups `embodied.planners` and `embodied.world_models`
(`[project.entry-points."embodied.planners"] tree-search = "my_lab.planners:TreeSearch"`), and then
`--planner tree-search` finds it. Torch-free: nothing is imported until a name is asked for.

A plug-in planner may not declare `reads_privileged`: the goal and the expert plan reach only the
built-in oracle, since a planner that reads them is not planning from the task and the scene.
"""

from __future__ import annotations

import importlib
import inspect
import os
import sys
from collections.abc import Callable
from importlib.metadata import entry_points
from typing import Any

from embodied.errors import UsageError

PLANNER_GROUP = "embodied.planners"
WORLD_MODEL_GROUP = "embodied.world_models"


def installed(group: str) -> dict[str, Any]:
    """name -> entry point of every installed plug-in in `group` (not loaded)."""
    return {ep.name: ep for ep in entry_points(group=group)}


def is_spec(name: str) -> bool:
    """Whether `name` is a `package.module:Name` reference."""
    module, _, attr = name.partition(":")
    return bool(module) and bool(attr) and all(part.isidentifier() for part in (*module.split("."), *attr.split(".")))


def load_object(spec: str) -> Any:
    """The object `package.module:Name` names; the current folder is searched too."""
    module_name, _, attr = spec.partition(":")
    try:
        module = importlib.import_module(module_name)
    except ModuleNotFoundError as e:
        if os.getcwd() in sys.path or e.name != module_name.split(".")[0]:
            raise UsageError(f"{spec}: cannot import {module_name} ({e})") from None
        sys.path.insert(0, os.getcwd())  # as `python -m` does; worker processes inherit the path
        return load_object(spec)
    obj = module
    for part in attr.split("."):
        if not hasattr(obj, part):
            raise UsageError(f"{spec}: {module_name} has no {attr!r}")
        obj = getattr(obj, part)
    return obj


def find(name: str, group: str) -> Callable | None:
    """The factory of a plug-in by entry-point name or `package.module:Name`, or None."""
    eps = installed(group)
    if name in eps:
        return eps[name].load()
    return load_object(name) if is_spec(name) else None


def build(factory: Callable, options: Any, name: str) -> Any:
    """Call a plug-in's class or factory: with the options where it takes an argument, else without."""
    try:
        takes = bool(inspect.signature(factory).parameters)
    except (TypeError, ValueError):  # a builtin without a signature
        takes = True
    made = factory(options) if takes else factory()
    if not callable(getattr(made, "plan", None)) and not callable(getattr(made, "predict", None)):
        raise UsageError(f"{name} made a {type(made).__name__}, which has neither plan() nor predict()")
    return made


def check_planner(planner: Any, name: str) -> None:
    """A plug-in planner must plan and must not read the goal (see the module's docstring)."""
    if not callable(getattr(planner, "plan", None)):
        raise UsageError(f"{name} is not a planner: it has no plan(PlannerInput) -> list[str]")
    if getattr(planner, "reads_privileged", False):
        raise UsageError(f"{name} declares reads_privileged: only the built-in oracle may read the goal and the expert plan")
    if not isinstance(getattr(planner, "name", None), str):
        planner.name = name  # the name episode records and run identities give it
