"""The script grammar for any tokenizer: well-formed lines over one scene's objects, as token tries.

`PlanGrammar` (`planner.lm.grammar`) relies on the domain tokenizer writing a class name or an id
as one token. A pretrained model's tokenizer (BPE, SentencePiece, bytes) spells them in pieces, so
here a line is built from segments, each tokenized once by the model's own tokenizer: a verb
(`[WALK]`, or `END`), then one object segment per argument the verb takes (` <fridge> (30)`, one
for every object of the scene), then the newline. Each segment kind is a trie of token
sequences; the state is (what comes next, the trie node reached), and the allowed tokens are that
node's children. A segment is tokenized after a newline anchor (`_segment_tokens`) so that its
first piece is the one it would have inside a plan, not at the start of a text. After `END` only
the end-of-sequence token may come. Greedy decoding under it writes lines the executor parses,
over ids the scene has; which of them is another matter, the model's.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from enum import Enum, auto

import torch

from embodied.script.parser import ParseIssue, parse_line
from skills.verbs import VERBS

END = "END"
ANCHOR = "\n"  # a segment is tokenized as it would be after a line break


class Part(Enum):
    """What the next tokens spell."""

    LINE = auto()  # a verb, or END
    ARG = auto()  # ` <name> (id)`
    NEWLINE = auto()
    DONE = auto()  # after END: end of sequence


@dataclass(frozen=True)
class TrieState:
    part: Part = Part.LINE
    node: int = 0  # index of the trie node reached within the current segment (0: its root)
    args_left: int = 0


class TokenTrie:
    """Token sequences in a trie; node 0 is the root. A node that ends a segment carries its value."""

    def __init__(self) -> None:
        self.children: list[dict[int, int]] = [{}]
        self.value: list[object | None] = [None]

    def add(self, tokens: list[int], value: object) -> None:
        node = 0
        for t in tokens:
            if t not in self.children[node]:
                self.children[node][t] = len(self.children)
                self.children.append({})
                self.value.append(None)
            node = self.children[node][t]
        if self.value[node] is None:  # two segments with one spelling: the first keeps it
            self.value[node] = value


def _verb_text(verb: str) -> str:
    """A line's first segment, `[VERB]`."""
    return f"[{verb}]"


def _arg_text(name: str, node_id: int | str) -> str:
    """An argument segment, ` <name> (id)`: the one spelling the tries hold and `spell` reads back."""
    return f" <{name}> ({node_id})"


def _segment_tokens(tokenizer, text: str) -> list[int]:
    """`text`'s tokens as they come after a newline (the anchor's own tokens cut off); plain
    `encode(text)` when the anchor merges with the text's first characters."""
    anchor = tokenizer.encode(ANCHOR, add_special_tokens=False)
    both = tokenizer.encode(ANCHOR + text, add_special_tokens=False)
    if both[: len(anchor)] == anchor and len(both) > len(anchor):
        return both[len(anchor) :]
    return tokenizer.encode(text, add_special_tokens=False)


class LineGrammar:
    """Allowed next tokens of plans in one scene, for a Hugging Face tokenizer; the same `start` /
    `allowed` / `advance` interface as `PlanGrammar`."""

    def __init__(self, tokenizer, graph: dict, vocab_size: int):
        self.vocab_size, self.eos_id = vocab_size, tokenizer.eos_token_id
        self.tries = {Part.LINE: TokenTrie(), Part.ARG: TokenTrie(), Part.NEWLINE: TokenTrie()}
        # Each segment's tokens, for the tries and for `spell`: `[VERB]`, ` <name> (id)`, the newline.
        self.verbs = {verb: _segment_tokens(tokenizer, _verb_text(verb)) for verb in VERBS}
        self.args = {arg: _segment_tokens(tokenizer, arg)
                     for arg in (_arg_text(n["class_name"], int(n["id"])) for n in graph["nodes"] if n.get("kind") != "robot")}  # fmt: skip
        self.newline = _segment_tokens(tokenizer, "\n")
        for verb, spec in VERBS.items():
            self.tries[Part.LINE].add(self.verbs[verb], spec.arity)
        self.tries[Part.LINE].add(_segment_tokens(tokenizer, END), -1)
        for tokens in self.args.values():
            self.tries[Part.ARG].add(tokens, 0)
        self.tries[Part.NEWLINE].add(self.newline, 0)
        self._masks: dict[tuple[Part, int], torch.Tensor] = {}

    def start(self) -> TrieState:
        return TrieState()

    def spell(self, lines: Sequence[str]) -> list[int] | None:
        """The tokens the grammar lets the model write for `lines` (segment by segment, as the tries
        hold them, which tokenizing the whole text need not give); None where a line is not a script
        line (`embodied.script.parser`) over this scene's objects."""
        tokens: list[int] = []
        for line in lines:
            parsed = parse_line(line)
            if isinstance(parsed, ParseIssue):
                return None
            args = [_arg_text(a.name, a.id) for a in parsed.args]
            if parsed.verb not in self.verbs or any(a not in self.args for a in args):
                return None
            tokens += self.verbs[parsed.verb] + [t for a in args for t in self.args[a]] + self.newline
        return tokens

    def allowed(self, state: TrieState) -> torch.Tensor:
        key = (state.part, state.node)
        if key not in self._masks:
            mask = torch.zeros(self.vocab_size, dtype=torch.bool)
            if state.part is Part.DONE:
                mask[self.eos_id if self.eos_id is not None else 0] = True
            else:
                mask[list(self.tries[state.part].children[state.node])] = True
            self._masks[key] = mask
        return self._masks[key]

    def advance(self, state: TrieState, token: int) -> TrieState:
        if state.part is Part.DONE:
            return state
        trie = self.tries[state.part]
        node = trie.children[state.node].get(token)
        if node is None:  # a token the mask did not allow (unconstrained rows never get here): start the line again
            return TrieState()
        value = trie.value[node]
        if value is None:
            return TrieState(state.part, node, state.args_left)
        if state.part is Part.LINE:
            if value == -1:
                return TrieState(Part.DONE)
            return TrieState(Part.ARG if value else Part.NEWLINE, 0, int(value))
        if state.part is Part.ARG:
            left = state.args_left - 1
            return TrieState(Part.ARG if left else Part.NEWLINE, 0, left)
        return TrieState()  # after the newline: a new line
