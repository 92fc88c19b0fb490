"""`embodied bench feedback`: the outer loop it runs and its figures."""

from dataclasses import replace as replace_

from planner.lm.id_schemes import IdScheme
from tests.support.kitchen import kitchen_task
from tests.support.tiny_lm import PLAN, tiny_example


def test_the_feedback_bench_follows_each_task_until_it_succeeds_repeats_itself_or_runs_out(monkeypatch):
    """`bench feedback`'s outer loop: solved first, solved after one correction (the sentence reached the next solve),
    a repeat after feedback, and one still failing when the corrections run out; then its figures."""
    from embodied.bench.feedback_bench import FeedbackBenchConfig, outer_loops, score
    from planner.training import equilibria
    from planner.training.equilibria import Solution

    task = kitchen_task()
    goal = tuple((g.relation, g.node, g.target) for g in task.goal)
    bad, worse = PLAN[:-1], PLAN[:-2]
    answers = {"first": (PLAN,), "fixed": (bad, PLAN), "repeats": (bad, bad), "never": (bad, worse, bad)}
    tasks = [replace_(tiny_example(goal=goal), task_id=name) for name in answers]
    seen = []

    def solve(model, tok, examples, *args, **kw):
        seen.extend(examples)
        return [Solution(e, (answers[e.task_id][len(e.feedback)],), True) for e in examples]

    monkeypatch.setattr(equilibria, "solve", solve)
    loops = {x.task_id: x for x in outer_loops(None, None, tasks, FeedbackBenchConfig(corrections=2), IdScheme.RAW)}
    assert (loops["first"].solved_at, loops["fixed"].solved_at, loops["repeats"].solved_at, loops["never"].solved_at) == (0, 1, None, None)
    assert loops["repeats"].repeated and not loops["never"].repeated
    assert all(e.draft == bad and len(e.feedback) == 1 for e in seen if e.task_id == "fixed" and e.feedback)
    figures = score(list(loops.values()), 2)
    assert figures["sr_first_solve"] == 0.25 and figures["sr_within_corrections"] == 0.5
    assert (figures["failures_after_first_solve"], figures["ended_on_a_repeat"], figures["solved_by_feedback"]) == (3, 1, 1)
