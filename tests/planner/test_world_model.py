"""The learned world model on tiny configs: its examples are labelled by the symbolic executor, it
trains and loads as `--world-model DIR`, and the bench's accuracies are right on hand-built rows."""

from dataclasses import replace

import numpy as np
import pytest

from embodied.bench.verdict_bar import bar_sweep, evenly, judged_plans
from embodied.bench.world_model_bench import failing_line, plot, score, spread_over_templates
from embodied.execution.outcome import fails_at_step
from planner.base import PlannerInput
from planner.lm.roles import Role
from planner.lm.text import OUTCOME_HEADER, STEP_OK
from planner.lm.world_model import canonical_kind
from planner.training.examples import IGNORE, collate, encode
from planner.training.world_model import WorldModelConfig, outcome_example, world_model_examples
from tests.support.tiny_lm import GRAPH, PLAN, TINY, dropped, fit_steps, goal_example


def test_examples_are_labelled_by_the_symbolic_executor():
    e = goal_example()
    cfg = WorldModelConfig(corruptions=3, inserted=0, random_plans=0, role=Role.WORLD_MODEL)
    examples = world_model_examples([e], cfg, pairs=[{"task_id": e.task_id, "plan": list(PLAN[:-1]), "depth": 0}], seed=0)
    assert len(examples) == 5 and all(x.role is Role.WORLD_MODEL for x in examples)
    assert examples[0].target == ("success", "Success.") and examples[0].draft == PLAN
    for x in examples:
        truth = e.outcome(x.draft)
        assert x.target == (truth.kind, truth.sentence or "Success.")
    assert examples[-1].target[0] == "goal_unmet"
    prompt = outcome_example(e, PLAN, e.outcome(PLAN)).prompt(3)
    assert "The plan:\n" + "\n".join(PLAN) + "\nThe outcome:\n" in prompt and "Feedback from past executions" not in prompt


def test_a_step_world_model_example_says_ok_after_each_step_that_runs_and_stops_at_the_failing_one():
    e = goal_example()
    broken = dropped(PLAN, 1)  # without the GRAB, the PUTIN fails
    trace = e.outcome(broken)
    assert trace.step is not None and trace.sentence.startswith(broken[trace.step])
    x = outcome_example(e, broken, trace, Role.STEP_WORLD_MODEL)
    assert x.target == (STEP_OK,) * trace.step + (trace.kind, trace.sentence)
    text = x.text(3)
    assert broken[trace.step] + "\n" + trace.kind in text and OUTCOME_HEADER not in text
    assert all(line not in text for line in broken[trace.step + 1 :] if line not in broken[: trace.step + 1])
    ok = outcome_example(e, PLAN, e.outcome(PLAN), Role.STEP_WORLD_MODEL)
    assert ok.target == (STEP_OK,) * len(PLAN) + ("success", "Success.")
    assert ok.text(3).endswith(PLAN[-1] + "\n" + STEP_OK + "\n" + OUTCOME_HEADER + "\nsuccess\nSuccess.\nEND")


def test_a_step_world_model_learns_only_its_verdicts():
    from planner.lm.tokenizer import PlanTokenizer

    e = goal_example()
    x = outcome_example(e, PLAN, e.outcome(PLAN), Role.STEP_WORLD_MODEL)
    tok = PlanTokenizer.train([x.text(3)], min_frequency=1)
    enc = encode(x, tok, 3)
    labels = collate([enc], tok.pad_id)["labels"][0]
    written = [tok.tok.id_to_token(int(t)) for t in labels if t != IGNORE]
    assert written[: 2 * len(PLAN)] == [STEP_OK, "\n"] * len(PLAN)  # no plan token is a label
    assert written[2 * len(PLAN) :] == tok.tokens("success\nSuccess.\nEND")


