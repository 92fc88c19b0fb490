"""Language-model planners over one checkpoint: `supervised` (one pass), `self-refine` and
`equilibrium` (fixed-point refinement).

Both read the paper's prompt (`planner.text`): the task, the scene lines, the last `history`
feedback sentences and a draft plan. `supervised` always drafts from `Null`: in a closed loop it
re-plans from scratch with the feedback in its prompt. `self-refine` gives the model its own last
plan as the draft, once per round, with no equilibrium training behind it. `equilibrium` solves
the paper's fixed point x_{t+1} = f(x_t, c): the context c (task, scene, feedback) is the cached
prefix, the first draft is sampled from `Null` (top-k, seeded), each next draft is decoded
greedily from the last, and it stops when a draft repeats the one before it or after
`max_iters`; in a closed loop it re-solves from its last equilibrium. Decoding is greedy unless
said otherwise and, by default, constrained to well-formed lines over the scene's objects
(`planner.decoding`).

The checkpoint is `PlannerOptions.checkpoint`, or the committed default under
`assets/checkpoints/`. Inference uses one torch thread unless $EMBODIED_TORCH_THREADS says
otherwise: evaluations run one planner per worker process, one worker per core.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from embodied.paths import ASSETS_DIR
from planner.base import PlannerInput, PlanTrace
from planner.decoding import PlanGrammar, PrefixCache, decode
from planner.model import checkpoint_hash, load_checkpoint, set_threads
from planner.registry import PlannerOptions
from planner.text import draft_text, prompt_parts

CHECKPOINTS = ASSETS_DIR / "checkpoints"
MAX_PLAN_TOKENS = 320  # a 30-step plan is about 300 tokens
FIRST_DRAFT_TOP_K = 10  # the paper samples the first draft from the 10 most likely tokens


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

    def draft(self, cache: PrefixCache, header: list[int], grammar: PlanGrammar | None, previous: tuple[str, ...] | None,
              top_k: int | None = None, rng: np.random.Generator | None = None):  # fmt: skip
        """(lines, forward passes, tokens written) of one draft after `previous` (None: the Null draft)."""
        result = decode(cache, header + self.tok.encode(draft_text(previous)), self.tok, grammar, MAX_PLAN_TOKENS, top_k, rng)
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


class EquilibriumPlanner(LMPlanner):
    """Refines its own draft until it stops changing (the inner loop); re-solves from the last
    equilibrium when the outer loop brings feedback."""

    name = "equilibrium"
    default_checkpoint = "planner-equilibrium"

    def __init__(self, options: PlannerOptions):
        super().__init__(options)
        self.rng = np.random.default_rng(options.seed)

    def plan(self, inp: PlannerInput) -> list[str]:
        cache, header, grammar = self.prefix(inp)
        passes, written = 1, 0
        draft = inp.previous_plans[-1] if inp.previous_plans else None
        if draft is None:  # x_0 = f(Null, c), sampled
            draft, p, w = self.draft(cache, header, grammar, None, FIRST_DRAFT_TOP_K, self.rng)
            passes, written = passes + p, written + w
        drafts, converged = [draft], False
        for _ in range(self.options.max_iters - 1):
            nxt, p, w = self.draft(cache, header, grammar, draft)
            passes, written = passes + p, written + w
            drafts.append(nxt)
            if nxt == draft:
                converged = True
                break
            draft = nxt
        self.last_trace = PlanTrace(tuple(drafts), converged, passes, written)
        return list(drafts[-1])
