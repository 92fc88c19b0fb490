"""Fixtures of the planner's tests: a word tokenizer trained on the kitchen's example."""

import pytest

from planner.lm.tokenizer import PlanTokenizer
from tests.support.tiny_lm import tiny_example


@pytest.fixture(scope="module")
def tokenizer() -> PlanTokenizer:
    return PlanTokenizer.train([tiny_example().prompt(3) + tiny_example().target_text()], min_frequency=1)
