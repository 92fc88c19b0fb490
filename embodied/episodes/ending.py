"""Why an episode ended, as a sentence a person reads on the console and in the report.

The record keeps the short `EndReason` (`ended_because`, counted in summaries); this says what it
means for the episode at hand: which step failed and why no re-plan followed it.
"""

from __future__ import annotations

from embodied.episodes.config import EndReason, Feedback

REASONS = {
    EndReason.SUCCESS: "every goal condition holds",
    EndReason.SAME_PLAN: "the planner returned the plan it had already tried, so it was not run again",
    EndReason.SCRIPT_DONE: "the script ran to its end short of the goal, with nothing left to feed back",
    EndReason.STEP_BUDGET: "the episode's budget of actions is used up",
    EndReason.PHYSICS: "the simulation blew up; the episode is scored on the state before it",
    EndReason.INTERNAL_ERROR: "a skill raised an error (a bug), reported as the step's failure",
}


def ended_sentence(record: dict) -> str:
    """`ended_because` of an episode record in words, naming the last executed plan's failure."""
    reason = EndReason(record["ended_because"])
    if reason is not EndReason.BUDGET:
        return REASONS[reason]
    last = next((r for r in reversed(record["rounds"]) if r.get("executed")), None)
    if last is None or not (last.get("failure") or last.get("goal_unmet")):
        return "no re-plan was left"
    what = f"the plan failed: {last['failure']}" if last.get("failure") else "the script ran to its end short of the goal"
    if record.get("feedback") == Feedback.NONE:
        return f"{what}; feedback is off (--feedback none), so nothing went back to the planner"
    k = record.get("max_corrections", 0)
    if not k:
        return f"{what}; no re-plan was allowed (--max-corrections 0)"
    return f"{what}; all {k} re-plans (--max-corrections {k}) are used up"
