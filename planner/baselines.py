"""Text-only baselines. They read the task's words and the scene text; nothing privileged.

- `keyword`: finds the objects the description names in the scene, then walks to each, grabs
  the first graspable one and puts it on or in the last named receptacle, and switches on or
  opens what the words ask for. A floor for what a planner with no reasoning achieves.
- `noop`: writes no lines (SR counts goals that already hold: zero on every generated task).
"""

from __future__ import annotations

import re

from embodied.tasks.query import DISPLAY_NAMES
from planner.base import PlannerInput

_LABEL = re.compile(r"<(?P<cls>[a-z_]+)> \((?P<id>\d+)\)")


def _scene_objects(inp: PlannerInput) -> list[tuple[str, int, dict]]:
    return [(n["class_name"], int(n["id"]), n) for n in inp.scene_graph["nodes"] if n.get("kind") in ("prop", "fixture")]


def mentioned(inp: PlannerInput) -> list[tuple[str, int, dict]]:
    """Scene objects whose class (or its everyday name) appears in the title or description, in order of mention."""
    text = f"{inp.title}. {inp.description}".lower()
    found = []
    for cls, node, data in _scene_objects(inp):
        words = [cls, DISPLAY_NAMES.get(cls, cls).lower()]
        pos = min((text.find(w) for w in words if text.find(w) >= 0), default=-1)
        if pos >= 0:
            found.append((pos, cls, node, data))
    found.sort()
    seen, out = set(), []
    for _, cls, node, data in found:  # first instance of each class only
        if cls not in seen:
            seen.add(cls)
            out.append((cls, node, data))
    return out


class KeywordPlanner:
    name = "keyword"

    def plan(self, inp: PlannerInput) -> list[str]:
        objs = mentioned(inp)
        text = f"{inp.title} {inp.description}".lower()
        label = lambda o: f"<{o[0]}> ({o[1]})"  # noqa: E731
        props = [o for o in objs if "GRABBABLE" in o[2]["properties"]]
        hosts = [o for o in objs if o[2]["kind"] == "fixture" and {"SURFACES", "CONTAINERS"} & set(o[2]["properties"])]
        lines = []
        if props and hosts:
            target = hosts[-1]
            verb = "PUTIN" if "CONTAINERS" in target[2]["properties"] and (" in " in text or "inside" in text) else "PUTBACK"
            if verb == "PUTIN" and "CAN_OPEN" in target[2]["properties"]:
                lines += [f"[WALK] {label(target)}", f"[OPEN] {label(target)}"]
            lines += [f"[WALK] {label(props[0])}", f"[GRAB] {label(props[0])}", f"[WALK] {label(target)}",
                      f"[{verb}] {label(props[0])} {label(target)}"]  # fmt: skip
        for o in objs:
            if "HAS_SWITCH" in o[2]["properties"] and re.search(r"\b(on|start|run|heat|brew)\b", text):
                lines += [f"[WALK] {label(o)}", f"[SWITCHON] {label(o)}"]
        return lines


class NoopPlanner:
    name = "noop"

    def plan(self, inp: PlannerInput) -> list[str]:
        return []