@pytest.mark.parametrize("role", [Role.STEP_WORLD_MODEL, Role.TRACKED_STEP_WORLD_MODEL])
def test_a_step_world_model_fitted_to_two_plans_finds_the_failing_step(tmp_path, role):
    """Overfitted to a plan that runs and one that fails, the step world model's one-pass reading
    (with the claimed states when tracked) names the failing step and its kind, and success for the other."""
    from planner.lm.model import build_model, save_checkpoint
    from planner.lm.tokenizer import PlanTokenizer
    from planner.lm.world_model import LearnedWorldModel

    e = goal_example()
    broken = dropped(PLAN, 1)
    examples = [outcome_example(e, p, e.outcome(p), role) for p in (PLAN, broken)]
    tok = PlanTokenizer.train([x.text(3) for x in examples], min_frequency=1)
    model = build_model(TINY, tok, seed=0)
    fit_steps(model, collate([encode(x, tok, 3) for x in examples], tok.pad_id), steps=150)
    save_checkpoint(tmp_path / "wm", model, tok, {"role": role.value, "ids": "raw"})
    wm = LearnedWorldModel(tmp_path / "wm")
    assert wm.outcome(e.title, e.description, e.graph, list(PLAN)) == ("success", None)
    trace = e.outcome(broken)
    assert wm.outcome(e.title, e.description, e.graph, list(broken)) == (trace.kind, trace.sentence)
    # p(ok) per step agrees with the one-pass reading: above one half up to the failing step, below it there.
    assert min(wm.ok_probabilities(e.title, e.description, e.graph, list(PLAN))) > 0.5
    p_ok = wm.ok_probabilities(e.title, e.description, e.graph, list(broken))
    assert len(p_ok) == len(broken) and p_ok[trace.step] < 0.5 and all(p > 0.5 for p in p_ok[: trace.step])
    # ... and the bench's single pass gives both at once.
    assert wm.outcome_with_ok(e.title, e.description, e.graph, list(broken)) == (trace.kind, trace.sentence, p_ok)
    # The same failing step with another object: the memorised sentence names the apple; the one it gives names the step it judged.
    other = (*broken[:-1], broken[-1].replace("<apple> (14)", "<cup> (13)"))
    kind, sentence = wm.outcome(e.title, e.description, e.graph, list(other))
    assert kind == trace.kind and failing_line(sentence) == other[-1].lower() != failing_line(trace.sentence)
    # A verdict bar (`--wm-bar`) above a running step's p(ok) fails the plan at the first step under it with a failure's
    # kind, never `ok`; a bar under every p(ok) of a plan that runs passes it, and the failing plan fails where it did.
    runs = wm.ok_probabilities(e.title, e.description, e.graph, list(PLAN))
    assert min(runs) < 1.0, "the overfitted model is too sure to test a bar above it"
    bar = (min(runs) + 1.0) / 2
    strict = LearnedWorldModel(tmp_path / "wm", verdict_bar=bar)
    kind, sentence = strict.outcome(e.title, e.description, e.graph, list(PLAN))
    first_under = next(i for i, p in enumerate(runs) if p < bar)
    assert fails_at_step(kind) and failing_line(sentence) == PLAN[first_under].lower()
    lenient = LearnedWorldModel(tmp_path / "wm", verdict_bar=min(runs) / 2)
    assert lenient.outcome(e.title, e.description, e.graph, list(PLAN)) == ("success", None)
    if p_ok[trace.step] < min(runs) / 2 < min(p_ok[: trace.step], default=1.0):
        assert lenient.outcome(e.title, e.description, e.graph, list(broken)) == (trace.kind, trace.sentence)


def test_a_verdict_bar_is_refused_where_it_cannot_apply(tmp_path):
    """A bar outside (0, 1), on a whole-plan world model, on a world model that is not learned, or without a world model
    in the loop, is refused in one line."""
    from embodied.errors import UsageError
    from embodied.evaluation.evaluate import EvalConfig
    from planner.base import PlannerOptions
    from planner.lm.model import build_model, save_checkpoint
    from planner.lm.tokenizer import PlanTokenizer
    from planner.lm.world_model import LearnedWorldModel
    from planner.world_models import make_world_model

    e = goal_example()
    tok = PlanTokenizer.train([outcome_example(e, PLAN, e.outcome(PLAN), Role.WORLD_MODEL).text(3)], min_frequency=1)
    save_checkpoint(tmp_path / "whole", build_model(TINY, tok, seed=0), tok, {"role": Role.WORLD_MODEL.value, "ids": "raw"})
    save_checkpoint(tmp_path / "step", build_model(TINY, tok, seed=0), tok, {"role": Role.STEP_WORLD_MODEL.value, "ids": "raw"})
    for bar in (0.0, 1.0, 1.5):
        with pytest.raises(UsageError, match="between 0 and 1"):
            LearnedWorldModel(tmp_path / "step", verdict_bar=bar)
    with pytest.raises(UsageError, match="needs a step world model"):
        make_world_model(str(tmp_path / "whole"), PlannerOptions(wm_bar=0.9))
    assert make_world_model(str(tmp_path / "step"), PlannerOptions(wm_bar=0.9)).verdict_bar == 0.9
    with pytest.raises(UsageError, match="applies to a learned step world model"):
        make_world_model("symbolic", PlannerOptions(wm_bar=0.9))
    with pytest.raises(UsageError, match="--feedback wm or env"):
        EvalConfig(planner="oracle", split="validation", planner_options=PlannerOptions(wm_bar=0.9))


