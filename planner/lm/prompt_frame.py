"""How the planners' prompt is laid out for a model: plain text, or inside the model's chat template.

The equilibrium inner loop caches the prompt up to the draft (`decoding.PrefixCache`) and feeds
only the draft after it. `PlainFrame` is the text the committed models were trained on: the
prefix, the draft header, the draft. `ChatFrame` puts the same text in one user turn of the
model's chat template, so an instruction-tuned model reads it as it was tuned to: the template's
text before the user's content joins the cached prefix, and its text after the content (the end of
the turn, the assistant's header) follows every draft. `few_shot_text` gives expert examples of
training tasks (title, description, plan) for models never trained here.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from planner.lm.text import END

_MARK = "\x00DRAFT\x00"  # where the user's content goes in a rendered template (no template writes it)


@dataclass(frozen=True)
class PlainFrame:
    """No template: the draft is followed by nothing, the model writes the plan right after it."""

    before: str = ""  # template text before the prompt
    after: str = ""  # template text after the draft

    @property
    def chat(self) -> bool:
        return bool(self.before or self.after)


def chat_frame(tokenizer) -> PlainFrame:
    """The frame of a Hugging Face tokenizer: its chat template split around one user turn, or plain text without one."""
    if not getattr(tokenizer, "chat_template", None):
        return PlainFrame()
    rendered = tokenizer.apply_chat_template([{"role": "user", "content": _MARK}], add_generation_prompt=True, tokenize=False)
    before, _, after = rendered.partition(_MARK)
    return PlainFrame(before, after)


def framed_prefix(frame: PlainFrame, head: str, few_shot: str = "") -> str:
    """The text the model reads before the draft header: the frame's opening, the prompt's
    instruction line, the few-shot examples (if any), then the task and scene (`text.prompt_parts`'s head)."""
    instruction, _, task = head.partition("\n")
    return f"{frame.before}{instruction}\n{few_shot}{task}"


def few_shot_text(examples: Sequence[tuple[str, str, Sequence[str]]]) -> str:
    """Worked examples, each (title, description, plan lines), as text that goes before the task."""
    blocks = [f"Example task: {title}\nDescription: {description}\nPlan:\n" + "".join(f"{x}\n" for x in plan) + END
              for title, description, plan in examples]  # fmt: skip
    return "\n".join(blocks) + "\n" if blocks else ""
