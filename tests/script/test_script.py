"""Script lines: parse / serialise round trips over every registered verb, ids, case, arity, and
malformed lines that become feedback naming what is valid."""

import pytest

from embodied.script.parser import ParseIssue, ScriptArg, ScriptLine, format_line, parse_line, parse_script
from skills.verbs import VERBS


def _line(verb: str) -> ScriptLine:
    args = tuple(ScriptArg(name, str(i)) for name, i in (("cup", 3), ("table", 1002))[: VERBS[verb].arity])
    return ScriptLine(verb, args)


@pytest.mark.parametrize("verb", sorted(VERBS))
def test_round_trip_every_verb(verb):
    line = _line(verb)
    text = format_line(line)
    assert parse_line(text) == line
    assert parse_line(text.lower()) == ScriptLine(verb, tuple(ScriptArg(a.name, a.id) for a in line.args))
    assert format_line(parse_line(text.replace(f"[{verb}]", f"[{verb.capitalize()}]"))) == text


def test_ids_and_bindings():
    line = parse_line("[PutBack] <cup> (1.1002) <kitchen_table> (1.1003)")
    assert isinstance(line, ScriptLine) and line.verb == "PUTBACK"
    assert [a.id for a in line.args] == ["1.1002", "1.1003"]
    assert line.args[0].node() is None  # program-local: needs a binding
    assert line.args[0].node({"1.1002": 57}) == 57
    assert parse_line("[walk] <kitchen> (12)").args[0].node() == 12


def test_numbered_step_prefixes_are_accepted():
    assert parse_line("3. [GRAB] <cup> (3)") == parse_line("[GRAB] <cup> (3)")
    assert parse_line("Step 2: [WALK] <fridge> (5)") == parse_line("[WALK] <fridge> (5)")


@pytest.mark.parametrize(
    "text, fragment",
    [
        ("grab the cup", "is not a script line"),
        ("[FLY] <cup> (3)", "valid actions: "),
        ("[GRAB] <cup> (3) <table> (4)", "takes one object"),
        ("[PUTIN] <cup> (3)", "takes two objects"),
        ("[GRAB] <cup>", 'written "<name> (id)"'),
        ("[GRAB] cup (3)", "not an object"),
        ("[STANDUP] <sofa> (2)", "takes no objects"),
    ],
)
def test_malformed_lines_are_feedback(text, fragment):
    issue = parse_line(text)
    assert isinstance(issue, ParseIssue)
    assert fragment in issue.message and text.split()[0] in issue.message


def test_unknown_verb_lists_every_valid_verb():
    issue = parse_line("[TELEPORT] <cup> (3)")
    assert all(v in issue.message for v in VERBS)


def test_parse_script_skips_blanks_and_comments():
    out = parse_script("# plan\n[WALK] <fridge> (5)\n\n[OPEN] <fridge> (5)\nnonsense\n")
    assert [type(x) for x in out] == [ScriptLine, ScriptLine, ParseIssue]
