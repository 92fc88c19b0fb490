"""Offline evaluation: `embodied prompts export` writes the prompts evaluate would draw, and
`embodied evaluate --plans` scores a file of answers, refusing what it cannot score."""

import json

import pytest

from embodied.cli import main
from embodied.evaluation.evaluate import EvalConfig, select_tasks
from embodied.tasks.splits import split_tasks
from planner.lm.text import prompt_text


def _export(small_dataset, tmp_path, episodes=4):
    out = tmp_path / "prompts.jsonl"
    argv = ["prompts", "export", "--split", "novel_scene", "--dataset", small_dataset, "--episodes", str(episodes), "--out", str(out)]
    assert main(argv) == 0
    return [json.loads(line) for line in out.read_text().splitlines()]


def test_export_writes_the_tasks_evaluate_draws_with_the_planners_prompt(small_dataset, tmp_path):
    rows = _export(small_dataset, tmp_path)
    drawn = select_tasks(EvalConfig(planner="noop", split="novel_scene", episodes=4, dataset=small_dataset))
    assert [r["task_id"] for r in rows] == [t.id for t in drawn]
    for row, task in zip(rows, drawn, strict=True):
        assert row["title"] == task.title and task.description in row["prompt"]
        assert row["messages"] == [{"role": "user", "content": row["prompt"]}]
        assert row["prompt"].startswith(prompt_text(task.title, task.description, {"nodes": [], "edges": [], "robot_id": 0})[:40])
        assert "The draft plan:\nNull" in row["prompt"]


def test_scoring_a_plans_file_expert_plans_succeed_and_a_bad_line_is_feedback(small_dataset, tmp_path, capsys):
    rows = _export(small_dataset, tmp_path)
    tasks = {t.id: t for t in split_tasks("novel_scene", small_dataset)}
    plans = tmp_path / "plans.jsonl"
    lines = [
        {"task_id": rows[0]["task_id"], "plan": list(tasks[rows[0]["task_id"]].expert_plan)},
        {"task_id": rows[1]["task_id"], "plan": "\n".join(tasks[rows[1]["task_id"]].expert_plan) + "\nEND\n[WALK] <nowhere> (1)"},
        {"task_id": rows[2]["task_id"], "plan": ["this is not a script line", *tasks[rows[2]["task_id"]].expert_plan]},
    ]  # rows[3]: no plan at all
    plans.write_text("".join(json.dumps(x) + "\n" for x in lines))
    out = tmp_path / "offline.json"
    argv = ["evaluate", "--plans", str(plans), "--split", "novel_scene", "--dataset", small_dataset, "--episodes", "4",
            "--symbolic", "--json", str(out)]  # fmt: skip
    assert main(argv) == 0
    assert "1 of 4 tasks had no plan" in capsys.readouterr().err and json.loads(out.read_text())["tasks_without_plan"] == 1
    records = {r["task_id"]: r for r in map(json.loads, out.with_suffix(".episodes.jsonl").read_text().splitlines())}
    assert records[rows[0]["task_id"]]["sr"] == 1.0 and records[rows[1]["task_id"]]["sr"] == 1.0  # END cuts the rest
    bad = records[rows[2]["task_id"]]
    assert bad["sr"] == 0.0 and "script line" in bad["rounds"][0]["failure"]
    assert records[rows[3]["task_id"]]["sr"] == 0.0
    assert json.loads(out.read_text())["sr"] == 0.5


@pytest.mark.parametrize(
    ("content", "extra", "says"),
    [
        ('{"task_id": "no-such-task", "plan": []}\n', [], "does not have (no-such-task)"),
        ("not json\n", [], ":1: not JSON"),
        ('{"plan": []}\n', [], 'needs "task_id"'),
        (None, ["--feedback", "env", "--max-corrections", "2"], "one plan a task"),
        (None, ["--planner", "oracle"], "cannot be given with --planner oracle"),
    ],
)
def test_bad_plans_files_and_flags_are_refused_in_one_line(small_dataset, tmp_path, capsys, content, extra, says):
    task = split_tasks("novel_scene", small_dataset)[0]
    plans = tmp_path / "plans.jsonl"
    plans.write_text(content if content is not None else json.dumps({"task_id": task.id, "plan": list(task.expert_plan)}) + "\n")
    argv = ["evaluate", "--plans", str(plans), "--split", "novel_scene", "--dataset", small_dataset, "--symbolic",
            "--json", str(tmp_path / "o.json"), *extra]  # fmt: skip
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and says in err[0]
    assert not (tmp_path / "o.json").exists()


@pytest.mark.parametrize(
    ("flags", "says"),
    [
        (["--planner", "supervised", "--model", "m", "--checkpoint", "c"], "give one"),
        (["--planner", "supervised", "--lora", "adapter"], "give --model too"),
        (["--planner", "tree-planner", "--tree-samples", "0"], "tree_samples must be 1 or more"),
        (["--planner", "openai-compatible", "--timeout", "0"], "timeout must be more than 0"),
        (["--planner", "openai-compatible", "--api-model", "m"], "needs --base-url"),
    ],
)
def test_bring_your_own_flags_are_checked_before_any_episode(small_dataset, tmp_path, capsys, flags, says):
    (tmp_path / "c").mkdir()
    argv = ["evaluate", "--split", "novel_scene", "--dataset", small_dataset, "--symbolic", "--json", str(tmp_path / "o.json"), *flags]
    argv = [str(tmp_path / "c") if x == "c" else x for x in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and says in err[0], err