def test_a_registered_name_wins_over_a_folder_of_that_name(tmp_path, monkeypatch):
    from planner.lm.model import build_model, save_checkpoint
    from planner.lm.tokenizer import PlanTokenizer
    from planner.world_models import SymbolicWorldModel, make_world_model

    e = goal_example()
    tok = PlanTokenizer.train([outcome_example(e, PLAN, e.outcome(PLAN), Role.WORLD_MODEL).text(3)], min_frequency=1)
    save_checkpoint(tmp_path / "symbolic", build_model(TINY, tok, seed=0), tok, {"role": Role.STEP_WORLD_MODEL.value, "ids": "raw"})
    monkeypatch.chdir(tmp_path)
    assert isinstance(make_world_model("symbolic"), SymbolicWorldModel)
    assert make_world_model("./symbolic").name == "learned"


def test_kinds_come_back_as_the_executor_names_them():
    assert canonical_kind("precondition") == "PRECONDITION" and canonical_kind("goal_unmet") == "goal_unmet"
    assert canonical_kind("success") == "success" and canonical_kind("banana") == "banana"


def test_a_tiny_world_model_trains_and_loads_as_a_world_model(tmp_path):
    from planner.training.procedural_tasks import TrainingData
    from planner.training.supervised import TrainConfig
    from planner.training.world_model import WorldModelConfig, train_world_model
    from planner.world_models import make_world_model, world_model_identity

    data = TrainingData(scenes=(0,), validation_scenes=(1,), tasks_per_pair=1, curriculum_per_house=0, cache_dir=str(tmp_path / "data"))
    train = TrainConfig(out=str(tmp_path / "wm"), model=TINY, epochs=1, batch_size=4, warmup_steps=2, eval_every=100, threads=1)
    out = train_world_model(WorldModelConfig(train=train, data=data, corruptions=1, pairs=None), progress=False)
    wm = make_world_model(str(out))
    prediction = wm.predict(PlannerInput("t", "Put the apple away", "d", "", GRAPH), list(PLAN))
    assert prediction is None or isinstance(prediction, str)
    assert world_model_identity(str(out))["checkpoint"] == wm.checkpoint_hash
    with pytest.raises(ValueError, match="not a checkpoint"):
        make_world_model(str(tmp_path))
    # and it goes on training from itself (`embodied train world-model --init DIR`)
    import json
    from dataclasses import replace

    more = replace(train, out=str(tmp_path / "wm2"), init=str(out), epochs=0.5)
    again = train_world_model(WorldModelConfig(train=more, data=data, corruptions=1, pairs=None), progress=False)
    assert json.loads((again / "manifest.json").read_text())["init"]["path"] == str(out)


def test_the_bench_scores_hand_built_rows():
    grab = "[GRAB] <cup> (3) failed: the robot is not close to <cup> (3)."
    rows = [
        {"kind": "success", "sentence": None, "pred_kind": "success", "pred_sentence": None},
        {"kind": "PRECONDITION", "sentence": grab, "pred_kind": "PRECONDITION", "pred_sentence": grab.lower()},
        {"kind": "PRECONDITION", "sentence": grab, "pred_kind": "INVALID_ARGUMENT", "pred_sentence": "[WALK] <cup> (3) failed: x."},
        {"kind": "goal_unmet", "sentence": "The script ran to the end", "pred_kind": "success", "pred_sentence": None},
    ]
    s = score(rows)
    assert s["plans"] == 4 and s["success_failure_accuracy"] == 0.75
    assert s["first_failing_step_accuracy"] == 0.5 and s["step_failures"] == 2
    assert s["failure_kind_accuracy"] == pytest.approx(1 / 3) and s["exact_sentence"] == 0.5
    assert failing_line(grab) == "[grab] <cup> (3)" and failing_line("The script ran to the end") is None


def test_a_lower_verdict_bar_trades_rejected_running_plans_for_passed_failures():
    rows = [{"kind": "success", "min_p_ok": 0.3}, {"kind": "goal_unmet", "min_p_ok": 0.9},
            {"kind": "PRECONDITION", "min_p_ok": 0.1}, {"kind": "PRECONDITION", "min_p_ok": 0.01}]  # fmt: skip
    sweep = bar_sweep(rows, bars=(0.5, 0.2, 0.05))
    assert sweep["0.5"] == {"plans": 4, "failing_plans": 2, "step_failure_accuracy": 0.75, "running_plans_rejected": 1,
                            "failing_plans_passed": 0}  # fmt: skip
    assert sweep["0.2"]["running_plans_rejected"] == 0 and sweep["0.2"]["step_failure_accuracy"] == 1.0
    assert sweep["0.05"] == {"plans": 4, "failing_plans": 2, "step_failure_accuracy": 0.75, "running_plans_rejected": 0,
                             "failing_plans_passed": 1}  # fmt: skip


