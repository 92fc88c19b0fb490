"""The planner interface: text in, script lines out. A planner never sees MuJoCo.

A planner gets a `PlannerInput` (the task's title and description, the scene as text and as a
VirtualHome-style graph, the feedback sentences so far and its own earlier plans) and returns
script lines such as `[GRAB] <cup> (12)`. Lines need not be valid: a malformed line is executed
as feedback ("... is not a script line"), never as a crash.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol


@dataclass(frozen=True)
class PlannerInput:
    task_id: str
    title: str
    description: str
    scene_text: str  # `SymbolicState.describe()` of the current state
    scene_graph: dict  # `SymbolicState.to_graph()` of the current state (nodes, edges, robot_id)
    feedback: tuple[str, ...] = ()  # feedback sentences, oldest first
    previous_plans: tuple[tuple[str, ...], ...] = ()  # the plans already tried, oldest first
    privileged: dict = field(default_factory=dict)  # goal and expert plan: for oracle planners only

    def prompt(self) -> str:
        """The whole input as one text, for language-model planners."""
        parts = [f"Task: {self.title}", f"Description: {self.description}", "Scene:", self.scene_text]
        for i, (plan, fb) in enumerate(zip(self.previous_plans, self.feedback, strict=False)):
            parts += [f"Attempt {i + 1}:", *plan, f"Feedback: {fb}"]
        parts.append("Plan:")
        return "\n".join(parts)


class Planner(Protocol):
    name: str

    def plan(self, inp: PlannerInput) -> list[str]:
        """Script lines for the task, one action per line."""
        ...
