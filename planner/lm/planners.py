"""Language-model planners over one checkpoint: `supervised` (one pass), `self-refine` and
`equilibrium` (fixed-point refinement).

All read a prompt after the paper's (`planner.lm.text`): the task, the scene lines, the last `history`
feedback sentences and a draft plan. `supervised` always drafts from `Null`: in a closed loop it
re-plans from scratch with the feedback in its prompt. `self-refine` gives the model its own last
plan as the draft, once per round, with no equilibrium training behind it. `equilibrium` solves
the paper's fixed point x_{t+1} = f(x_t, c): the context c (task, scene, feedback) is the cached
prefix, the first draft is sampled from `Null` (top-k, seeded), each next draft is decoded
greedily from the last, and it stops when a draft repeats the one before it or after
`max_iters` drafts; in a closed loop it re-solves from its last equilibrium, the first step of that
re-solve greedy or sampled (`PlannerOptions.resolve_first_draft`). The inner loop is
`planner.lm.fixed_point.fixed_points`, the one the training rounds run: a draft that repeats an
earlier one ends it, on the iterate the cap would have ended on. Decoding is greedy unless
said otherwise and, by default, constrained to well-formed lines over the scene's objects
(`planner.lm.grammar`). With `PlannerOptions.restarts` (0 by default, the paper's protocol), any of
them that comes back with a plan already tried solves again, its first draft sampled from `Null`
or, with `PlannerOptions.restart_from` `last`, from the repeated solution (x_1 = f(x*, c), as the
paper's outer round does; a planner that drafts from `Null` only, `supervised`, ignores it).
With `PlannerOptions.prune_failed` the grammar of every draft also forbids the prefixes of
executed plans through the step that failed (`planner.lm.pruning`).

The checkpoint is `PlannerOptions.checkpoint`, or the committed default under
`assets/checkpoints/`; with `PlannerOptions.model`, any local Hugging Face causal LM instead
(`planner.lm.hf`: its own tokenizer, its chat template where it has one (`prompt_frame`), the
grammar as token tries over its tokenizer (`line_grammar`), optional few-shot examples, device
and dtype), through the same loop and the same key-value cache. Inference uses one torch thread unless $EMBODIED_TORCH_THREADS says
otherwise: evaluations run one planner per worker process, one worker per core.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from embodied.paths import ASSETS_DIR
from planner.base import FirstDraft, PlannerInput, PlannerOptions, PlanTrace, RestartFrom
from planner.lm.decoding import PrefixCache, decode
from planner.lm.fixed_point import fixed_points
from planner.lm.grammar import PlanGrammar
from planner.lm.id_schemes import IdMap, IdScheme, classes_of, model_ids, scheme_of
from planner.lm.line_grammar import LineGrammar
from planner.lm.model import checkpoint_hash, load_checkpoint, set_threads
from planner.lm.prompt_frame import PlainFrame, chat_frame, few_shot_text, framed_prefix
from planner.lm.pruning import PrunedGrammar, failed_prefix_bans
from planner.lm.text import draft_text, prompt_parts

CHECKPOINTS = ASSETS_DIR / "checkpoints"
MAX_PLAN_TOKENS = 320  # a 30-step plan is about 300 tokens of the domain tokenizer
MAX_PLAN_TOKENS_HF = 640  # and up to twice that in a pretrained model's pieces
FIRST_DRAFT_TOP_K = 10  # the paper samples the first draft from the 10 most likely tokens


@dataclass
class Context:
    """One outer round's fixed part: the cached prefix, the draft header's tokens, the grammar, and
    the map to the ids the model reads (None: the scene's own)."""

    cache: PrefixCache
    header: list[int]
    grammar: PlanGrammar | LineGrammar | PrunedGrammar | None
    ids: IdMap | None
    suffix: list[int] = field(default_factory=list)  # after the draft: a chat template's end of turn and assistant header
    read: int = 0  # tokens the model has read in this round: the prefix, then every continuation fed (`PlanTrace.prompt_tokens`)


class LMPlanner:
    """Shared machinery: the checkpoint, the prompt prefix, one draft."""

    name = "lm"
    default_checkpoint = "planner-supervised"

    def __init__(self, options: PlannerOptions, loaded: tuple | None = None):
        """`loaded`: (model, `HFCodec`) of `options.model` already in memory, as the LoRA training
        rounds solve with the adapters they train; None loads the model the options name."""
        set_threads(int(os.environ.get("EMBODIED_TORCH_THREADS", 1)))
        self.frame, self.max_plan_tokens = PlainFrame(), MAX_PLAN_TOKENS
        if options.model:
            from planner.lm.hf import load_hf_model, model_hash

            self.model, self.tok = loaded or load_hf_model(options.model, options.device, options.dtype, options.lora)
            self.manifest, self.checkpoint_hash = {}, model_hash(options.model, options.lora)
            self.frame, self.max_plan_tokens = chat_frame(self.tok.hf), MAX_PLAN_TOKENS_HF
            self.scheme, self.classes = IdScheme.RAW, classes_of({})
        else:
            folder = Path(options.checkpoint) if options.checkpoint else CHECKPOINTS / self.default_checkpoint
            self.model, self.tok, self.manifest = load_checkpoint(folder, options.device)
            self.checkpoint_hash = checkpoint_hash(folder)
            self.scheme, self.classes = scheme_of(self.manifest), classes_of(self.manifest)
        self.options = options
        self.few_shot = few_shot_text(few_shot_examples(options.few_shot, options.seed)) if options.few_shot else ""
        self.rng = np.random.default_rng(options.seed)
        self.last_trace: PlanTrace | None = None

    def grammar(self, graph: dict) -> PlanGrammar | LineGrammar:
        """The constraint of this model's tokenizer: the domain grammar, or token tries over a pretrained tokenizer's pieces."""
        if self.options.model:
            return LineGrammar(self.tok.hf, graph, self.model.get_output_embeddings().weight.shape[0])
        return PlanGrammar(self.tok, graph)

    def prefix(self, inp: PlannerInput) -> Context:
        """The round's context: the prompt up to the draft header, in the model's ids, cached."""
        ids = model_ids(self.scheme, inp.scene_graph, words=(inp.title, inp.description), classes=self.classes)
        graph = ids.graph(inp.scene_graph) if ids else inp.scene_graph
        title, description, feedback = (inp.title, inp.description, inp.feedback) if ids is None else \
            (ids.text(inp.title), ids.text(inp.description), ids.lines(inp.feedback))  # fmt: skip
        head, header = prompt_parts(title, description, graph, feedback, self.options.history)
        cache = PrefixCache(self.model, self.tok.prefix_ids(framed_prefix(self.frame, head, self.few_shot)), self.options.device)
        grammar = self.grammar(graph) if self.options.constrained else None
        if self.options.prune_failed and grammar is not None:  # PlannerOptions refuses pruning without the grammar
            grammar = self.pruned(grammar, inp, ids)
        suffix = self.tok.encode(self.frame.after) if self.frame.after else []
        return Context(cache, self.tok.encode(header), grammar, ids, suffix, cache.length)

    def pruned(self, grammar: PlanGrammar | LineGrammar, inp: PlannerInput, ids: IdMap | None) -> PlanGrammar | LineGrammar | PrunedGrammar:
        """`grammar` less every plan prefix that already failed (`PlannerOptions.prune_failed`), in the model's ids."""
        bans = failed_prefix_bans(grammar, [ids.lines(p) if ids else p for p in inp.previous_plans], inp.failed_steps)
        return PrunedGrammar(grammar, bans) if bans else grammar

    def plan(self, inp: PlannerInput) -> list[str]:
        """The planner's solution from its last plan (None: from `Null`). With `restarts`, a solution that
        repeats a plan already tried (executed, or judged by the world model), or is empty, is solved
        again from a sampled draft (`restart_from`), up to `restarts` times; the trace keeps every draft. When no
        restart finds a new plan, the first solution stands if it has lines (`PlanTrace.kept_first`):
        an empty plan would end the episode, while a plan the world model only judged can still be run."""
        ctx = self.prefix(inp)
        trace = self.solve(ctx, tuple(inp.previous_plans[-1]) if inp.previous_plans else None, sampled=False)
        first, tried = trace.drafts[-1], {tuple(p) for p in inp.previous_plans}

        def is_new(plan: tuple[str, ...]) -> bool:
            return bool(plan) and plan not in tried

        for _ in range(self.options.restarts):
            if is_new(trace.drafts[-1]):
                break
            tried.add(trace.drafts[-1])
            start = (trace.drafts[-1] or None) if self.options.restart_from is RestartFrom.LAST else None
            trace = trace.then(self.solve(ctx, start, sampled=True))
        keep_first = trace.restarts > 0 and bool(first) and not is_new(trace.drafts[-1])
        self.last_trace = replace(trace, prompt_tokens=ctx.read, kept_first=keep_first)
        return list(first if keep_first else trace.drafts[-1])

    def solve(self, ctx: Context, start: tuple[str, ...] | None, sampled: bool) -> PlanTrace:
        """The plan for one context from `start` (the last plan; None: none yet, `Null`); `sampled`: the
        first draft after `start` drawn top-k, a restart's."""
        raise NotImplementedError

    def sampling(self, sampled: bool) -> tuple[int | None, np.random.Generator | None]:
        """(top_k, rng) of a draft: sampled from the most likely tokens with the planner's seeded generator, or greedy."""
        return (FIRST_DRAFT_TOP_K, self.rng) if sampled else (None, None)

    def continuation(self, ctx: Context, draft: tuple[str, ...] | None) -> list[int]:
        """What follows the cached prefix before the model writes: the draft header, `draft` (in the
        model's ids; None: Null), the frame's close."""
        return ctx.header + self.tok.encode(draft_text(draft)) + ctx.suffix

    def draft(self, ctx: Context, previous: tuple[str, ...] | None, top_k: int | None = None, rng: np.random.Generator | None = None,
              top_p: float | None = None):  # fmt: skip
        """(lines in scene ids, forward passes, tokens written) of one draft after `previous` (None: the Null draft)."""
        continuation = self.continuation(ctx, ctx.ids.lines(previous) if ctx.ids and previous else previous)
        ctx.read += len(continuation)
        result = decode(ctx.cache, continuation, self.tok, ctx.grammar, self.max_plan_tokens, top_k, rng, top_p)
        lines, _ = self.tok.decode_lines(result.tokens)
        return (ctx.ids.lines(lines, to_model=False) if ctx.ids else tuple(lines)), result.forward_passes, len(result.tokens)


def few_shot_examples(n: int, seed: int) -> list[tuple[str, str, tuple[str, ...]]]:
    """`n` expert examples (title, description, plan) of training tasks in the small dataset's
    training houses, one template each before any repeats, drawn with `seed`."""
    from embodied.tasks.dataset import DatasetConfig, iter_tasks
    from embodied.tasks.spec import TaskSpec

    tasks = sorted((t for t in iter_tasks(DatasetConfig.small(), ("train",)) if isinstance(t, TaskSpec)), key=lambda t: t.id)
    order = [tasks[int(i)] for i in np.random.default_rng(seed).permutation(len(tasks))]
    seen: set[str] = set()
    first = [t for t in order if t.template not in seen and not seen.add(t.template)]
    chosen = (first + [t for t in order if t not in first])[:n]
    return [(t.title, t.description, tuple(t.expert_plan)) for t in chosen]


class SupervisedPlanner(LMPlanner):
    """One draft per round from `Null`: the supervised model re-plans from scratch, the feedback in its prompt."""

    name = "supervised"
    refines_last_plan = False  # self-refine drafts from its own last plan instead

    def solve(self, ctx: Context, start: tuple[str, ...] | None, sampled: bool) -> PlanTrace:
        previous = start if self.refines_last_plan else None
        lines, passes, written = self.draft(ctx, previous, *self.sampling(sampled))
        return PlanTrace((lines,), False, passes + 1, written)


class SelfRefinePlanner(SupervisedPlanner):
    """The supervised model refining its own last plan once per round (no equilibrium training)."""

    name = "self-refine"
    refines_last_plan = True


class EquilibriumPlanner(LMPlanner):
    """Refines its own draft until it stops changing (the inner loop); re-solves from the last
    equilibrium when the outer loop brings feedback."""

    name = "equilibrium"
    default_checkpoint = "planner-equilibrium"

    def solve(self, ctx: Context, start: tuple[str, ...] | None, sampled: bool) -> PlanTrace:
        """The fixed point from `start`, or (None) from a first draft x_0 = f(Null, c), sampled as the paper does;
        from `start`, the first step x_1 = f(x*, c) is sampled when `sampled` (a restart) or `resolve_first_draft` says so."""
        costs, draft = [1, 0], start  # forward passes (the prefix's one), tokens written

        def step(rows: list[int], drafts: list[tuple[str, ...] | None], top_k: int | None = None, rng=None) -> list[tuple[str, ...]]:
            lines, passes, written = self.draft(ctx, drafts[0], top_k, rng)
            costs[0], costs[1] = costs[0] + passes, costs[1] + written
            return [lines]

        if draft is None:
            draft = step([0], [None], *self.sampling(True))[0]
        elif sampled or self.options.resolve_first_draft is FirstDraft.SAMPLED:  # the outer round's first step, x_1 = f(x*, c)
            draft = step([0], [draft], *self.sampling(True))[0]
        loop = fixed_points(step, [draft], self.options.max_iters - 1)[0]
        return PlanTrace(loop.drafts, loop.converged, costs[0], costs[1], cycle=loop.period if loop.period > 1 else 0)
