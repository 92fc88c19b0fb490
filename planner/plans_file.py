"""`PlansFilePlanner`: plans written elsewhere (a cluster, a hosted model), scored offline.

`embodied prompts export --split S --out prompts.jsonl` writes each task's prompt; a model run
anywhere answers it; `embodied evaluate --plans plans.jsonl --split S` scores the answers, one
plan a task, one-shot. A plans file holds one JSON object a line:

    {"task_id": "novel_scene/0007", "plan": ["[WALK] <fridge> (30)", "[OPEN] <fridge> (30)"]}

`plan` is a list of script lines or one string of them (a model's raw answer: split at newlines,
an `END` line and what follows, blank lines and code fences dropped: `text.script_lines`). Lines are not checked here: a malformed one is
executed as any planner's is and comes back as a feedback sentence. A line that is not such an
object, a task id given twice, or an id the split does not have is refused before any episode
runs, in one line that says where. The file's hash is the planner's `checkpoint_hash`, so a
resumed evaluation never mixes answers from two files.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

from embodied.errors import UsageError
from planner.base import PlannerInput, PlannerOptions
from planner.lm.text import script_lines


def _lines(plan: str | list, where: str) -> tuple[str, ...]:
    """A plan's script lines: a list of strings, or a string split at newlines; cut at `END`."""
    if isinstance(plan, str):
        plan = plan.splitlines()
    if not isinstance(plan, list) or not all(isinstance(x, str) for x in plan):
        raise UsageError(f'{where}: "plan" must be a list of script lines or one string of them')
    return tuple(script_lines(plan)[0])


def read_plans(path: Path) -> dict[str, tuple[str, ...]]:
    """task id -> plan lines of a plans file; `UsageError` names the first bad line."""
    path = Path(path)
    if not path.is_file():
        raise UsageError(f'plans file {path} is not a file; write one {{"task_id": ..., "plan": [...]}} object a line')
    plans: dict[str, tuple[str, ...]] = {}
    for n, text in enumerate(path.read_text(encoding="utf-8", errors="replace").splitlines(), 1):
        if not text.strip():
            continue
        where = f"{path}:{n}"
        try:
            row = json.loads(text)
        except json.JSONDecodeError as e:
            raise UsageError(f'{where}: not JSON ({e.msg}); write one {{"task_id": ..., "plan": [...]}} object a line') from None
        if not isinstance(row, dict) or not isinstance(row.get("task_id"), str) or "plan" not in row:
            raise UsageError(f'{where}: each line needs "task_id" (a string) and "plan"')
        if row["task_id"] in plans:
            raise UsageError(f"{where}: task {row['task_id']} has a plan already (line numbers start at 1)")
        plans[row["task_id"]] = _lines(row["plan"], where)
    if not plans:
        raise UsageError(f"plans file {path} holds no plans")
    return plans


def check_task_ids(plans: dict[str, tuple[str, ...]], split_ids: set[str], split: str) -> None:
    """Refuse plans for tasks the split does not have (a file for another split, a typo)."""
    unknown = sorted(set(plans) - split_ids)
    if unknown:
        shown = ", ".join(unknown[:3]) + (f" and {len(unknown) - 3} more" if len(unknown) > 3 else "")
        raise UsageError(f"the plans file has {len(unknown)} task ids split {split} does not have ({shown}); "
                         f"`embodied tasks list --split {split}` lists the valid ones")  # fmt: skip


def file_hash(path: Path) -> str:
    return hashlib.sha1(Path(path).read_bytes()).hexdigest()[:16]


class PlansFilePlanner:
    """The plan a file gives for each task; a task the file has no plan for gets the empty plan
    (it fails, and counts). Every call for one task gives the same plan: offline scoring is one-shot."""

    name = "plans"

    def __init__(self, options: PlannerOptions):
        if options.plans is None:
            raise UsageError("the plans planner reads a file: embodied evaluate --plans PLANS.jsonl")
        self.plans = read_plans(Path(options.plans))
        self.checkpoint_hash = file_hash(Path(options.plans))

    def plan(self, inp: PlannerInput) -> list[str]:
        return list(self.plans.get(inp.task_id, ()))
