"""The language-model planners from tiny checkpoints: supervised, self-refine and equilibrium, their
inner loop, cycles and restarts."""

import pytest

from planner.base import PlannerInput, PlannerOptions, PlanTrace, RestartFrom
from planner.lm.id_schemes import IdScheme
from planner.lm.model import build_model, checkpoint_hash, save_checkpoint
from planner.registry import make_planner
from planner.training.examples import Batcher
from tests.support.kitchen import kitchen_task
from tests.support.tiny_lm import GRAPH, PLAN, TINY, fit_steps, tiny_example


def test_a_class_scheme_planner_learns_in_class_ids_and_writes_the_scenes_own(tokenizer, tmp_path):
    """Trained only on the plan in class ids, the planner gives back the expert plan in scene ids."""
    model = build_model(TINY, tokenizer, seed=0)
    batch = next(Batcher([tiny_example()] * 4, tokenizer, 4, relabel_p=0.0, history=3, seed=0, scheme=IdScheme.CLASS).epoch())
    fit_steps(model, batch, steps=200)
    save_checkpoint(tmp_path, model.eval(), tokenizer, {"stage": "test", "ids": IdScheme.CLASS.value})
    planner = make_planner("supervised", PlannerOptions(checkpoint=str(tmp_path)))
    task = kitchen_task()
    assert planner.scheme is IdScheme.CLASS
    assert planner.plan(PlannerInput(task.id, task.title, task.description, "", GRAPH)) == list(PLAN)


def test_the_supervised_planner_plans_from_a_checkpoint(tokenizer, tmp_path):
    model = build_model(TINY, tokenizer, seed=0)
    save_checkpoint(tmp_path, model, tokenizer, {"stage": "test"})
    planner = make_planner("supervised", PlannerOptions(checkpoint=str(tmp_path)))
    task = kitchen_task()
    inp = PlannerInput(task.id, task.title, task.description, "", GRAPH)
    lines = planner.plan(inp)
    assert isinstance(lines, list) and planner.last_trace.inner_iterations == 1
    assert planner.last_trace.generated_tokens > 0 and planner.checkpoint_hash == checkpoint_hash(tmp_path)


def test_the_equilibrium_planner_iterates_to_a_fixed_point_or_its_cap(tokenizer, tmp_path):
    """Trained to copy its draft (target = the draft it is given), the model's map has the draft as
    a fixed point: the inner loop stops after the draft repeats. Re-solving starts from the last
    equilibrium, and `max_iters` caps an inner loop that does not settle."""
    model = build_model(TINY, tokenizer, seed=0)
    examples = [tiny_example(draft=PLAN, feedback=("it failed",))] * 8  # draft -> the same plan: x* = PLAN is a fixed point
    batch = next(Batcher(examples, tokenizer, 8, relabel_p=0.0, history=3, seed=0).epoch())
    fit_steps(model, batch, steps=200)  # 100 were enough only by luck of the vocabulary (the catalog's class names are in it)
    save_checkpoint(tmp_path, model, tokenizer, {"stage": "test"})
    task = kitchen_task()
    inp = PlannerInput(task.id, task.title, task.description, "", GRAPH, previous_plans=(PLAN,), feedback=("it failed",))
    planner = make_planner("equilibrium", PlannerOptions(checkpoint=str(tmp_path), max_iters=5))
    assert planner.plan(inp) == list(PLAN)
    trace = planner.last_trace
    assert trace.converged and trace.drafts[-1] == trace.drafts[-2] == PLAN and trace.inner_iterations <= 5
    capped = make_planner("equilibrium", PlannerOptions(checkpoint=str(tmp_path), max_iters=1))
    capped.plan(inp)
    assert capped.last_trace.inner_iterations == 1 and not capped.last_trace.converged


