"""Evaluation runs refuse loudly instead of printing a wrong figure: bad flags and datasets are
refused before any episode, a resume reuses only episodes of the same run, a half-written last
line is dropped and run again, a second run on one output is refused, a dead worker loses only
its own episode, Ctrl-C keeps what is done, and plan files that are not text are refused."""

import json
import os
import signal
import time
from pathlib import Path

import pytest

import embodied.evaluation.evaluate as evaluate_module
from embodied.cli import main
from embodied.episodes.runner import EpisodeConfig
from embodied.errors import RunConflict
from embodied.evaluation.episode_log import EpisodeLog
from embodied.evaluation.evaluate import EvalConfig, evaluate, load_records
from embodied.evaluation.parallel import run_jobs
from embodied.tasks.splits import split_tasks


@pytest.fixture
def dataset(small_dataset: str) -> str:
    return small_dataset


def _cfg(dataset, **kw):
    return EvalConfig(**{"planner": "keyword", "split": "train", "dataset": dataset, "episodes": 3, "episode": EpisodeConfig(symbolic=True),
                         **kw})  # fmt: skip


def _evaluate_cli(dataset, out, *extra) -> list[str]:
    return [
        "evaluate",
        "--planner",
        "keyword",
        "--split",
        "train",
        "--dataset",
        dataset,
        "--symbolic",
        "--episodes",
        "3",
        "--json",
        str(out),
        *extra,
    ]


def _one_line_refusal(capsys, rc: int, words: str) -> None:
    err = capsys.readouterr().err
    assert rc == 2, err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    assert words in err, err


# ---- a resume reuses only episodes of the same run ------------------------------------------------
def test_a_resume_refuses_the_episodes_of_another_run_and_fresh_starts_over(dataset, tmp_path, capsys):
    out = tmp_path / "m.json"
    first = evaluate(_cfg(dataset), out, progress=False)
    assert first["episodes"] == 3 and first["resumed_episodes"] == 0
    records = load_records(out.with_suffix(".episodes.jsonl"))
    assert all(r["run"]["planner"] == "keyword" and r["task_fingerprint"] for r in records)
    assert evaluate(_cfg(dataset), out, progress=False)["resumed_episodes"] == 3  # the same run resumes
    rc = main(_evaluate_cli(dataset, out, "--planner", "noop", "--feedback", "env", "--max-corrections", "1"))
    _one_line_refusal(capsys, rc, "planner: keyword -> noop")
    with pytest.raises(RunConflict, match="episode.symbolic: True -> False"):
        evaluate(_cfg(dataset, episode=EpisodeConfig()), out, progress=False)
    noop = evaluate(_cfg(dataset, planner="noop"), out, progress=False, fresh=True)
    assert noop["resumed_episodes"] == 0 and noop["planner"] == "noop" and noop["sr"] == 0.0
    assert {r["run"]["planner"] for r in load_records(out.with_suffix(".episodes.jsonl"))} == {"noop"}
    assert out.with_name("m.episodes.jsonl.prev").exists()  # the old log is kept aside, not deleted


def test_the_run_identity_changes_with_the_planner_options_and_the_world_model(dataset, tmp_path, monkeypatch):
    from dataclasses import replace

    import planner.world_models as world_models
    from embodied.evaluation.evaluate import prepare
    from planner.base import PlannerOptions

    class Retrained(world_models.SymbolicWorldModel):  # the same name, other weights
        checkpoint_hash = "feedc0de"

    monkeypatch.setitem(world_models.WORLD_MODELS, "retrained", Retrained)
    wm = EpisodeConfig(symbolic=True, feedback="wm", max_corrections=1)
    base = _cfg(dataset, episode=wm, world_model="symbolic")
    variants = [(replace(base, planner_options=PlannerOptions(history=1)), "planner_options.history"),
                (replace(base, planner_options=PlannerOptions(max_iters=5)), "planner_options.max_iters"),
                (replace(base, planner_options=PlannerOptions(checkpoint=str(tmp_path))), "planner_options.checkpoint"),
                (replace(base, world_model="retrained"), "world_model.checkpoint"),
                (replace(base, episode=replace(wm, feedback="env+wm")), "episode.feedback"),
                (replace(base, episode=replace(wm, replan_from="reset")), "episode.replan_from")]  # fmt: skip
    ours = prepare(base, tmp_path / "m.json").identity
    assert ours.world_model == {"name": "symbolic", "checkpoint": None}
    for cfg, field in variants:
        diff = prepare(cfg, tmp_path / "m.json").identity.differences(ours.to_json())
        assert [d.split(":")[0] for d in diff] == [field], diff
    assert prepare(_cfg(dataset, world_model="symbolic"), tmp_path / "m.json").identity.world_model is None  # env: not used


