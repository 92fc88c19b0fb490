"""`OraclePlanner`: the expert plan, and after a failure a fresh classical plan from the state now.

It reads the task's goal from `PlannerInput.privileged`, which only oracle planners may use, and
plans over the scene graph it is given (text data, not physics), so a closed-loop run with
feedback recovers from a failed skill by planning again from wherever the world ended up.
"""

from __future__ import annotations

from embodied.state.goals import GoalCondition
from embodied.state.symbolic import SymbolicState
from embodied.tasks.pddl import NoPlanError, expert_plan
from planner.base import PlannerInput


class OraclePlanner:
    name = "oracle"
    reads_privileged = True  # the goal and the expert plan

    def plan(self, inp: PlannerInput) -> list[str]:
        if not inp.feedback and inp.privileged.get("expert_plan"):
            return list(inp.privileged["expert_plan"])
        state = SymbolicState.from_graph(inp.scene_graph)
        goal = tuple(GoalCondition(r, int(n), t if r == "STATE" else int(t)) for r, n, t in inp.privileged["goal"])
        try:
            actions = expert_plan(state, goal, tuple(inp.privileged.get("tools", ())))
        except NoPlanError:
            return []
        names = {n: s.class_name for n, s in state.nodes.items()}
        return [a.script(names) for a in actions]
