"""The symbolic executor: the canonical case of every verb succeeds as it does in physics, its
effects match VirtualHome's, and failures give the same sentences as the physical executor."""

import pytest

from embodied.execution.symbolic import SymbolicExecutor, neighbourhood
from embodied.state.declared import declared_state
from skills.actions import Action
from skills.results import FailureKind
from skills.verbs import VERBS
from tests.test_skills import CANONICAL, IDS, ROBOT, SPEC


class _View:
    """Looks like a World to the canonical checks (they only call .state())."""

    def __init__(self, ex):
        self.ex = ex

    def state(self):
        return self.ex.state


def _fresh() -> SymbolicExecutor:
    return SymbolicExecutor(declared_state(SPEC))


@pytest.mark.parametrize("verb", sorted(v for v in VERBS if CANONICAL.get(v)))
def test_canonical_case_succeeds_symbolically(verb):
    setup, action, check = CANONICAL[verb]
    ex = _fresh()
    for a in [*setup, action]:
        r = ex.execute(a)
        assert r.success, r.message
    assert check(_View(ex))
    assert r.sim_seconds == 0.0 and r.symbolic == VERBS[verb].symbolic


def test_grab_put_cycle_edits_the_graph():
    ex = _fresh()
    cup, table, cabinet = IDS["cup"], IDS["table"], IDS["cabinet"]
    assert ex.state.has(cup, "ON", table)
    ex.execute(Action("WALK", (cup,)))
    assert ex.state.has(ROBOT, "CLOSE", cup) and ex.state.has(ROBOT, "CLOSE", table)  # the host is close too
    ex.execute(Action("GRAB", (cup,)))
    assert ex.state.held() == [cup] and not ex.state.has(cup, "ON", table)
    ex.execute(Action("WALK", (cabinet,)))
    assert ex.execute(Action("PUTIN", (cup, cabinet))).success
    assert ex.state.has(cup, "INSIDE", cabinet) and not ex.state.held()
    ex.execute(Action("GRAB", (cup,)))
    assert ex.execute(Action("PUTOBJBACK", (cup,))).success
    assert ex.state.has(cup, "INSIDE", cabinet)


def test_closed_container_blocks_its_contents():
    ex = _fresh()
    milk, fridge = IDS["milk"], IDS["fridge"]
    ex.execute(Action("WALK", (fridge,)))
    assert milk in neighbourhood(ex.state, fridge)
    r = ex.execute(Action("GRAB", (milk,)))
    assert r.kind is FailureKind.PRECONDITION and "closed" in r.message
    assert ex.execute(Action("OPEN", (fridge,))).success
    assert ex.execute(Action("GRAB", (milk,))).success
    r = ex.execute(Action("CLOSE", (fridge,)))
    assert r.kind is FailureKind.PRECONDITION and "hand is full" in r.message


@pytest.mark.parametrize(
    "action, kind",
    [
        (Action("FLY", (3,)), FailureKind.INVALID_ARGUMENT),
        (Action("GRAB", (99999,)), FailureKind.INVALID_ARGUMENT),
        (Action("GRAB", (IDS["cup"],), ("fridge",)), FailureKind.INVALID_ARGUMENT),
        (Action("GRAB", (IDS["table"],)), FailureKind.PRECONDITION),
        (Action("PUTIN", (IDS["cup"], IDS["table"])), FailureKind.PRECONDITION),
        (Action("SWITCHON", (IDS["fridge"],)), FailureKind.PRECONDITION),
    ],
)
def test_failures_match_the_physical_executor(action, kind):
    from embodied.physics.world import World
    from skills.executor import SkillExecutor

    symbolic = _fresh().execute(action)
    physical = SkillExecutor(World.from_spec(SPEC)).execute(action)
    assert symbolic.kind is kind and physical.kind is kind
    assert symbolic.message == physical.message


def test_same_actions_same_state():
    actions = [Action("WALK", (IDS["cup"],)), Action("GRAB", (IDS["cup"],)), Action("WALK", (IDS["counter"],)),
               Action("PUTBACK", (IDS["cup"], IDS["counter"]))]  # fmt: skip
    a, b = _fresh(), _fresh()
    for act in actions:
        a.execute(act)
        b.execute(act)
    assert a.state.facts() == b.state.facts()
