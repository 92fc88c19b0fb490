"""Expert plans in id order (`planner.training.plan_order`): objects moved one at a time are reordered by
id where the reordered plan still reaches the goal, and kept where it would not."""

import numpy as np

from planner.lm.roles import Role
from planner.training.examples import Example
from planner.training.plan_order import OrderedTargets, blocks, in_id_order
from tests.support.kitchen import IDS
from tests.support.tiny_lm import GRAPH

APPLE, CUP, CABINET, FRIDGE = IDS["apple"], IDS["cup"], IDS["cabinet"], IDS["fridge"]
assert CUP < APPLE  # the scene's ids, which the tests below rely on


def _move(obj: str, oid: int, host: str, hid: int, open_first: bool = False) -> tuple[str, ...]:
    opening = (f"[OPEN] <{host}> ({hid})",) if open_first else ()
    return (f"[WALK] <{obj}> ({oid})", f"[GRAB] <{obj}> ({oid})", f"[WALK] <{host}> ({hid})", *opening,
            f"[PUTIN] <{obj}> ({oid}) <{host}> ({hid})")  # fmt: skip


def tiny_example(plan: tuple[str, ...], host: int) -> Example:
    goal = (("INSIDE", APPLE, host), ("INSIDE", CUP, host))
    return Example("two-things", "Put away", "Put the apple and the cup away.", GRAPH, plan, goal=goal)


def test_objects_moved_one_at_a_time_are_reordered_by_id():
    apple_first = _move("apple", APPLE, "kitchencabinet", CABINET) + _move("cup", CUP, "kitchencabinet", CABINET)
    e = tiny_example(apple_first, CABINET)
    assert e.outcome(apple_first).sentence is None
    assert [b.object_id for b in blocks(apple_first)] == [APPLE, CUP]
    ordered = in_id_order(e)
    assert ordered.target == _move("cup", CUP, "kitchencabinet", CABINET) + _move("apple", APPLE, "kitchencabinet", CABINET)
    assert e.outcome(ordered.target).sentence is None
    assert in_id_order(ordered) == ordered  # already in order: unchanged


def test_a_reordering_that_would_not_reach_the_goal_keeps_the_expert_plan():
    # The fridge is closed after the apple goes in, in the cup's block: moving the cup first closes the fridge too early.
    plan = (f"[WALK] <fridge> ({FRIDGE})", f"[OPEN] <fridge> ({FRIDGE})", *_move("apple", APPLE, "fridge", FRIDGE),
            f"[CLOSE] <fridge> ({FRIDGE})", *_move("cup", CUP, "kitchencabinet", CABINET))  # fmt: skip
    goal = (("INSIDE", APPLE, FRIDGE), ("INSIDE", CUP, CABINET), ("STATE", FRIDGE, "CLOSED"))
    e = Example("two-things", "Put away", "Put the apple in the fridge and the cup away.", GRAPH, plan, goal=goal)
    assert e.outcome(plan).sentence is None
    assert [b.object_id for b in blocks(plan)] == [APPLE, CUP]
    assert in_id_order(e).target == plan


def test_plans_that_hold_two_things_at_once_or_are_not_plans_have_no_blocks():
    both = ("[WALK] <apple> (14)", "[GRAB] <apple> (14)", "[WALK] <cup> (13)", "[GRAB] <cup> (13)")
    assert blocks(both) is None and blocks(("[FLY] <apple> (14)",)) is None
    world_model = Example("t", "t", "d", GRAPH, ("success", "Success."), role=Role.WORLD_MODEL)
    assert in_id_order(world_model) == world_model


def test_ordered_targets_order_before_the_next_augment_sees_the_example():
    apple_first = _move("apple", APPLE, "kitchencabinet", CABINET) + _move("cup", CUP, "kitchencabinet", CABINET)
    seen = []
    augment = OrderedTargets(lambda e, rng: seen.append(e.target) or e)
    out = augment(tiny_example(apple_first, CABINET), np.random.default_rng(0))
    assert seen == [out.target] and blocks(out.target)[0].object_id == CUP