def test_the_validation_sample_is_spread_evenly_and_refuses_an_empty_one():
    items = list(range(128))
    assert evenly(items, 10) == [0, 12, 25, 38, 51, 64, 76, 89, 102, 115]  # the last tenth is reached, not only the first 120
    assert evenly(items, None) == evenly(items, 500) == items
    with pytest.raises(ValueError, match="positive count or None"):
        evenly(items, 0)


def test_the_bench_judges_the_expert_plan_and_its_seeded_corruptions():
    e = goal_example()
    plans = judged_plans(e, 2, np.random.default_rng(0))
    assert plans[0] == e.target and len(plans) == 3 and all(p != e.target for p in plans[1:])
    assert plans == judged_plans(e, 2, np.random.default_rng(0))  # same seed, same sample


def test_the_bench_samples_every_template_of_a_split_in_turn():
    from dataclasses import replace

    from tests.support.kitchen import kitchen_task

    base = kitchen_task()
    counts = {"close_doors": 5, "make_coffee": 1, "tidy": 3}  # ids sort by template: the first 4 by id are all close_doors
    tasks = [replace(base, id=f"{tpl}-s{k}", template=tpl) for tpl, n in counts.items() for k in reversed(range(n))]
    sample = spread_over_templates(tasks, 5)
    assert [t.id for t in sample] == ["close_doors-s0", "make_coffee-s0", "tidy-s0", "close_doors-s1", "tidy-s1"]
    everything = spread_over_templates(tasks, None)
    assert len(everything) == len(tasks) and {t.id for t in everything} == {t.id for t in tasks}
    assert [t.id for t in everything][-2:] == ["close_doors-s3", "close_doors-s4"]  # the largest template's rest comes last


