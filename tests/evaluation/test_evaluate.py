"""`embodied evaluate`: summaries with the paper's metrics, JSONL that resumes, parallel workers and
Ray's local mode giving the same results, reports with plots, and the text commands."""

import json

import pytest

from embodied.cli import main
from embodied.episodes.runner import EpisodeConfig
from embodied.errors import UsageError
from embodied.evaluation.evaluate import EvalConfig, evaluate, load_records, select_tasks


@pytest.fixture
def dataset(small_dataset: str) -> str:
    return small_dataset


def _cfg(dataset, **kw):
    return EvalConfig(**{"planner": "oracle", "split": "train", "dataset": dataset, "episode": EpisodeConfig(symbolic=True), **kw})


def test_symbolic_oracle_is_perfect_and_resumes(dataset, tmp_path):
    out = tmp_path / "eval" / "oracle.json"
    first = evaluate(_cfg(dataset, episodes=3), out, progress=False)
    assert first["episodes"] == 3 and first["resumed_episodes"] == 0
    assert (first["sr"], first["gcr"], first["exec"]) == (1.0, 1.0, 1.0)
    again = evaluate(_cfg(dataset, episodes=5), out, progress=False)
    assert again["episodes"] == 5 and again["resumed_episodes"] == 3
    records = load_records(out.with_suffix(".episodes.jsonl"))
    assert len(records) == 5 and len({r["task_id"] for r in records}) == 5
    for name in ("report.md", "success_by_split.png", "failure_kinds.png", "skill_outcomes.png", "oracle.manifest.json"):
        assert (out.parent / name).exists(), name
    assert "| oracle | train | symbolic |" in (out.parent / "report.md").read_text()
    summary = json.loads(out.read_text())
    assert {"sr", "gcr", "exec", "episodes", "wall_s_per_episode"} <= summary.keys()


def test_world_model_feedback_runs_through_evaluate_and_reports_its_costs(dataset, tmp_path, capsys):
    """`--feedback env+wm --world-model symbolic` reaches every episode: the oracle's plans are
    checked (one world-model call per executed round) and the report lists the new costs."""
    out = tmp_path / "wm" / "oracle.json"
    argv = ["evaluate", "--planner", "oracle", "--split", "train", "--dataset", dataset, "--symbolic", "--episodes", "2",
            "--feedback", "env+wm", "--max-corrections", "1", "--world-model", "symbolic", "--replan-from", "reset",
            "--history", "2", "--json", str(out)]  # fmt: skip
    assert main(argv) == 0, capsys.readouterr().err
    summary = json.loads(out.read_text())
    assert (summary["sr"], summary["exec_lax"], summary["wm_calls_per_episode"]) == (1.0, 1.0, 1.0)
    assert summary["world_model"] == {"name": "symbolic", "checkpoint": None} and summary["replan_from"] == "reset"
    assert summary["planner_options"]["history"] == 2 and summary["mean_inner_iterations"] is None
    records = load_records(out.with_suffix(".episodes.jsonl"))
    assert all(r["rounds"][0]["wm_asked"] and r["world_model"] == "symbolic" for r in records)
    report = (out.parent / "report.md").read_text()
    assert "Exec (lax)" in report and "inner iterations / call" in report and "env+wm K=1 reset" in report
    assert "measured on the oracle's physical episodes only (n/a otherwise)" in report  # what the agreement column is


@pytest.mark.slow
def test_baselines_are_worse_than_the_oracle(dataset, tmp_path):
    keyword = evaluate(_cfg(dataset, planner="keyword"), tmp_path / "keyword.json", progress=False)
    noop = evaluate(_cfg(dataset, planner="noop"), tmp_path / "noop.json", progress=False)
    assert noop["sr"] == 0.0 and noop["exec"] == 1.0  # nothing to execute, nothing achieved
    assert keyword["sr"] < 1.0


@pytest.mark.slow
def test_workers_and_ray_agree_with_serial(dataset, tmp_path):
    serial = evaluate(_cfg(dataset, planner="keyword"), tmp_path / "a" / "s.json", progress=False)
    pooled = evaluate(_cfg(dataset, planner="keyword", workers=2), tmp_path / "b" / "s.json", progress=False)
    keys = ("episodes", "sr", "gcr", "exec", "failure_kinds", "skill_outcomes")
    assert {k: serial[k] for k in keys} == {k: pooled[k] for k in keys}
    pytest.importorskip("ray")
    on_ray = evaluate(
        _cfg(dataset, planner="keyword", backend="ray", workers=2), tmp_path / "c" / "s.json", progress=False
    )  # a local Ray instance
    assert {k: serial[k] for k in keys} == {k: on_ray[k] for k in keys}


def test_episode_selection_is_seeded(dataset):
    a = [t.id for t in select_tasks(_cfg(dataset, episodes=4, seed=1))]
    assert a == [t.id for t in select_tasks(_cfg(dataset, episodes=4, seed=1))]
    assert sorted(a) != sorted(t.id for t in select_tasks(_cfg(dataset, episodes=4, seed=2))) or len(a) < 4


def test_bad_names_list_the_valid_ones(dataset):
    with pytest.raises(ValueError, match="valid splits"):
        EvalConfig(split="test")
    from planner.registry import make_planner

    with pytest.raises(UsageError, match="valid planners"):
        make_planner("gpt")


def test_run_and_tasks_commands(dataset, tmp_path, capsys):
    assert main(["tasks", "list", "--split", "train", "--dataset", dataset]) == 0
    listing = capsys.readouterr().out
    task_id = listing.split()[0]
    from embodied.tasks.splits import split_tasks

    task = next(t for t in split_tasks("train", dataset) if t.id == task_id)
    plan = tmp_path / "plan.txt"
    plan.write_text("# my plan\n" + "\n".join(task.expert_plan[:-1]) + "\n[DANCE] <floor> (1)\n")
    out = tmp_path / "run.json"
    assert main(["run", "--task", task_id, "--plan", str(plan), "--symbolic", "--dataset", dataset, "--json", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "[DANCE]" in printed and "valid actions" in printed
    assert "ended (budget): the plan failed: " in printed and "feedback is off (--feedback none)" in printed  # what ended it
    assert "s sim" not in printed  # a symbolic step takes no simulated time: none is printed
    record = json.loads(out.read_text())
    assert record["exec"] == 0.0 and record["env_interactions"] == len(task.expert_plan) - 1


def test_feedback_without_max_corrections_gets_the_papers_k_and_says_so(dataset, tmp_path, capsys):
    out = tmp_path / "fb.json"
    argv = ["evaluate", "--planner", "noop", "--split", "train", "--episodes", "1", "--symbolic", "--dataset", dataset]
    assert main([*argv, "--feedback", "env", "--json", str(out)]) == 0
    assert json.loads(out.read_text())["max_corrections"] == 10 and "--max-corrections N to change" in capsys.readouterr().err
    assert main([*argv, "--json", str(tmp_path / "none.json")]) == 0  # without feedback there is nothing to correct
    assert json.loads((tmp_path / "none.json").read_text())["max_corrections"] == 0
