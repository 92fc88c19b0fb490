"""Deterministic feedback sentences, naming objects as the script did.

[PUTIN] <apple> (12) <fridge> (5) failed: <fridge> (5) is closed.
"""

from __future__ import annotations

import re
from dataclasses import replace

from skills.actions import Action

QUOTE_LIMIT = 80  # characters of a planner's own text (a line, a name, a verb) quoted back in a sentence
_NODE = re.compile(r"\{node:(\d+)\}")
_ARG = re.compile(r"\{(\d)\}")


def shorten(text: str, limit: int = QUOTE_LIMIT) -> str:
    """`text`, cut to `limit` characters with an ellipsis and a count of what was left out, so a
    planner's runaway line never becomes a runaway feedback sentence."""
    if len(text) <= limit:
        return text
    return f"{text[: limit - 1]}... ({len(text) - limit + 1} more characters)"


def shown(action: Action) -> Action:
    """`action` with its verb and script names shortened for a sentence."""
    return replace(action, verb=shorten(action.verb, 24), names=tuple(shorten(n, 40) for n in action.names))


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
    return f"{shown(action).script(_names(action, class_names))} succeeded."


def failure_sentence(action: Action, reason: str, class_names: dict[int, str]) -> str:
    action = shown(action)
    text = fill(reason, action, class_names).rstrip(".")
    return f"{action.script(_names(action, class_names))} failed: {text}."


def _names(action: Action, class_names: dict[int, str]) -> dict[int, str]:
    return {n: class_names.get(n, "object") for n in action.args}