def test_a_record_of_a_task_whose_content_changed_is_run_again(dataset, tmp_path):
    out = tmp_path / "m.json"
    evaluate(_cfg(dataset), out, progress=False)
    log = out.with_suffix(".episodes.jsonl")
    lines = log.read_text().splitlines()
    record = json.loads(lines[0])
    record["task_fingerprint"] = "0" * 16  # as if this task had been rebuilt with other content
    log.write_text("\n".join([json.dumps(record), *lines[1:]]) + "\n")
    again = evaluate(_cfg(dataset), out, progress=False)
    assert again["resumed_episodes"] == 2 and again["episodes"] == 3


# ---- invalid runs are refused before any episode runs ---------------------------------------------
@pytest.mark.parametrize(
    "extra, words",
    [
        (["--planner", "foo"], "valid planners: equilibrium, keyword, noop, openai-compatible, oracle, plans, self-refine, supervised"),
        (["--max-corrections", "-1", "--feedback", "env"], "max_corrections must be 0 or more"),
        (["--episodes", "0"], "episodes must be 1 or more"),
        (["--episodes", "-1"], "episodes must be 1 or more"),
        (["--workers", "0"], "workers must be 1 or more"),
        (["--workers", "-2"], "workers must be 1 or more"),
        (["--episodes", "many"], "invalid int value"),
        (["--split", "test"], "invalid choice"),
        (["--feedback", "wm"], "feedback 'wm' needs --world-model (valid: learned, symbolic"),
        (["--feedback", "env+wm", "--max-corrections", "2"], "feedback 'env+wm' needs --world-model"),
        (["--feedback", "wm", "--world-model", "crystal_ball"], "unknown world model 'crystal_ball'; valid world models: learned"),
        (["--replan-from", "sideways"], "invalid choice"),
        (["--max-iters", "0"], "max_iters must be 1 or more"),
        (["--history", "-1"], "history must be 0 or more"),
        (["--prune-failed", "--feedback", "env", "--max-corrections", "2"], "--prune-failed forbids prefixes that fail again"),
        (["--restart-from", "best"], "invalid choice"),
        (["--prune-failed", "--planner", "tree-planner", "--replan-from", "reset"], "tree-planner backtracks its own action tree"),
        (["--checkpoint", "/no/such/folder"], "is not a folder"),
    ],
)
def test_bad_flags_are_refused_in_one_line(dataset, tmp_path, capsys, extra, words):
    out = tmp_path / "m.json"
    try:
        rc = main(_evaluate_cli(dataset, out, *extra))
    except SystemExit as e:  # argparse's own refusals exit from inside the parser
        rc = e.code
    _one_line_refusal(capsys, rc, words)
    assert not out.exists() and not out.with_suffix(".episodes.jsonl").exists()


def test_unusable_datasets_are_refused_with_their_file_and_line(dataset, tmp_path, capsys):
    lines = Path(dataset, "train.jsonl").read_text().splitlines()
    cases = [
        ("", "holds no tasks"),
        ("\n".join([*lines[:2], '{"id": "x", "title'][:3]) + "\n", "train.jsonl:3: not a JSON line"),
        ("\n".join([*lines[:1], '{"id": "x"}']) + "\n", "train.jsonl:2: not a task"),
        (lines[0].replace(json.loads(lines[0])["metadata"]["scene_fingerprint"], "0" * 16) + "\n", "rebuild the dataset"),
    ]
    for i, (content, words) in enumerate(cases):
        folder = tmp_path / f"broken{i}"
        folder.mkdir()
        (folder / "train.jsonl").write_text(content)
        _one_line_refusal(capsys, main(_evaluate_cli(str(folder), tmp_path / f"o{i}.json")), words)
    _one_line_refusal(capsys, main(_evaluate_cli(str(tmp_path / "absent"), tmp_path / "o.json")), "does not exist")


def test_an_output_path_that_cannot_be_written_is_refused(dataset, tmp_path, capsys):
    _one_line_refusal(capsys, main(_evaluate_cli(dataset, tmp_path)), "is a directory")
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    _one_line_refusal(capsys, main(_evaluate_cli(dataset, blocker / "m.json")), "cannot create its folder")


