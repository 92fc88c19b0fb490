"""Parse and write VirtualHome script lines: `[VERB] <name> (id)` and `[VERB] <a> (id) <b> (id)`.

- Verbs are matched in any case (`[walk]`, `[Walk]`, `[WALK]`) and written upper case.
- Ids are numbers as VirtualHome writes them: `(3)` is scene node 3; `(1.1002)` is a
  program-local instance (instance 1002 of program object 1), which names a scene node only
  through a `bindings` map from id text to node id (the VirtualHome importer supplies one).
- The number of objects is checked against the verb's arity (`skills.registry`).

A line that cannot be read is never an exception: `parse_line` returns a `ParseIssue` whose
`message` names the line and what is valid, and the episode runner hands that sentence back to
the planner as feedback.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from functools import cache

from skills.verbalize import shorten

_LINE = re.compile(r"^\s*\[(?P<verb>[A-Za-z_]+)\]\s*(?P<rest>.*?)\s*$")
_ARG = re.compile(r"<(?P<name>[^<>()]+)>\s*\((?P<id>\s*\d+(?:\.\d+)?\s*)\)")
_STEP_PREFIX = re.compile(r"^\s*(?:step\s*)?\d+\s*[.):]\s*", re.IGNORECASE)


@cache
def verb_arities() -> dict[str, int]:
    """Verb -> number of objects, from the skill registry (the single source of truth)."""
    from skills.verbs import VERBS

    return {verb: spec.arity for verb, spec in VERBS.items()}


@dataclass(frozen=True)
class ScriptArg:
    """One `<name> (id)` argument. `id` keeps VirtualHome's text form, e.g. '12' or '1.1002'."""

    name: str
    id: str

    def node(self, bindings: Mapping[str, int] | None = None) -> int | None:
        """The scene node id: through `bindings` when given, else the integer id itself."""
        if bindings is not None and self.id in bindings:
            return bindings[self.id]
        return int(self.id) if self.id.isdigit() else None

    def __str__(self) -> str:
        return f"<{self.name}> ({self.id})"


@dataclass(frozen=True)
class ScriptLine:
    verb: str
    args: tuple[ScriptArg, ...] = ()

    def __str__(self) -> str:
        return format_line(self)


@dataclass(frozen=True)
class ParseIssue:
    """A line that is not a valid script line. `message` is the feedback sentence."""

    line: str
    message: str


def format_line(line: ScriptLine) -> str:
    """`[PUTIN] <apple> (12) <fridge> (5)`."""
    return " ".join([f"[{line.verb}]", *(str(a) for a in line.args)])


def parse_line(text: str, arities: Mapping[str, int] | None = None) -> ScriptLine | ParseIssue:
    """One script line, or a `ParseIssue` saying what is wrong and what is valid."""
    arities = verb_arities() if arities is None else arities
    raw = text.strip()
    shown = shorten(raw)
    m = _LINE.match(_STEP_PREFIX.sub("", raw, count=1))
    if m is None:
        return ParseIssue(raw, f'The line "{shown}" is not a script line; write lines like "[GRAB] <cup> (3)".')
    verb = m.group("verb").upper()
    if verb not in arities:
        valid = ", ".join(sorted(arities))
        verb_shown = shorten(m.group("verb"), 24)
        return ParseIssue(raw, f'The line "{shown}" uses [{verb_shown}], which is not a known action; valid actions: {valid}.')
    rest = m.group("rest")
    args = tuple(ScriptArg(a.group("name").strip(), a.group("id").strip()) for a in _ARG.finditer(rest))
    leftover = _ARG.sub("", rest).strip()
    if leftover:
        what = f'The line "{shown}" has text that is not an object ("{shorten(leftover, 40)}")'
        return ParseIssue(raw, f'{what}; objects are written "<name> (id)", e.g. "<cup> (3)".')
    if len(args) != arities[verb]:
        return ParseIssue(raw, f'The line "{shown}" gives [{verb}] {len(args)} object(s); [{verb}] takes {_count(arities[verb])}.')
    return ScriptLine(verb, args)


def parse_script(text: str | Iterable[str], arities: Mapping[str, int] | None = None) -> list[ScriptLine | ParseIssue]:
    """Parse a whole script (a string with one line per line, or a list of lines).

    Blank lines and `#` comments are skipped; every other line yields a `ScriptLine` or a `ParseIssue`.
    """
    lines = text.splitlines() if isinstance(text, str) else list(text)
    return [parse_line(s, arities) for s in lines if s.strip() and not s.strip().startswith("#")]


def _count(n: int) -> str:
    return {0: "no objects", 1: "one object", 2: "two objects"}.get(n, f"{n} objects")
