"""`embodied --help` and every subcommand's help: a description, every option explained with its
default, and examples that parse as written."""

import argparse
import re
import shlex

import pytest

from embodied.cli import build_parser


def _subcommands() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    return next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices


@pytest.mark.parametrize("name", sorted(_subcommands()))
def test_every_option_is_explained_with_its_default_and_the_examples_parse(name):
    sub = _subcommands()[name]
    assert sub.description and sub.epilog and sub.epilog.startswith("examples:")
    unexplained = [a.option_strings or a.dest for a in sub._actions if not isinstance(a, argparse._HelpAction) and not a.help]
    assert not unexplained
    text = _flat(sub.format_help())
    for action in sub._actions:
        shown = action.option_strings and not isinstance(action, argparse._HelpAction)
        if shown and action.default is not None and action.default is not False and "(default" not in action.help:
            assert f"default: {action.default}" in text, (name, action.option_strings)
    for example in sub.epilog.splitlines()[1:]:
        words = shlex.split(example)
        assert words[:2] == ["embodied", name]
        build_parser().parse_args(words[1:])  # exits (status 2) on a flag that does not exist


def _flat(text: str) -> str:
    """Help text as one line: argparse's line breaks (a hyphenated word's too) undone."""
    return re.sub(r"-\s+", "-", " ".join(text.split()))


def test_the_planner_flags_list_the_valid_planners():
    for name in ("evaluate", "demo"):
        listed = "equilibrium, keyword, noop, openai-compatible, oracle, plans, self-refine, supervised, tree-planner"
        assert listed in _flat(_subcommands()[name].format_help())