def test_the_bench_plots_each_template(tmp_path):
    grab = "[GRAB] <cup> (3) failed: the robot is not close to <cup> (3)."
    rows = [{"split": split, "template": template, "kind": "PRECONDITION", "sentence": grab, "pred_kind": pred, "pred_sentence": grab}
            for split, template, pred in (("novel_scene", "a", "PRECONDITION"), ("novel_task", "b", "success"))]  # fmt: skip
    result = {"symbolic": score(rows), "symbolic_by_template": {t: score([r for r in rows if r["template"] == t]) for t in "ab"},
              "rows": rows}  # fmt: skip
    plot(result, tmp_path / "wm.png")
    assert (tmp_path / "wm.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_planners_equilibria_are_labelled_by_the_executor_and_trained_on(tmp_path):
    """`pairs_from`: the plans the world model learns include a planner checkpoint's own equilibria on
    training tasks, each labelled with the executor's outcome of that plan."""
    from planner.training.procedural_tasks import TrainingData
    from planner.training.supervised import TrainConfig, train_supervised
    from planner.training.world_model import labelled_examples

    data = TrainingData(scenes=(0,), validation_scenes=(1,), tasks_per_pair=1, curriculum_per_house=0, cache_dir=str(tmp_path / "data"))
    planner = train_supervised(TrainConfig(out=str(tmp_path / "sup"), data=data, model=TINY, epochs=1, batch_size=4, warmup_steps=2,
                                           eval_every=100, threads=1), progress=False)  # fmt: skip
    cfg = WorldModelConfig(data=data, corruptions=0, pairs_from=str(planner), pair_tasks=3, role=Role.WORLD_MODEL)
    examples, _, card = labelled_examples(cfg)
    train = {e.task_id: e for e in data.examples("train")}
    assert card["planner_equilibria"]["tasks"] == 3 and card["equilibrium_pairs"] == 3 and len(examples) == len(train) + 3
    for e in examples[len(train) :]:  # the planner's three, after the expert plans
        outcome = train[e.task_id].outcome(e.draft)
        assert e.target == (outcome.kind, outcome.sentence or "Success.")


@pytest.mark.parametrize(
    ("argv", "said"),
    [
        (["train", "planner", "--state-variants", "1"], "not 1 for planner"),
        (["train", "world-model", "--state-variants", "-1"], "not -1 for world-model"),
        (["train", "world-model", "--state-variants", "1", "--suite", "virtualhome"], "on the procedural houses"),
    ],
)
def test_state_variants_are_refused_outside_the_procedural_world_model_in_one_line(argv, said, tmp_path, capsys):
    from embodied.cli import main

    assert main([*argv, "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert said in err and len(err.splitlines()) == 1 and not (tmp_path / "out").exists()


def test_state_variants_give_the_world_model_the_planners_flipped_starts(tmp_path, monkeypatch):
    """`train world-model --state-variants 1`: the committed world model's data with one draw of flipped
    start states per task (the plans the planner is trained on include them); without it, none."""
    import planner.training.world_model as wm
    from embodied.cli import main

    seen: list[WorldModelConfig] = []
    monkeypatch.setattr(wm, "train_world_model", lambda cfg: seen.append(cfg) or tmp_path)
    monkeypatch.setattr("embodied.cli.train._trained", lambda out, keys: out)
    for flags in ([], ["--state-variants", "1"]):
        assert main(["train", "world-model", *flags, "--out", str(tmp_path / "wm")]) == 0
    assert [c.data.state_variants for c in seen] == [0, 1]
    assert seen[1].data == replace(WorldModelConfig().data, state_variants=1)


def test_a_runs_plans_are_judged_again_once_each_with_the_executors_kind(tmp_path):
    """`bench world-model --run`: the plans an env+wm evaluation asked its world model about, each
    distinct (task, plan) once, the true kind from the task's start, the lowest p(ok) the model gives."""
    import json

    from embodied.bench.verdict_bar import run_rows
    from embodied.errors import UsageError
    from embodied.execution.outcome import PlanEnd

    task = goal_example()
    grab = next(i for i, line in enumerate(task.target) if line.startswith("[GRAB]"))
    failing = list(dropped(task.target, grab))  # nothing held: the put cannot run
    rounds = [{"plan": failing, "wm_asked": True}, {"plan": failing, "wm_asked": True}, {"plan": list(task.target), "wm_asked": True},
              {"plan": ["[WALK] <kitchen> (1)"], "wm_asked": False}]  # fmt: skip
    run = tmp_path / "run.json"
    run.write_text(json.dumps({"split": "validation", "feedback": "env+wm", "replan_from": "reset"}))
    (tmp_path / "run.episodes.jsonl").write_text(json.dumps({"task_id": task.task_id, "rounds": rounds}) + "\n")

    class Judge:  # p(ok) falls with the plan's length: only the rows' bookkeeping is under test
        def ok_probabilities(self, title, description, graph, plan):
            return [1.0 - 0.01 * len(plan)] * len(plan)

    rows = run_rows(Judge(), run, {task.task_id: task})
    kinds = [str(r["kind"]) for r in rows]
    assert len(rows) == 2 and kinds[0] != str(PlanEnd.SUCCESS) and kinds[1] == str(PlanEnd.SUCCESS)
    assert rows[0]["min_p_ok"] == pytest.approx(1.0 - 0.01 * len(failing))
    run.write_text(json.dumps({"split": "validation", "feedback": "env+wm", "replan_from": "current"}))
    with pytest.raises(UsageError, match="--replan-from reset"):
        run_rows(Judge(), run, {task.task_id: task})


def test_a_failure_written_on_one_line_is_a_predicted_failure(tmp_path, monkeypatch):
    """A world model that writes a failure's kind and no sentence predicts that failure (worded by
    the kind line), not a success: the loop must not run a plan its world model rejected."""
    from planner.lm.model import build_model, save_checkpoint
    from planner.lm.tokenizer import PlanTokenizer
    from planner.lm.world_model import LearnedWorldModel

    e = goal_example()
    tok = PlanTokenizer.train([outcome_example(e, PLAN, e.outcome(PLAN), Role.WORLD_MODEL).text(3)], min_frequency=1)
    save_checkpoint(tmp_path / "wm", build_model(TINY, tok, seed=0), tok, {"role": Role.WORLD_MODEL.value, "ids": "raw"})
    wm = LearnedWorldModel(tmp_path / "wm")
    monkeypatch.setattr(wm.tok, "decode_lines", lambda tokens: (["precondition"], True))
    assert wm.outcome(e.title, e.description, e.graph, list(PLAN)) == ("PRECONDITION", "precondition")
    assert wm.predict(PlannerInput("t", e.title, e.description, "", e.graph), list(PLAN)) == "precondition"
    monkeypatch.setattr(wm.tok, "decode_lines", lambda tokens: (["success", "Success."], True))
    assert wm.predict(PlannerInput("t", e.title, e.description, "", e.graph), list(PLAN)) is None
