"""The inner loop shared by the planner and the training rounds (`planner.lm.fixed_point`), on a step
given as a table of next drafts: fixed points, cycles cut short on the iterate the cap would end
on, the cap, a start from Null, and rows of a batch that stop on their own."""

import pytest

from planner.lm.fixed_point import fixed_points

A, B, C, D, E = ("a",), ("b",), ("c",), ("d",), ("e",)
NEXT = {None: A, A: B, B: C, C: C, D: E, E: D}  # a -> b -> c -> c (fixed); d <-> e (a cycle)


def table_step(calls: list):
    def step(rows, drafts):
        calls.append(list(rows))
        return [NEXT[d] for d in drafts]

    return step


def run_to_cap(start, max_steps: int):
    """Every iterate up to the cap, without stopping early (the reference the loop must agree with)."""
    drafts, x = ([start] if start is not None else []), start
    for _ in range(max_steps):
        x = NEXT[x]
        drafts.append(x)
    return drafts


def test_a_fixed_point_stops_the_loop_and_converges():
    calls = []
    (loop,) = fixed_points(table_step(calls), [A], max_steps=10)
    assert loop.drafts == (A, B, C, C) and loop.converged and loop.period == 1 and loop.equilibrium == C
    assert len(calls) == 3  # no step after the repeat


@pytest.mark.parametrize("max_steps", [2, 3, 4, 7, 10])
def test_a_cycle_stops_at_the_repeat_on_the_iterate_the_cap_would_end_on(max_steps):
    (loop,) = fixed_points(table_step([]), [D], max_steps=max_steps)
    assert loop.equilibrium == run_to_cap(D, max_steps)[-1]
    assert not loop.converged and loop.period == 2 and len(loop.drafts) <= 4


def test_the_cap_ends_a_loop_whose_drafts_keep_changing():
    (loop,) = fixed_points(table_step([]), [A], max_steps=1)
    assert loop.drafts == (A, B) and loop.period == 0 and not loop.converged


def test_a_row_with_no_start_first_decodes_from_null():
    (loop,) = fixed_points(table_step([]), [None], max_steps=10)
    assert loop.drafts == (A, B, C, C) and loop.converged


def test_no_steps_leave_the_start_as_it_is():
    (loop,) = fixed_points(table_step([]), [A], max_steps=0)
    assert loop.drafts == (A,) and not loop.converged


def test_rows_of_a_batch_stop_on_their_own_and_only_active_rows_are_stepped():
    calls = []
    loops = fixed_points(table_step(calls), [C, A, D], max_steps=10)
    assert [lp.period for lp in loops] == [1, 1, 2]
    assert calls[0] == [0, 1, 2] and all(0 not in c for c in calls[1:])  # row 0 repeated at once
    assert [lp.equilibrium for lp in loops] == [C, C, run_to_cap(D, 10)[-1]]