def test_a_cycling_inner_loop_stops_at_the_repeat_and_returns_the_plan_the_cap_would_end_on(tokenizer, tmp_path):
    """Greedy drafts are a function of the draft before them, so a draft seen before means a cycle:
    the solve stops there, having decoded less, with the plan that iterating to `max_iters` gives."""
    save_checkpoint(tmp_path, build_model(TINY, tokenizer, seed=0), tokenizer, {"stage": "test"})
    task = kitchen_task()
    plans = [PLAN[:k] for k in range(1, len(PLAN) + 1)]
    maps = ({0: 1, 1: 2, 2: 1}, {0: 1, 1: 2, 2: 3, 3: 1}, {0: 0}, {0: 1, 1: 0}, {0: 1, 1: 2, 2: 2})  # cycles of 2, 3; fixed points
    for step in maps:
        for cap in (2, 3, 4, 7, 20):
            planner = make_planner("equilibrium", PlannerOptions(checkpoint=str(tmp_path), max_iters=cap))
            decoded = []

            def draft(ctx, previous, top_k=None, rng=None, step=step, decoded=decoded):
                decoded.append(previous)
                return plans[step[plans.index(previous)]], 1, 1

            planner.draft = draft
            inp = PlannerInput(task.id, task.title, task.description, "", GRAPH, previous_plans=(plans[0],), feedback=("a",))
            brute, x = [plans[0]], plans[0]
            for _ in range(cap - 1):  # the loop without the shortcut
                x = plans[step[plans.index(x)]]
                brute.append(x)
                if brute[-1] == brute[-2]:
                    break
            assert planner.plan(inp) == list(brute[-1]), (step, cap)
            trace = planner.last_trace
            repeat = next((i for i in range(1, len(brute)) if brute[i] in brute[: i - 1]), None)  # a cycle longer than 1
            assert trace.converged == (len(brute) > 1 and brute[-1] == brute[-2])
            assert len(decoded) == (repeat if repeat is not None else len(brute) - 1)
            assert trace.cycle == (0 if repeat is None else repeat - brute.index(brute[repeat]))


@pytest.mark.parametrize("name", ["supervised", "self-refine", "equilibrium"])
def test_a_plan_already_tried_is_solved_again_from_a_sampled_draft_up_to_restarts(name, tokenizer, tmp_path):
    """With `restarts`, a solution that repeats a tried plan (or is empty) is solved again from a sampled `Null` draft until
    it is new or the restarts run out; the trace keeps every draft and counts the restarts; a new plan is never re-solved.
    When the restarts find nothing new, the first solution is returned if it has lines (`kept_first`), else the last."""
    save_checkpoint(tmp_path, build_model(TINY, tokenizer, seed=0), tokenizer, {"stage": "test"})
    task = kitchen_task()
    other = PLAN[:-1]
    inp = PlannerInput(task.id, task.title, task.description, "", GRAPH, previous_plans=(other, PLAN), feedback=("a", "b"))
    # (restarts, what each solve returns, the plan returned, restarts made, kept_first)
    cases = ((3, (PLAN, other, PLAN[:1]), PLAN[:1], 2, False), (1, (PLAN, other), PLAN, 1, True), (0, (PLAN,), PLAN, 0, False),
             (3, (PLAN[:2],), PLAN[:2], 0, False), (3, ((), PLAN[:2]), PLAN[:2], 1, False), (2, (PLAN, (), other), PLAN, 2, True),
             (1, ((), other), other, 1, False))  # fmt: skip
    for restarts, answers, want, restarted, kept_first in cases:
        planner = make_planner(name, PlannerOptions(checkpoint=str(tmp_path), restarts=restarts))
        calls = []

        def solve(ctx, start, sampled, answers=answers, calls=calls):
            calls.append((start, sampled))
            return PlanTrace((answers[len(calls) - 1],), True, 2, 5)

        planner.solve = solve
        assert planner.plan(inp) == list(want)
        assert calls[0] == (PLAN, False) and all(c == (None, True) for c in calls[1:]) and len(calls) == restarted + 1
        trace = planner.last_trace
        assert trace.restarts == restarted and trace.drafts == answers[: restarted + 1] and trace.forward_passes == 2 * (restarted + 1)
        assert trace.to_json()["restarts"] == restarted and trace.kept_first == kept_first == trace.to_json()["kept_first"]


