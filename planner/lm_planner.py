"""Language-model planners over one checkpoint: `supervised` (one pass) and `self-refine`.

Both read the paper's prompt (`planner.text`): the task, the scene lines, the last `history`
feedback sentences and a draft plan. `supervised` always drafts from `Null`: in a closed loop it
re-plans from scratch with the feedback in its prompt. `self-refine` gives the model its own last
plan as the draft, once per round, with no equilibrium training behind it. Decoding is greedy and,
by default, constrained to well-formed lines over the scene's objects (`planner.decoding`).

The checkpoint is `PlannerOptions.checkpoint`, or the committed default under
`assets/checkpoints/`. Inference uses one torch thread unless $EMBODIED_TORCH_THREADS says
otherwise: evaluations run one planner per worker process, one worker per core.
"""

from __future__ import annotations

import os
from pathlib import Path

from embodied.paths import ASSETS_DIR
from planner.base import PlannerInput, PlanTrace
from planner.decoding import PlanGrammar, PrefixCache, decode
from planner.model import checkpoint_hash, load_checkpoint, set_threads
from planner.registry import PlannerOptions
from planner.text import draft_text, prompt_parts

CHECKPOINTS = ASSETS_DIR / "checkpoints"
MAX_PLAN_TOKENS = 320  # a 30-step plan is about 300 tokens


class LMPlanner:
    """Shared machinery: the checkpoint, the prompt prefix, one draft."""

    name = "lm"
    default_checkpoint = "planner-supervised"

    def __init__(self, options: PlannerOptions):
        set_threads(int(os.environ.get("EMBODIED_TORCH_THREADS", 1)))
        folder = Path(options.checkpoint) if options.checkpoint else CHECKPOINTS / self.default_checkpoint
        self.model, self.tok, self.manifest = load_checkpoint(folder)
        self.checkpoint_hash = checkpoint_hash(folder)
        self.options = options
        self.last_trace: PlanTrace | None = None

    def prefix(self, inp: PlannerInput) -> tuple[PrefixCache, list[int], PlanGrammar | None]:
        """The cached prefix (up to the draft header), the header's tokens, and the grammar."""
        head, header = prompt_parts(inp.title, inp.description, inp.scene_graph, inp.feedback, self.options.history)
        cache = PrefixCache(self.model, [self.tok.bos_id, *self.tok.encode(head)])
        grammar = PlanGrammar(self.tok, inp.scene_graph) if self.options.constrained else None
        return cache, self.tok.encode(header), grammar

    def draft(self, cache: PrefixCache, header: list[int], grammar: PlanGrammar | None, previous: tuple[str, ...] | None):
        """(lines, forward passes, tokens written) of one draft after `previous` (None: the Null draft)."""
        result = decode(cache, header + self.tok.encode(draft_text(previous)), self.tok, grammar, MAX_PLAN_TOKENS)
        lines, _ = self.tok.decode_lines(result.tokens)
        return tuple(lines), result.forward_passes, len(result.tokens)


class SupervisedPlanner(LMPlanner):
    name = "supervised"

    def plan(self, inp: PlannerInput) -> list[str]:
        cache, header, grammar = self.prefix(inp)
        lines, passes, written = self.draft(cache, header, grammar, None)
        self.last_trace = PlanTrace((lines,), False, passes + 1, written)
        return list(lines)


class SelfRefinePlanner(LMPlanner):
    """The supervised model refining its own last plan once per round (no equilibrium training)."""

    name = "self-refine"

    def plan(self, inp: PlannerInput) -> list[str]:
        cache, header, grammar = self.prefix(inp)
        previous = inp.previous_plans[-1] if inp.previous_plans else None
        lines, passes, written = self.draft(cache, header, grammar, previous)
        self.last_trace = PlanTrace((lines,), False, passes + 1, written)
        return list(lines)