# ---- the episode log -----------------------------------------------------------------------------
def test_a_half_written_last_line_is_dropped_and_its_episode_runs_again(dataset, tmp_path, capsys):
    out = tmp_path / "m.json"
    evaluate(_cfg(dataset), out, progress=False)
    log = out.with_suffix(".episodes.jsonl")
    text = log.read_text()
    cut = text[: text.rindex("\n", 0, len(text) - 1) + 1] + text.splitlines()[-1][:100]  # the last record, half written
    log.write_text(cut)
    again = evaluate(_cfg(dataset), out, progress=False)
    assert "dropped a half-written last line" in capsys.readouterr().err
    assert again["resumed_episodes"] == 2 and again["episodes"] == 3
    assert len(load_records(log)) == 3  # every line whole again


def test_a_broken_line_in_the_middle_is_refused_with_its_line_number(tmp_path):
    log = tmp_path / "m.episodes.jsonl"
    log.write_text('{"task_id": "a"}\n{"task_id": \n{"task_id": "c"}\n')
    with pytest.raises(ValueError, match="m.episodes.jsonl:2"):
        EpisodeLog(log).read()


def test_a_second_run_on_the_same_output_is_refused(dataset, tmp_path, capsys):
    out = tmp_path / "m.json"
    with EpisodeLog(out.with_suffix(".episodes.jsonl")).locked():
        _one_line_refusal(capsys, main(_evaluate_cli(dataset, out)), f"is being written by pid {os.getpid()}")
    assert evaluate(_cfg(dataset), out, progress=False)["episodes"] == 3  # free again afterwards
    assert not list(tmp_path.glob("*.lock"))  # a run that ended leaves no lock file behind


# ---- dead workers and Ctrl-C ---------------------------------------------------------------------
def _job(x):
    """A worker function for the pool tests: 'die' kills its own process, numbers take a moment."""
    if x == "die":
        os.kill(os.getpid(), signal.SIGKILL)
    time.sleep(0.3)
    return {"value": x}


def test_a_killed_worker_loses_only_the_episode_it_was_running():
    outcomes = list(run_jobs(_job, [1, 2, "die", 4, 5], workers=2))
    assert sorted(o.index for o in outcomes) == [0, 1, 2, 3, 4]
    lost = [o for o in outcomes if o.result is None]
    assert [o.index for o in lost] == [2] and "killed by SIGKILL" in lost[0].lost
    assert sorted(o.result["value"] for o in outcomes if o.result) == [1, 2, 4, 5]


def test_stopping_the_pool_leaves_no_worker_behind():
    import multiprocessing

    outcomes = run_jobs(_job, list(range(8)), workers=2)
    next(outcomes)
    outcomes.close()  # what Ctrl-C in the loop that consumes it does
    assert not [p for p in multiprocessing.active_children() if p.is_alive()]


def test_a_lost_episode_is_recorded_and_the_run_ends_non_zero(dataset, tmp_path, monkeypatch, capsys):
    from embodied.evaluation.parallel import JobOutcome

    def one_lost(fn, jobs, workers, backend):
        for i, job in enumerate(jobs):
            yield (
                JobOutcome(i, None, "its worker process (pid 1) died (killed by SIGKILL) while running it")
                if i == 1
                else JobOutcome(i, fn(job))
            )

    monkeypatch.setattr(evaluate_module, "run_jobs", one_lost)
    out = tmp_path / "m.json"
    assert main(_evaluate_cli(dataset, out)) == 1
    summary = json.loads(out.read_text())
    assert summary["episodes"] == 2 and summary["errored_episodes"] == 1
    assert summary["errors"][0]["kind"] == "WORKER_DIED" and "SIGKILL" in summary["errors"][0]["error"]
    assert "ended in an error" in capsys.readouterr().err
    monkeypatch.undo()
    again = evaluate(_cfg(dataset), out, progress=False)  # the lost episode runs again, the others are reused
    assert again["resumed_episodes"] == 2 and again["episodes"] == 3 and again["errored_episodes"] == 0


def test_ctrl_c_keeps_the_finished_episodes_and_says_how_to_resume(dataset, tmp_path, monkeypatch, capsys):
    from embodied.evaluation.parallel import JobOutcome

    def interrupted(fn, jobs, workers, backend):
        for i, job in enumerate(jobs):
            if i == 2:
                raise KeyboardInterrupt
            yield JobOutcome(i, fn(job))

    monkeypatch.setattr(evaluate_module, "run_jobs", interrupted)
    out = tmp_path / "m.json"
    assert main(_evaluate_cli(dataset, out)) == 130
    err = capsys.readouterr().err
    assert err.strip().splitlines()[-1] == "interrupted: 2 episodes saved; run the same command again to resume"  # under the progress bar
    assert "Traceback" not in err
    monkeypatch.undo()
    assert evaluate(_cfg(dataset), out, progress=False)["resumed_episodes"] == 2