@pytest.mark.parametrize(("name", "from_last_plan"), [("supervised", False), ("self-refine", True)])
def test_self_refine_drafts_from_its_last_plan_and_supervised_from_null(name, from_last_plan, tokenizer, tmp_path):
    save_checkpoint(tmp_path, build_model(TINY, tokenizer, seed=0), tokenizer, {"stage": "test"})
    planner = make_planner(name, PlannerOptions(checkpoint=str(tmp_path)))
    seen = []
    planner.draft = lambda ctx, previous, top_k=None, rng=None: seen.append((previous, top_k)) or (PLAN[:1], 3, 4)
    ctx = planner.prefix(PlannerInput("t", "Put the apple away", "d", "", GRAPH))
    trace = planner.solve(ctx, PLAN, sampled=False)
    planner.solve(ctx, PLAN, sampled=True)
    planner.solve(ctx, None, sampled=True)
    start = PLAN if from_last_plan else None
    assert seen == [(start, None), (start, 10), (None, 10)]  # a restart's draft is sampled, from Null when told or when drafting from Null
    assert trace.drafts == (PLAN[:1],) and trace.forward_passes == 4 and not trace.converged


@pytest.mark.parametrize("first", ["sampled", "greedy"])
def test_a_re_solve_from_the_last_equilibrium_samples_its_first_step_only_when_told(first, tokenizer, tmp_path):
    """`resolve_first_draft`: the outer round's x_1 = f(x*, c) is drawn from the 10 most likely tokens
    (sampled) or taken greedily; every later step of the inner loop is greedy either way."""
    save_checkpoint(tmp_path, build_model(TINY, tokenizer, seed=0), tokenizer, {"stage": "test"})
    planner = make_planner("equilibrium", PlannerOptions(checkpoint=str(tmp_path), resolve_first_draft=first, max_iters=5))
    seen = []
    planner.draft = lambda ctx, previous, top_k=None, rng=None: seen.append((previous, top_k)) or (PLAN[:1], 3, 4)
    ctx = planner.prefix(PlannerInput("t", "Put the apple away", "d", "", GRAPH))
    trace = planner.solve(ctx, PLAN, sampled=False)
    assert seen[0] == (PLAN, 10 if first == "sampled" else None)
    assert all(top_k is None for _, top_k in seen[1:]) and trace.drafts[-1] == PLAN[:1]


def test_an_unknown_first_draft_mode_is_refused_with_the_valid_ones():
    with pytest.raises(ValueError, match="valid: sampled, greedy"):
        PlannerOptions(resolve_first_draft="random")
    with pytest.raises(ValueError, match="unknown restart start 'best'; valid: null, last"):
        PlannerOptions(restart_from="best")


@pytest.mark.parametrize("restart_from", list(RestartFrom))
def test_a_restart_starts_from_null_or_from_the_repeated_solution_as_told(restart_from, tokenizer, tmp_path):
    """`restart_from`: each restart solves from `Null` or from the solution that repeated a tried plan (an empty one: `Null`)."""
    save_checkpoint(tmp_path, build_model(TINY, tokenizer, seed=0), tokenizer, {"stage": "test"})
    planner = make_planner("equilibrium", PlannerOptions(checkpoint=str(tmp_path), restarts=3, restart_from=restart_from))
    answers, calls = (PLAN, (), PLAN[:1]), []
    planner.solve = lambda ctx, start, sampled: calls.append((start, sampled)) or PlanTrace((answers[len(calls) - 1],), True, 2, 5)
    task = kitchen_task()
    inp = PlannerInput(task.id, task.title, task.description, "", GRAPH, previous_plans=(PLAN,), feedback=("a",))
    assert planner.plan(inp) == list(PLAN[:1])
    last = restart_from is RestartFrom.LAST
    assert calls == [(PLAN, False), (PLAN if last else None, True), (None, True)]
