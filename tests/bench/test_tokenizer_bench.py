"""`embodied bench tokenizer`: the `[unk]` figures of a split's texts, and the words that were lost."""

from embodied.bench.tokenizer_bench import split_figures
from planner.lm.tokenizer import PlanTokenizer
from tests.support.tiny_lm import tiny_example

TRAINING_TEXT = [tiny_example().prompt(3) + tiny_example().target_text()]
NEW = ["Put the zebra in the fridge.", "Juggle the apple."]


def test_a_word_level_tokenizer_loses_new_words_and_the_bench_names_them():
    figures = split_figures(PlanTokenizer.train(TRAINING_TEXT, min_frequency=1), NEW)
    assert figures["tasks"] == 2 and figures["tasks_with_unk"] == 2 and figures["unk_rate"] > 0
    assert {"zebra", "juggle"} <= set(figures["most_lost"])


def test_a_wordpiece_tokenizer_loses_nothing():
    figures = split_figures(PlanTokenizer.train(TRAINING_TEXT, min_frequency=1, subwords=400), NEW)
    assert (figures["unk_rate"], figures["tasks_with_unk"], figures["most_lost"]) == (0.0, 0, {})
    assert figures["tokens_per_task"] > 4
