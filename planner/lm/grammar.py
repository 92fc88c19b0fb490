"""The script grammar as a logits processor: which tokens may come next in a plan, in one scene.

`PlanGrammar` is a small state machine over one script line (`[verb] < name > ( id )`, one or two
objects as the verb takes, then a newline; `END` at a line start ends the plan). Constrained, the
only tokens allowed are the ones the grammar allows next, object names of this scene, and after
`< name > (` only the ids of the scene's objects of that class: a model that has the right class
cannot write an id the scene does not have. Unconstrained decoding writes what the model likes,
and malformed lines come back from the executor as feedback.

`GrammarProcessor` holds one grammar state per row of a batch and masks the rows' logits, as a
`transformers` `LogitsProcessor` does, apart from the decoding loop (`planner.lm.decoding`) that
calls it; a row without a grammar is left as the model wrote it. `GenerateGrammar` is the same as a
real `LogitsProcessor`, for `model.generate`.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass
from enum import Enum, auto

import torch
from transformers import LogitsProcessor

from planner.lm.text import lines_text
from planner.lm.tokenizer import PlanTokenizer
from skills.verbs import VERBS


class Slot(Enum):
    """Where in a line the next token goes."""

    LINE = auto()  # a verb, or END
    OPEN_NAME = auto()  # `<`
    NAME = auto()  # an object class of the scene
    CLOSE_NAME = auto()  # `>`
    OPEN_ID = auto()  # `(`
    ID = auto()  # an id of an object of the named class
    CLOSE_ID = auto()  # `)`
    NEWLINE = auto()


@dataclass
class LineState:
    slot: Slot = Slot.LINE
    args_left: int = 0
    name: int = -1  # token of the class just named


class PlanGrammar:
    """Allowed next tokens (boolean masks over the vocabulary) for plans in one scene."""

    def __init__(self, tokenizer: PlanTokenizer, graph: dict):
        self.tok = tokenizer
        v = tokenizer.vocab_size
        self.arity: dict[int, int] = {}
        for verb, spec in VERBS.items():
            i = tokenizer.id_of(f"[{verb.lower()}]")
            if i is not None:
                self.arity[i] = spec.arity
        ids_of: dict[int, list[int]] = defaultdict(list)
        for n in graph["nodes"]:
            if n.get("kind") == "robot":
                continue
            name, ident = tokenizer.id_of(n["class_name"].lower()), tokenizer.id_of(str(int(n["id"])))
            if name is not None and ident is not None:
                ids_of[name].append(ident)
        self.masks = {slot: torch.zeros(v, dtype=torch.bool) for slot in Slot}
        self.masks[Slot.LINE][[*self.arity, tokenizer.end_id]] = True
        self.masks[Slot.OPEN_NAME][tokenizer.id_of("<")] = True
        self.masks[Slot.NAME][list(ids_of)] = True
        self.masks[Slot.CLOSE_NAME][tokenizer.id_of(">")] = True
        self.masks[Slot.OPEN_ID][tokenizer.id_of("(")] = True
        self.masks[Slot.CLOSE_ID][tokenizer.id_of(")")] = True
        self.masks[Slot.NEWLINE][tokenizer.newline_id] = True
        self.id_masks: dict[int, torch.Tensor] = {}
        for name, idents in ids_of.items():
            self.id_masks[name] = torch.zeros(v, dtype=torch.bool)
            self.id_masks[name][idents] = True

    def start(self) -> LineState:
        return LineState()

    def spell(self, lines: Sequence[str]) -> list[int]:
        """The tokens of `lines` as the model writes them, each line ended by a newline (the domain
        tokenizer spells a line as its text; pruning, `planner.lm.pruning`, reads it)."""
        return self.tok.encode(lines_text(lines)) if lines else []

    def allowed(self, state: LineState) -> torch.Tensor:
        return self.id_masks[state.name] if state.slot is Slot.ID else self.masks[state.slot]

    def advance(self, state: LineState, token: int) -> LineState:
        s = state.slot
        if s is Slot.LINE:
            n = self.arity.get(token, 0)
            return LineState(Slot.OPEN_NAME if n else Slot.NEWLINE, n)
        if s is Slot.OPEN_NAME:
            return LineState(Slot.NAME, state.args_left)
        if s is Slot.NAME:
            return LineState(Slot.CLOSE_NAME, state.args_left, token)
        if s is Slot.CLOSE_NAME:
            return LineState(Slot.OPEN_ID, state.args_left, state.name)
        if s is Slot.OPEN_ID:
            return LineState(Slot.ID, state.args_left, state.name)
        if s is Slot.ID:
            return LineState(Slot.CLOSE_ID, state.args_left)
        if s is Slot.CLOSE_ID:
            left = state.args_left - 1
            return LineState(Slot.OPEN_NAME if left else Slot.NEWLINE, left)
        return LineState()  # after the newline: a new line


class GrammarProcessor:
    """The allowed-token masks of a batch of rows, each under its own grammar (None: unconstrained):
    a `PlanGrammar`, or any object with its `start` / `allowed` / `advance` (`line_grammar.LineGrammar`)."""

    def __init__(self, grammars: Sequence[PlanGrammar | None]):
        self.grammars = list(grammars)
        self.states = [g.start() if g is not None else None for g in self.grammars]

    def __call__(self, logits: torch.Tensor) -> torch.Tensor:
        """`logits` (B, V) with every token a row's grammar does not allow next set to -inf."""
        if all(g is None for g in self.grammars):
            return logits
        allowed = torch.stack([g.allowed(s) if g is not None else torch.ones(logits.shape[-1], dtype=torch.bool)
                               for g, s in zip(self.grammars, self.states, strict=True)]).to(logits.device)  # fmt: skip
        return logits.masked_fill(~allowed, float("-inf"))

    def advance(self, row: int, token: int) -> None:
        """Row `row` wrote `token`."""
        grammar = self.grammars[row]
        if grammar is not None:
            self.states[row] = grammar.advance(self.states[row], token)


class GenerateGrammar(LogitsProcessor):
    """The grammar as a `transformers` LogitsProcessor, for `model.generate(..., logits_processor=[...])`
    with any model: it reads each row's newest token from `input_ids` (everything after `prompt_length`
    is the plan), advances that row's grammar state, and masks the scores. The planners' own
    decoding loop calls `GrammarProcessor` directly."""

    def __init__(self, grammars: Sequence[PlanGrammar | None], prompt_length: int):
        self.rows, self.prompt_length, self.seen = GrammarProcessor(grammars), prompt_length, prompt_length

    def __call__(self, input_ids: torch.LongTensor, scores: torch.FloatTensor) -> torch.FloatTensor:
        for position in range(self.seen, input_ids.shape[1]):
            for row in range(input_ids.shape[0]):
                self.rows.advance(row, int(input_ids[row, position]))
        self.seen = input_ids.shape[1]
        return self.rows(scores)
