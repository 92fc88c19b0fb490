"""`report.md`'s episode section: each call's drafts with what changed, the world model's verdict,
why a round was not executed, and why the episode ended; the video and floor plan linked."""

from embodied.episodes.config import EpisodeConfig, Feedback
from embodied.episodes.runner import run_episode
from embodied.evaluation.episode_report import episode_section
from planner.base import PlanTrace
from tests.support.kitchen import IDS, SPEC, kitchen_task


class TracedPlanner:
    """Returns the given plans in turn, each with a trace whose drafts end on it."""

    name = "traced"

    def __init__(self, *plans):
        self.plans, self.calls, self.last_trace = list(plans), 0, None

    def plan(self, inp):
        plan = self.plans[min(self.calls, len(self.plans) - 1)]
        self.calls += 1
        first = [plan[0]]
        self.last_trace = PlanTrace((tuple(first), tuple(plan), tuple(plan)), True, 3, 30)
        return list(plan)


class FirstPlanFails:
    """A world model that predicts the first plan it is shown fails, and every later one succeeds."""

    name = "first-fails"

    def __init__(self):
        self.seen = 0

    def predict(self, inp, plan):
        self.seen += 1
        return f"{plan[-1]} failed: predicted." if self.seen == 1 else None


def test_the_episode_section_shows_drafts_verdicts_and_why_it_ended(tmp_path):
    task = kitchen_task()
    bad = (f"[WALK] <apple> ({IDS['apple']})", f"[GRAB] <apple> ({IDS['apple']})")
    planner = TracedPlanner(bad, task.expert_plan)
    cfg = EpisodeConfig(symbolic=True, feedback=Feedback.ENV_WM, max_corrections=2)
    record = run_episode(task, planner, cfg, scene=SPEC, world_model=FirstPlanFails())
    (tmp_path / "floorplan.png").write_bytes(b"png")
    text = "\n".join(episode_section(record, tmp_path))
    assert "Draft 1:" in text and "Draft 3 (the same as the one before: the fixed point):" in text
    assert f"+ [GRAB] <apple> ({IDS['apple']})" in text  # new in draft 2
    assert "- world model: [GRAB] <apple>" in text  # its verdict on the first plan (env+wm runs the re-plan without asking again)
    assert "not executed: the world model predicted a failure" in text
    assert "Ended (success): every goal condition holds." in text and "[floorplan.png](floorplan.png)" in text


def test_a_repeated_plan_says_it_was_not_run_again():
    task = kitchen_task()
    bad = (f"[WALK] <apple> ({IDS['apple']})", f"[PUTIN] <apple> ({IDS['apple']}) <kitchencabinet> ({IDS['cabinet']})")
    record = run_episode(task, TracedPlanner(bad), EpisodeConfig(symbolic=True, feedback=Feedback.ENV, max_corrections=2), scene=SPEC)
    text = "\n".join(episode_section(record))
    assert "executed: 1 of 2 steps ran, then" in text and "(`same_plan`), so it was not run again" in text
    assert "Ended (same_plan): the planner returned the plan it had already tried" in text


def test_the_plots_say_when_nothing_failed_and_count_in_whole_steps():
    import matplotlib.pyplot as plt

    from embodied.evaluation.report import failures_figure, skills_figure

    fig = failures_figure([{"failure_kinds": {}}])
    ax = fig.axes[0]
    assert not ax.axison and any(t.get_text() == "no step failed" for t in ax.texts)
    fig = skills_figure([{"skill_outcomes": {"WALK": {"success": 3}, "GRAB": {"success": 1, "GRASP_FAILED": 1}}}])
    fig.canvas.draw()
    ticks = fig.axes[0].get_xticks()
    assert len(ticks) and all(float(t).is_integer() for t in ticks)
    plt.close("all")


def test_the_agreement_column_says_n_a_where_it_is_not_measured(tmp_path):
    import json

    from embodied.evaluation.report import write_report

    summary = {"planner": "noop", "split": "train", "episodes": 1, "sr": 0.0, "gcr": 0.0, "exec": 1.0, "mode": "symbolic"}
    (tmp_path / "noop.json").write_text(json.dumps(summary))
    row = next(line for line in write_report(tmp_path).read_text().splitlines() if line.startswith("| noop |"))
    assert row.endswith("| n/a |")
