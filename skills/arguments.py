"""Argument checks shared by the physical and the symbolic executor: verb, arity, ids, names.

Both executors call `check_arguments` before any precondition, so a wrong verb, a missing object
or a misnamed id gives the same INVALID_ARGUMENT sentence in physics and in symbols.
"""

from __future__ import annotations

from collections.abc import Mapping

from embodied.scene.catalog import canonical_class
from skills.actions import Action
from skills.results import FailureKind, SkillFailure
from skills.verbalize import shorten
from skills.verbs import VERBS as SKILLS


def check_arguments(action: Action, class_of: Mapping[int, str]) -> None:
    """Raise `SkillFailure(INVALID_ARGUMENT)` unless the verb exists, the arity matches and every
    id is a node of the right class. `class_of` maps node id -> class name."""
    verb = action.verb.upper()
    if verb not in SKILLS:
        raise SkillFailure(
            FailureKind.INVALID_ARGUMENT,
            "parse",
            f"[{shorten(action.verb, 24)}] is not a known action; valid actions: {', '.join(sorted(SKILLS))}",
        )
    spec = SKILLS[verb]
    if len(action.args) != spec.arity:
        raise SkillFailure(FailureKind.INVALID_ARGUMENT, "parse", f"[{verb}] takes {spec.arity} object(s), not {len(action.args)}")
    for i, node in enumerate(action.args):
        if node not in class_of:
            raise SkillFailure(FailureKind.INVALID_ARGUMENT, "parse", f"there is no object with id ({node})")
        if i < len(action.names) and action.names[i]:
            given, actual = action.names[i].lower(), class_of[node]
            if given != actual and canonical_class(given) != actual:
                raise SkillFailure(
                    FailureKind.INVALID_ARGUMENT, "parse", f"object ({node}) is a <{actual}>, not a <{shorten(action.names[i], 40)}>"
                )
