"""The planner's prompt text: every object under its room, with its states and host."""

from planner.lm.text import END, NULL, prompt_text, scene_text, target_text
from tests.support.kitchen import IDS
from tests.support.tiny_lm import GRAPH, PLAN


def test_the_prompt_lists_every_object_under_its_room_with_states_and_hosts():
    text = scene_text(GRAPH)
    assert text.startswith("The robot is in kitchen ")
    lines = text.splitlines()
    assert f"{IDS['fridge']} fridge [CLOSED]" in lines and f"{IDS['milk']} milk in {IDS['fridge']}" in lines
    assert lines.index(f"{IDS['cup']} cup on {IDS['table']}") > lines.index(f"{IDS['table']} kitchentable")  # host first
    prompt = prompt_text("t", "d", GRAPH, feedback=("one", "two", "three", "four"), history=2, draft=PLAN)
    assert "three\nfour\nThe draft plan:\n" + "\n".join(PLAN) in prompt and "two" not in prompt
    assert prompt_text("t", "d", GRAPH).endswith(f"Feedback from past executions:\n{NULL}\nThe draft plan:\n{NULL}\n")
    assert target_text(PLAN).endswith(f"\n{END}")
