"""Tree-Planner: the action tree of sampled plans, deciding along it, and backtracking on failures."""

import pytest
from transformers.utils import logging as hf_logging

from embodied.state.declared import declared_state
from planner.base import PlannerInput, PlannerOptions
from planner.lm.text import END
from planner.lm.tree_planner import ActionTree, TreePlanner
from tests.support.kitchen import SPEC, kitchen_task
from tests.support.tiny_hf import save_tiny_model

hf_logging.disable_progress_bar()
A, B, C, D = "[WALK] <a> (1)", "[GRAB] <b> (2)", "[OPEN] <c> (3)", "[WALK] <d> (4)"


def test_sampled_plans_merge_into_a_trie_with_counts_and_end_leaves():
    tree = ActionTree([(A, B), (A, B), (A, C), (D,)])
    assert tree.root.count == 4 and set(tree.root.children) == {A, D}
    a = tree.root.children[A]
    assert a.count == 3 and a.children[B].count == 2 and a.children[C].count == 1
    assert set(a.children[B].children) == {END} and set(tree.root.children[D].children) == {END}


def test_closing_a_failed_step_closes_the_parents_whose_paths_all_failed():
    tree = ActionTree([(A, B), (A, C), (D,)])
    tree.close((A, B), 1)
    a = tree.root.children[A]
    assert a.children[B].closed and not a.closed
    tree.close((A, C), 1)
    assert a.closed and not tree.exhausted  # D is still open
    assert tree.last_decision((D,)) == 0
    tree.close((D,), 1)  # D ran to its end without the goal: its END closes, and with it D and the root
    assert tree.exhausted


def test_the_last_decision_is_the_deepest_line_chosen_among_open_siblings():
    tree = ActionTree([(A, B, C), (A, B, D), (A, C)])
    assert tree.last_decision((A, B, C)) == 2  # C or D after A, B
    tree.close((A, B, D), 2)
    assert tree.last_decision((A, B, C)) == 1  # B or C after A


@pytest.fixture(scope="module")
def planner(tmp_path_factory):
    folder = save_tiny_model(tmp_path_factory.mktemp("gpt2"), "gpt2")
    return TreePlanner(PlannerOptions(model=str(folder), tree_samples=6, seed=1))


def _input(plans=(), feedback=(), failed=()) -> PlannerInput:
    task, state = kitchen_task(), declared_state(SPEC)
    return PlannerInput(task.id, task.title, task.description, state.describe(), state.to_graph(), tuple(feedback), tuple(plans),
                        failed_steps=tuple(failed))  # fmt: skip


def _paths(node, prefix=()):
    if node.line == END:
        yield prefix
    for child in node.children.values():
        yield from _paths(child, prefix + ((child.line,) if child.line != END else ()))


def test_a_plan_is_a_path_of_the_tree_and_a_failure_backtracks_past_the_failed_step(planner):
    first = tuple(planner.plan(_input()))
    paths = set(_paths(planner.tree.root))
    assert first in paths and len(paths) >= 2  # six random samples: more than one plan
    trace = planner.last_trace
    assert trace.generated_tokens > 0 and trace.forward_passes > planner.samples and trace.prompt_tokens > 0
    step = 0
    second = tuple(planner.plan(_input([first], ["The first step failed."], [step])))
    assert second in paths and second[: step + 1] != first[: step + 1]  # the failed line's node is closed
    assert planner.last_trace.generated_tokens == 0  # no sampling again: the tree is reused


def test_an_exhausted_tree_gives_the_last_plan_back(planner):
    plans, failed = [tuple(planner.plan(_input()))], []
    for _ in range(20):
        failed.append(0)
        nxt = tuple(planner.plan(_input(plans, ["failed"] * len(plans), failed)))
        if nxt == plans[-1]:
            break
        plans.append(nxt)
    assert planner.tree.exhausted and nxt == plans[-1]
    assert len(set(plans)) == len(plans)  # no plan tried twice before the tree ran out


def test_batched_sampling_grows_a_tree_of_well_formed_plans(tmp_path):
    from embodied.script.actions import parse_action
    from embodied.script.parser import ParseIssue

    folder = save_tiny_model(tmp_path / "llama", "llama")
    planner = TreePlanner(PlannerOptions(model=str(folder), tree_samples=5, batch_size=2, seed=3))
    first = tuple(planner.plan(_input()))
    assert planner.tree.root.count == 5 and first in set(_paths(planner.tree.root))
    assert all(not isinstance(parse_action(x), ParseIssue) for path in _paths(planner.tree.root) for x in path)
    assert planner.last_trace.generated_tokens > 0 and planner.last_trace.prompt_tokens > 5 * planner.prefix(_input()).cache.length