# ---- plan files ----------------------------------------------------------------------------------
def test_plan_files_that_are_not_text_are_refused(dataset, tmp_path, capsys):
    task = split_tasks("train", dataset)[0]
    run = ["run", "--task", task.id, "--symbolic", "--dataset", dataset, "--plan"]
    _one_line_refusal(capsys, main([*run, str(tmp_path / "missing.txt")]), "does not exist")
    (tmp_path / "binary.txt").write_bytes(b"[WALK] <fridge> (3)\n\x00\x01\x02")
    _one_line_refusal(capsys, main([*run, str(tmp_path / "binary.txt")]), "not a text file")
    (tmp_path / "latin1.txt").write_bytes("[WALK] <caf\xe9> (3)\n".encode("latin-1"))
    _one_line_refusal(capsys, main([*run, str(tmp_path / "latin1.txt")]), "not UTF-8 text (byte 0xe9")
    _one_line_refusal(capsys, main([*run, str(tmp_path)]), "is not a file")


@pytest.mark.parametrize(
    "line",
    ["x" * 1_000_000, "[" + "W" * 1_000_000 + "] <cup> (3)", "[GRAB] <" + "c" * 1_000_000 + "> (3)", "[GRAB] <cup> (3) " + "z" * 1_000_000],
)
def test_a_megabyte_line_gives_a_short_feedback_sentence(dataset, tmp_path, line):
    task = split_tasks("train", dataset)[0]
    plan = tmp_path / "plan.txt"
    plan.write_text(line + "\n")
    out = tmp_path / "run.json"
    assert main(["run", "--task", task.id, "--plan", str(plan), "--symbolic", "--dataset", dataset, "--json", str(out)]) == 0
    step = json.loads(out.read_text())["rounds"][0]["steps"][0]
    assert not step["success"] and len(step["message"]) < 800, step["message"][:500]
    assert "more characters" in step["message"]


def test_fresh_houses_are_refused_where_they_cannot_apply(capsys, tmp_path):
    from embodied.cli import main

    out = str(tmp_path / "x.json")
    rc = main(["evaluate", "--fresh-scenes", "2", "--split", "train", "--json", out])
    _one_line_refusal(capsys, rc, "valid: novel_scene, both_novel")
    _one_line_refusal(capsys, main(["evaluate", "--fresh-scenes", "2", "--dataset", out, "--json", out]), "not both")
    _one_line_refusal(capsys, main(["evaluate", "--fresh-scenes", "0", "--json", out]), "at least 1")
    _one_line_refusal(capsys, main(["bench", "world", "--fresh-scenes", "2", "--json", out]), "bench skills")


def test_a_world_model_checkpoint_is_refused_where_it_cannot_apply(capsys, tmp_path):
    from embodied.cli import main

    out = str(tmp_path / "x.json")
    _one_line_refusal(capsys, main(["bench", "world", "--checkpoint", str(tmp_path), "--json", out]), "bench world-model")
    _one_line_refusal(capsys, main(["bench", "world-model", "--checkpoint", str(tmp_path / "none"), "--json", out]), "no such")
    assert not (tmp_path / "x.json").exists()


@pytest.mark.parametrize(
    ("argv", "says"),
    [
        (["demo", "--planner", "orcale"], "unknown planner 'orcale'; valid planners: equilibrium, keyword, noop, openai-compatible"),
        (["demo", "--world-model", "assets/checkpoints/planner-supervised"], "holds a planner checkpoint, not a world_model one"),
        (["demo", "--task", "store_leftovers-s102-7"], "its tasks in house 102: store_leftovers-s102-0"),
        (["run", "--task", "store_leftovers-s102-99", "--plan", "README.md", "--symbolic"], "is not a task of the novel_scene split"),
        (
            [
                "evaluate",
                "--planner",
                "equilibrium",
                "--checkpoint",
                "assets/checkpoints/world-model",
                "--split",
                "train",
                "--episodes",
                "1",
                "--symbolic",
                "--json",
                "{tmp}/e.json",
            ],
            "holds a world_model checkpoint, not a planner one; give it to --world-model",
        ),
        (["train", "supervised", "--out", "README.md"], "--out README.md is a file"),
    ],
)
def test_typos_wrong_checkpoints_and_paths_are_refused_in_one_line_before_anything_runs(argv, says, tmp_path, capsys):
    from embodied.paths import REPO_ROOT

    argv = [a.replace("{tmp}", str(tmp_path)).replace("assets/", f"{REPO_ROOT}/assets/") for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert says in err and len(err.splitlines()) == 1, err


def test_the_name_an_episode_records_for_the_committed_world_model_is_accepted():
    from planner.world_models import make_world_model

    model = make_world_model("learned")
    assert model.name == "learned" and model.checkpoint_hash
