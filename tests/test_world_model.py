"""The learned world model on tiny configs: its examples are labelled by the symbolic executor, it
trains and loads as `--world-model DIR`, and the bench's accuracies are right on hand-built rows."""

import pytest

from embodied.bench.world_model_bench import failing_line, score
from planner.base import PlannerInput
from planner.data import Role
from planner.equilibria import symbolic_outcome
from planner.world_model import outcome_example, world_model_examples
from tests.test_planner_lm import GRAPH, PLAN, TINY, _example


def _goal_example():
    from tests.test_episodes import kitchen_task

    return _example(goal=tuple((g.relation, g.node, g.target) for g in kitchen_task().goal))


def test_examples_are_labelled_by_the_symbolic_executor():
    e = _goal_example()
    examples = world_model_examples([e], corruptions=3, pairs=[{"task_id": e.task_id, "plan": list(PLAN[:-1]), "depth": 0}], seed=0)
    assert len(examples) == 5 and all(x.role is Role.WORLD_MODEL for x in examples)
    assert examples[0].target == ("success", "Success.") and examples[0].draft == PLAN
    for x in examples:
        kind, sentence = symbolic_outcome(e, x.draft)
        assert x.target == (kind, sentence or "Success.")
    assert examples[-1].target[0] == "goal_unmet"
    prompt = outcome_example(e, PLAN, "success", None).prompt(3)
    assert "The plan:\n" + "\n".join(PLAN) + "\nThe outcome:\n" in prompt and "Feedback from past executions" not in prompt


def test_a_tiny_world_model_trains_and_loads_as_a_world_model(tmp_path):
    from planner.train import TrainConfig
    from planner.train_data import TrainingData
    from planner.world_model import WorldModelConfig, train_world_model
    from planner.world_models import make_world_model, world_model_identity

    data = TrainingData(scenes=(0,), validation_scenes=(1,), tasks_per_pair=1, cache_dir=str(tmp_path / "data"))
    train = TrainConfig(out=str(tmp_path / "wm"), model=TINY, epochs=1, batch_size=4, warmup_steps=2, eval_every=100, threads=1)
    out = train_world_model(WorldModelConfig(train=train, data=data, corruptions=1, pairs=None), progress=False)
    wm = make_world_model(str(out))
    prediction = wm.predict(PlannerInput("t", "Put the apple away", "d", "", GRAPH), list(PLAN))
    assert prediction is None or isinstance(prediction, str)
    assert world_model_identity(str(out))["checkpoint"] == wm.checkpoint_hash
    with pytest.raises(ValueError, match="not a checkpoint"):
        make_world_model(str(tmp_path))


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
