"""Deterministic feedback sentences, naming objects as the script did.

[PUTIN] <apple> (12) <fridge> (5) failed: <fridge> (5) is closed.
"""

from __future__ import annotations

import re

from skills.actions import Action

_NODE = re.compile(r"\{node:(\d+)\}")
_ARG = re.compile(r"\{(\d)\}")


def label(action: Action, node_id: int, class_names: dict[int, str]) -> str:
    """`<name> (id)`, using the script's spelling when the node is one of the action's arguments."""
    if node_id in action.args:
        i = action.args.index(node_id)
        return f"<{action.name_of(i, class_names.get(node_id, 'object'))}> ({node_id})"
    return f"<{class_names.get(node_id, 'object')}> ({node_id})"


def fill(reason: str, action: Action, class_names: dict[int, str]) -> str:
    """Resolve `{0}`-style argument and `{node:ID}` placeholders into labels."""
    reason = _NODE.sub(lambda m: label(action, int(m.group(1)), class_names), reason)
    return _ARG.sub(
        lambda m: label(action, action.args[int(m.group(1))], class_names) if int(m.group(1)) < len(action.args) else m.group(0), reason
    )


def success_sentence(action: Action, class_names: dict[int, str]) -> str:
    return f"{action.script(_names(action, class_names))} succeeded."


def failure_sentence(action: Action, reason: str, class_names: dict[int, str]) -> str:
    text = fill(reason, action, class_names).rstrip(".")
    return f"{action.script(_names(action, class_names))} failed: {text}."


def _names(action: Action, class_names: dict[int, str]) -> dict[int, str]:
    return {n: class_names.get(n, "object") for n in action.args}
