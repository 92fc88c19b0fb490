"""Solving equilibria in batches, for the training rounds.

`solve` runs the inner loop x_{t+1} = f(x_t, c) for many examples at once (greedy, batched,
constrained) with the planner's own `planner.lm.fixed_point.fixed_points`: every example whose
draft is new is decoded again from it, until its drafts repeat or `max_iters` is reached.
`continued` is a failed solution's next outer round. What the symbolic executor makes of an
equilibrium is `Example.outcome`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from tqdm import tqdm

from planner.lm.batch_decoding import decode_batch
from planner.lm.fixed_point import fixed_points
from planner.lm.grammar import PlanGrammar
from planner.lm.id_schemes import IdMap, IdScheme, model_ids, renamed
from planner.lm.planners import MAX_PLAN_TOKENS
from planner.lm.text import draft_text, prompt_parts
from planner.lm.tokenizer import PlanTokenizer
from planner.training.examples import Example


@dataclass(frozen=True)
class Solution:
    example: Example  # what was solved (its draft: where the inner loop started)
    drafts: tuple[tuple[str, ...], ...]  # every iterate, the equilibrium last
    converged: bool

    @property
    def equilibrium(self) -> tuple[str, ...]:
        return self.drafts[-1]


def solve(model, tok: PlanTokenizer, examples: list[Example], max_iters: int, history: int, batch_size: int = 16,
          progress: bool = True, scheme: IdScheme = IdScheme.RAW) -> list[Solution]:  # fmt: skip
    """The equilibrium of every example, starting from its draft (None: from Null), after at most
    `max_iters` decoded drafts. The model reads and writes the ids of `scheme`; drafts come back in
    the scene's ids."""
    maps = [model_ids(scheme, e.graph, words=(e.title, e.description)) for e in examples]
    shown = [e if m is None else renamed(replace(e, draft=None), m) for e, m in zip(examples, maps, strict=True)]
    grammars = [PlanGrammar(tok, e.graph) for e in shown]
    bar = tqdm(total=max_iters, desc="inner loop", unit="iteration", disable=not progress, leave=False)

    def step(rows: list[int], drafts: list[tuple[str, ...] | None]) -> list[tuple[str, ...]]:
        out: list[tuple[str, ...]] = []
        for start in range(0, len(rows), batch_size):
            chunk = list(zip(rows[start : start + batch_size], drafts[start : start + batch_size], strict=True))
            prompts = [_prompt(tok, shown[i], _to_model(maps[i], d), history) for i, d in chunk]
            decoded_rows = decode_batch(model, tok, prompts, [grammars[i] for i, _ in chunk], MAX_PLAN_TOKENS)
            for (i, _), decoded in zip(chunk, decoded_rows, strict=True):
                new = tuple(tok.decode_lines(decoded.tokens)[0])
                out.append(new if maps[i] is None else maps[i].lines(new, to_model=False))
        bar.update(1)
        return out

    loops = fixed_points(step, [e.draft for e in examples], max_iters)
    bar.close()
    return [Solution(e, loop.drafts, loop.converged) for e, loop in zip(examples, loops, strict=True)]


def _to_model(ids: IdMap | None, draft: tuple[str, ...] | None) -> tuple[str, ...] | None:
    return draft if ids is None or draft is None else ids.lines(draft)


def _prompt(tok: PlanTokenizer, example: Example, draft: tuple[str, ...] | None, history: int) -> list[int]:
    head, header = prompt_parts(example.title, example.description, example.graph, example.feedback, history)
    return [tok.bos_id, *tok.encode(head + header + draft_text(draft))]


def continued(solution: Solution, feedback: str) -> Example:
    """The next outer round of a failed solution: its feedback appended, its equilibrium the draft."""
    e = solution.example
    return replace(e, feedback=(*e.feedback, feedback), draft=solution.equilibrium)
