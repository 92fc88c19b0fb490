"""A planner written outside the package, loaded by name (`planner.plugins`):

    embodied evaluate --planner examples.my_planner:NamedObjectsPlanner --split train --episodes 20 --symbolic \
        --feedback env --max-corrections 2 --json runs/eval/my_planner.json

It shows the three things a planner deals with: `PlannerInput` (the task's words, the scene as a
VirtualHome-style graph, the feedback sentences and its own earlier plans), the lines it returns
(malformed ones come back as feedback, never as a crash), and a `PlanTrace` in `last_trace` so
that its costs appear in the summary beside the built-in planners'. It walks to every object the
task's words name and grabs the first prop among them; after a failure it leaves out the line the
sentence names. (It solves little: it is a template, not a baseline.)
"""

from __future__ import annotations

from planner.base import PlannerInput, PlannerOptions, PlanTrace


class NamedObjectsPlanner:
    name = "named-objects"  # what episode records call it

    def __init__(self, options: PlannerOptions):
        self.options = options  # --checkpoint, --max-iters, --history, --restarts, if it cares
        self.last_trace: PlanTrace | None = None

    def plan(self, inp: PlannerInput) -> list[str]:
        words = f"{inp.title} {inp.description}".lower().replace(" ", "")
        named = [n for n in inp.scene_graph["nodes"] if n.get("kind") in ("prop", "fixture") and n["class_name"] in words]
        lines = [f"[WALK] <{n['class_name']}> ({n['id']})" for n in named]
        prop = next((n for n in named if n.get("kind") == "prop"), None)
        if prop is not None:
            lines += [f"[WALK] <{prop['class_name']}> ({prop['id']})", f"[GRAB] <{prop['class_name']}> ({prop['id']})"]
        failed = {sentence.split(" failed:")[0] for sentence in inp.feedback}  # "<line> failed: <why>"
        lines = [line for line in lines if line not in failed]
        self.last_trace = PlanTrace(drafts=(tuple(lines),), converged=True, forward_passes=0, generated_tokens=0)
        return lines
