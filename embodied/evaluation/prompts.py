"""Each task's prompt as a file, for models that run elsewhere (`embodied prompts export`).

    embodied prompts export --split novel_scene --out runs/prompts/novel_scene.jsonl

One JSON object a line: `task_id`, `title`, `description`, `scene_text` (the symbolic start state
as every planner's `PlannerInput.scene_text` has it), `prompt` (the text the learned planners read
for a first plan: instruction, task, scene lines, no feedback, the `Null` draft; scene ids as they
are) and `messages` (the same prompt as one chat turn, for chat APIs). The tasks are the ones
`embodied evaluate` draws for the same `--split`, `--episodes` and `--seed`, in that order, so
`embodied evaluate --plans` with the same flags scores exactly them. The answers go back as a plans
file (`planner.plans_file`).
"""

from __future__ import annotations

import json
from pathlib import Path

from embodied.state.declared import declared_state
from embodied.tasks.spec import TaskSpec, task_scene
from planner.lm.text import prompt_text


def task_prompt(task: TaskSpec, history: int = 3) -> dict:
    """The export record of one task, from its declared start state (what a symbolic episode starts from)."""
    state = declared_state(task_scene(task))
    prompt = prompt_text(task.title, task.description, state.to_graph(), (), history, None)
    return {"task_id": task.id, "title": task.title, "description": task.description, "scene_text": state.describe(),
            "prompt": prompt, "messages": [{"role": "user", "content": prompt}]}  # fmt: skip


def export_prompts(tasks: list[TaskSpec], out: Path) -> int:
    """Write one record per task to `out` (JSONL); the number written."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with out.open("w") as f:
        for task in tasks:
            f.write(json.dumps(task_prompt(task)) + "\n")
    return len(tasks)
