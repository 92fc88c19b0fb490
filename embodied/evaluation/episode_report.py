"""One episode in full for `report.md` (the demo's, or any `episode.json`): what the planner drafted,
what the world model said, what the robot did, and why the episode stopped.

Each planner call shows every draft of its inner loop (the lines that changed from the draft
before marked `+`), the world model's verdict, and whether its plan ran: executed (with the first
failing step or the unmet goal), or not, and why (the world model predicted a failure and the
planner re-planned with that sentence, or the plan repeated the one before). The video and the
floor plan are linked when they lie beside the report.
"""

from __future__ import annotations

from pathlib import Path

from embodied.episodes.ending import ended_sentence


def _settled(trace: dict) -> str:
    if trace.get("converged"):
        return "converged (the last draft repeats the one before)"
    return f"cycling with period {trace['cycle']}" if trace.get("cycle") else "stopped at the iteration cap"


def _drafts(trace: dict, previous: list[str] | None) -> list[str]:
    """Every draft of one call, the lines new against the draft before (the first draft: against the
    previous call's plan, `previous`) marked `+`."""
    lines, before = [], previous
    for k, draft in enumerate(trace.get("drafts", []), start=1):
        same = before is not None and list(draft) == list(before)
        if k == 1:
            note = " (the last plan: this call starts from it)" if same else ""
        else:
            note = " (the same as the one before: the fixed point)" if same else ""
        lines += [f"Draft {k}{note}:", "", "```"]
        lines += [("  " if before is not None and line in before else "+ ") + line for line in draft] or ["(empty)"]
        lines += ["```", ""]
        before = draft
    return lines


def _outcome(rnd: dict) -> str:
    if not rnd.get("executed", True):
        if rnd.get("feedback_source") == "wm":
            return "- not executed: the world model predicted a failure, so the planner re-planned with its sentence"
        return "- not executed: the plan is the one the planner tried before (`same_plan`), so it was not run again"
    steps = rnd.get("steps", [])
    ran = sum(s["success"] for s in steps)
    if rnd.get("failure"):
        return f"- executed: {ran} of {len(rnd['plan'])} steps ran, then {rnd['failure']}"
    if rnd.get("goal_unmet"):
        return f"- executed to the end ({ran} steps); goal not reached: {'; '.join(rnd['goal_unmet'])}"
    return f"- executed: all {ran} steps ran and the goal is reached"


def episode_section(record: dict, folder: Path | None = None) -> list[str]:
    """Markdown lines for one episode record; `folder` (where the report goes) links its video and floor plan."""
    lines = [f"## Episode {record.get('task_id', '')}: {record.get('title', '')}", ""]
    if folder is not None:
        links = [f"[{name}]({name})" for name in ("episode.mp4", "floorplan.png", "overview.png") if (Path(folder) / name).is_file()]
        lines += [f"Files: {', '.join(links)}" if links else "", ""]
        if (Path(folder) / "floorplan.png").is_file():
            lines += ["![floor plan](floorplan.png)", ""]
    previous = None
    for k, rnd in enumerate(record.get("rounds", []), start=1):
        trace = rnd.get("trace") or {}
        head = f"### Call {k} (environment round {rnd['round']})"
        if trace:
            head += f": {trace.get('inner_iterations')} inner iterations, {_settled(trace)}"
        lines += [head, ""]
        lines += _drafts(trace, previous) if trace.get("drafts") else ["```", *(rnd["plan"] or ["(an empty plan)"]), "```", ""]
        previous = rnd["plan"]
        if rnd.get("wm_asked"):
            lines.append(f"- world model: {rnd.get('wm_prediction') or 'predicts success'}")
        lines.append(_outcome(rnd))
        if rnd.get("feedback_source"):
            lines.append(f"- feedback to the planner from: {'the world model' if rnd['feedback_source'] == 'wm' else 'the executor'}")
        lines.append("")
    goal = record.get("goal", [])
    if goal:
        lines += ["Goal at the end:", "", *(f"- {'met' if g['holds'] else 'NOT met'}: {g['condition']}" for g in goal), ""]
    if "ended_because" in record:
        lines += [f"Ended ({record['ended_because']}): {ended_sentence(record)}.", ""]
    return lines
