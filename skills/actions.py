"""Typed actions: a verb and node ids. Skills take these, never script text.

`names` carries the object names exactly as the script wrote them (for example `food_apple`), so
feedback can name objects the way the planner did; by default the catalog class name is used.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Action:
    verb: str
    args: tuple[int, ...] = ()
    names: tuple[str, ...] = ()

    def name_of(self, i: int, fallback: str) -> str:
        return self.names[i] if i < len(self.names) and self.names[i] else fallback

    def script(self, class_names: dict[int, str] | None = None) -> str:
        """The action as a script line, e.g. `[PUTIN] <apple> (12) <fridge> (5)`."""
        parts = [f"[{self.verb}]"]
        for i, node in enumerate(self.args):
            fallback = (class_names or {}).get(node, "object")
            parts.append(f"<{self.name_of(i, fallback)}> ({node})")
        return " ".join(parts)
