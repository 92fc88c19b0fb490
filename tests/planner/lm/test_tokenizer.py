"""The plan tokenizer: plans round-trip, catalog words stay whole, unknown words are spelled in
pieces (never `[unk]`) unless the tokenizer is word level."""

from planner.lm.text import target_text
from planner.lm.tokenizer import PlanTokenizer
from tests.support.kitchen import IDS
from tests.support.tiny_lm import PLAN, tiny_example


def test_tokenizer_round_trips_plans_and_never_fails_on_unknown_text(tokenizer):
    ids = tokenizer.encode(target_text(PLAN))
    assert tokenizer.decode_lines(ids) == (list(PLAN), True)
    line = f"[PUTIN] <apple> ({IDS['apple']}) <kitchencabinet> ({IDS['cabinet']})"
    assert len(tokenizer.encode(line)) == 13  # a two-object line: a handful of tokens per object
    far = "[GRAB] <cup> (123456)"  # an id past the number tokens is spelled digit by digit
    assert tokenizer.decode_lines(tokenizer.encode(far))[0] == [far]
    assert tokenizer.tokens("a\nb").count("\n") == 1


def test_a_word_the_training_text_never_had_is_spelled_in_pieces_not_lost():
    tokenizer = PlanTokenizer.train([tiny_example().prompt(3) + tiny_example().target_text()], min_frequency=1, subwords=400)
    text = "Zebras juggle the washingmachine quietly, naïvely"
    assert tokenizer.unk_rate([text]) == 0.0
    tokens = tokenizer.tokens(text)
    assert "washingmachine" in tokens and any(t.startswith("##") for t in tokens)  # a catalog class stays one token
    assert tokenizer.decode_lines(tokenizer.encode("[WALK] <zebra> (3)"))[0] == ["[WALK] <zebra> (3)"]  # pieces join back


def test_a_word_level_tokenizer_loses_unseen_words_and_says_how_many():
    words = PlanTokenizer.train([tiny_example().prompt(3) + tiny_example().target_text()], min_frequency=1)
    assert words.unk_id in words.encode("Zebras juggle quietly")
    assert 0 < words.unk_rate(["Zebras juggle the apple"]) < 1
