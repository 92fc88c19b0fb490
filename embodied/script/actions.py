"""Script lines as typed actions: `parse_action("[GRAB] <cup> (3)")` is `Action("GRAB", (3,), ("cup",))`.

The one way from text to what skills and executors take; a line that cannot be read comes back as
the `ParseIssue` whose sentence the planner is told. No physics here, so the planner side (a world
model wording its predictions) reads lines exactly as the episode runner does.
"""

from __future__ import annotations

from embodied.script.parser import ParseIssue, ScriptLine, parse_line
from skills.actions import Action
from skills.verbalize import shorten


def to_action(line: ScriptLine, bindings: dict[str, int] | None = None) -> Action | ParseIssue:
    """A parsed line as an action; a program-local id that `bindings` does not resolve is an issue."""
    nodes = []
    for arg in line.args:
        node = arg.node(bindings)
        if node is None:
            shown = f'In "{shorten(str(line))}", ({shorten(arg.id, 24)})'
            return ParseIssue(str(line), f"{shown} is not an object id of this scene; ids are integers such as (12).")
        nodes.append(node)
    return Action(line.verb, tuple(nodes), tuple(a.name for a in line.args))


def parse_action(text: str) -> Action | ParseIssue:
    """A script line as an action, or the issue that makes it unreadable."""
    parsed = parse_line(text)
    return to_action(parsed) if isinstance(parsed, ScriptLine) else parsed
