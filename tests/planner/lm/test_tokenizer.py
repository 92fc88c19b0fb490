"""The plan tokenizer: plans round-trip, unknown text never fails."""

from planner.lm.text import target_text
from tests.support.kitchen import IDS
from tests.support.tiny_lm import PLAN


def test_tokenizer_round_trips_plans_and_never_fails_on_unknown_text(tokenizer):
    ids = tokenizer.encode(target_text(PLAN))
    assert tokenizer.decode_lines(ids) == (list(PLAN), True)
    line = f"[PUTIN] <apple> ({IDS['apple']}) <kitchencabinet> ({IDS['cabinet']})"
    assert len(tokenizer.encode(line)) == 13  # a two-object line: a handful of tokens per object
    far = "[GRAB] <cup> (123456)"  # an id past the number tokens is spelled digit by digit
    assert tokenizer.decode_lines(tokenizer.encode(far))[0] == [far]
    assert tokenizer.unk_id in tokenizer.encode("Zebras juggle quietly")
    assert tokenizer.tokens("a\nb").count("\n") == 1
