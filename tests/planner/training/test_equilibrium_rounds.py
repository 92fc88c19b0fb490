"""The equilibrium rounds: examples labelled by the executor's own sentence, the rounds end to end, and
what a round teaches."""

from dataclasses import replace as replace_

from planner.lm.model import load_checkpoint
from tests.support.kitchen import IDS, kitchen_task
from tests.support.tiny_lm import PLAN, TINY, tiny_example


def test_symbolic_feedback_is_the_executors_own_sentence():

    task = kitchen_task()
    ex = tiny_example(goal=tuple((g.relation, g.node, g.target) for g in task.goal))
    assert ex.outcome(PLAN).sentence is None
    missing_grab = [line for line in PLAN if not line.startswith("[GRAB]")]
    assert "is not holding" in ex.outcome(missing_grab).sentence
    assert "not a script line" in ex.outcome(["grab the apple"]).sentence
    assert ex.outcome(PLAN[:-1]).sentence.startswith("The script ran to the end, but the task is not done")


def test_equilibrium_rounds_run_end_to_end(tmp_path):
    """Two tiny rounds from a tiny supervised model: a checkpoint, a record per round, and every
    (plan, feedback) pair the rounds saw, worded as the executor words it."""
    import json

    from planner.training.equilibrium_rounds import EquilibriumConfig, train_equilibrium
    from planner.training.procedural_tasks import TrainingData
    from planner.training.supervised import TrainConfig, train_supervised

    data = TrainingData(scenes=(0,), validation_scenes=(1,), tasks_per_pair=1, curriculum_per_house=0, cache_dir=str(tmp_path / "data"))
    init = train_supervised(TrainConfig(out=str(tmp_path / "sup"), data=data, model=TINY, epochs=1, batch_size=4, warmup_steps=2,
                                        eval_every=100, threads=1), progress=False)  # fmt: skip
    cfg = EquilibriumConfig(init=str(init), out=str(tmp_path / "eq"), data=data, rounds=2, tasks_per_round=4, max_iters=2, depth=2,
                            batch_size=4, solve_batch=4, threads=1)  # fmt: skip
    out = train_equilibrium(cfg, progress=False)
    rounds = json.loads((out / "rounds.json").read_text())
    assert [r["round"] for r in rounds] == [0, 1] and all(r["solved"] == 4 and r["trained_on"] >= r["examples"] for r in rounds)
    assert all(1 <= r["mean_iterations"] <= 2 for r in rounds)
    pairs = [json.loads(line) for line in (out / "world_model_pairs.jsonl").read_text().splitlines()]
    examples = {e.task_id: e for e in data.examples("train")}
    assert len(pairs) >= 8 and all(p["feedback"] == examples[p["task_id"]].outcome(p["plan"]).sentence for p in pairs if p["depth"] == 0)
    loaded, _, manifest = load_checkpoint(out)
    assert manifest["stage"] == "equilibrium" and manifest["init"]["path"] == str(init)


def test_round_examples_keep_a_working_equilibrium_and_teach_the_expert_plan_where_it_fails():
    """A solution that reaches the goal is the target of its iterates (a working plan is kept, not rewritten
    into the expert's); a failing one is taught the expert plan, with and without the executor's sentence
    (only with it when blind repairs are off)."""
    from planner.training.equilibria import Solution
    from planner.training.equilibrium_rounds import EquilibriumConfig, round_examples

    task = kitchen_task()
    goal = tuple((g.relation, g.node, g.target) for g in task.goal)
    working = (f"[WALK] <kitchencabinet> ({IDS['cabinet']})", *PLAN)  # another plan that reaches the goal
    failing = PLAN[:-1]  # never puts the apple in
    tasks = [tiny_example(goal=goal), replace_(tiny_example(goal=goal), task_id="other")]
    assert tasks[0].outcome(working).sentence is None and tasks[0].outcome(failing).sentence is not None
    answers = {tasks[0].task_id: (failing, working), tasks[1].task_id: (working, failing)}

    def solve(examples):
        return [Solution(e, answers[e.task_id], True) for e in examples]

    for keep in (True, False):
        examples, _ = round_examples(solve, tasks, EquilibriumConfig(depth=1, keep_working=keep, blind_repairs=True), [])
        first = [e for e in examples if e.task_id == tasks[0].task_id]
        second = [e for e in examples if e.task_id == "other"]
        assert {e.draft for e in first} == {failing, working} and all(e.target == (working if keep else PLAN) for e in first)
        assert all(e.target == PLAN for e in second) and any(e.feedback for e in second) and not any(e.feedback for e in first)
        assert any(not e.feedback for e in second)  # the paper's blind repair: the failed iterates without the sentence
    # Without blind repairs, a failing solution teaches only (its equilibrium + the executor's sentence) -> the expert plan.
    examples, _ = round_examples(solve, tasks, EquilibriumConfig(depth=1, keep_working=True, blind_repairs=False), [])
    second = [e for e in examples if e.task_id == "other"]
    assert [(e.draft, e.target) for e in second] == [(failing, PLAN)] and second[0].feedback == (tasks[1].outcome(failing).sentence,)
    assert {e.draft for e in examples if e.task_id == tasks[0].task_id} == {failing, working}
