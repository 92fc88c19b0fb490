"""The plan's claimed state that a tracked step world model reads after each verdict: bookkeeping
over the plan's words (walks, grabs, put-downs), read and never written by the model."""

from planner.lm.plan_tracking import KEEPS, MOVES, RELEASES, TAKES, claimed_states
from planner.lm.roles import Role
from planner.lm.text import STEP_OK
from planner.training.examples import IGNORE, collate, encode
from planner.training.world_model import outcome_example
from skills.verbs import VERBS
from tests.support.tiny_lm import PLAN, dropped, goal_example


def test_every_verb_is_placed_in_exactly_one_tracking_set():
    sets = (MOVES, TAKES, RELEASES, KEEPS)
    assert {v: sum(v in s for s in sets) for v in VERBS} == dict.fromkeys(VERBS, 1)
    assert set().union(*sets) == set(VERBS)  # no set names a verb the executor does not know


def test_claimed_states_follow_walks_grabs_and_put_downs():
    plan = ["[GRAB] <cup> (3)", "[WALK] <fridge> (30)", "not a line", "[OPEN] <fridge> (30)", "[PUTIN] <cup> (3) <fridge> (30)",
            "[RUN] <kitchen> (1)", "[DROP] <plate> (4)"]  # fmt: skip
    assert claimed_states(plan) == [
        "now nowhere yet, holding <cup> (3)",  # the grab is claimed, not checked: no precondition is read
        "now near <fridge> (30), holding <cup> (3)",
        "now near <fridge> (30), holding <cup> (3)",  # an unreadable line changes nothing
        "now near <fridge> (30), holding <cup> (3)",
        "now near <fridge> (30), hands free",
        "now near <kitchen> (1), hands free",
        "now near <kitchen> (1), hands free",
    ]
    assert claimed_states([]) == []


def test_a_tracked_example_reads_the_claimed_state_after_each_ok_and_learns_only_its_verdicts():
    from planner.lm.tokenizer import PlanTokenizer

    e = goal_example()
    broken = dropped(PLAN, 1)
    trace = e.outcome(broken)
    x = outcome_example(e, broken, trace, Role.TRACKED_STEP_WORLD_MODEL)
    states = claimed_states(broken)
    text = x.text(3)
    for i in range(trace.step):
        assert f"{broken[i]}\n{STEP_OK}\n{states[i]}\n" in text
    assert states[trace.step] not in text.split(broken[trace.step])[-1]  # nothing is claimed after the failing step
    tok = PlanTokenizer.train([text], min_frequency=1)
    labels = collate([encode(x, tok, 3)], tok.pad_id)["labels"][0]
    written = [tok.tok.id_to_token(int(t)) for t in labels if t != IGNORE]
    assert written[: 2 * trace.step] == [STEP_OK, "\n"] * trace.step  # the claimed states are read, not labels
    assert written[2 * trace.step :] == tok.tokens(f"{trace.kind}\n{trace.sentence}\nEND")
    untracked = outcome_example(e, broken, trace, Role.STEP_WORLD_MODEL).text(3)
    assert all(s not in untracked for s in states)
