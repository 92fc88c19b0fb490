"""Solving equilibria in batches, and the feedback the symbolic executor gives them.

`solve` runs the inner loop x_{t+1} = f(x_t, c) for many examples at once (greedy, batched,
constrained): every example whose draft changed is decoded again from its new draft, until each
repeats itself or `max_iters` is reached. Training the equilibrium planner and the world model
both use it; what the executor makes of an equilibrium is `Example.outcome`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from tqdm import tqdm

from planner.batch_decoding import decode_batch
from planner.data import Example
from planner.decoding import PlanGrammar
from planner.labels import IdMap, IdScheme, model_ids, renamed
from planner.lm_planner import MAX_PLAN_TOKENS
from planner.text import draft_text, prompt_parts
from planner.tokenizer import PlanTokenizer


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
    """The equilibrium of every example, starting from its draft (None: from Null). The model reads
    and writes the ids of `scheme`; drafts come back in the scene's ids."""
    drafts = [[e.draft] if e.draft is not None else [] for e in examples]
    current = [e.draft for e in examples]
    converged = [False] * len(examples)
    maps = [model_ids(scheme, e.graph, words=(e.title, e.description)) for e in examples]
    shown = [e if m is None else renamed(replace(e, draft=None), m) for e, m in zip(examples, maps, strict=True)]
    grammars = [PlanGrammar(tok, e.graph) for e in shown]
    bar = tqdm(total=max_iters, desc="inner loop", unit="iteration", disable=not progress, leave=False)
    for _ in range(max_iters):
        active = [i for i, done in enumerate(converged) if not done]
        if not active:
            break
        for start in range(0, len(active), batch_size):
            rows = active[start : start + batch_size]
            prompts = [_prompt(tok, shown[i], _to_model(maps[i], current[i]), history) for i in rows]
            for i, out in zip(rows, decode_batch(model, tok, prompts, [grammars[i] for i in rows], MAX_PLAN_TOKENS), strict=True):
                new = tuple(tok.decode_lines(out.tokens)[0])
                new = new if maps[i] is None else maps[i].lines(new, to_model=False)
                converged[i] = new == current[i]
                drafts[i].append(new)
                current[i] = new
        bar.update(1)
    bar.close()
    return [Solution(e, tuple(d), c) for e, d, c in zip(examples, drafts, converged, strict=True)]


def _to_model(ids: IdMap | None, draft: tuple[str, ...] | None) -> tuple[str, ...] | None:
    return draft if ids is None or draft is None else ids.lines(draft)


def _prompt(tok: PlanTokenizer, example: Example, draft: tuple[str, ...] | None, history: int) -> list[int]:
    head, header = prompt_parts(example.title, example.description, example.graph, example.feedback, history)
    return [tok.bos_id, *tok.encode(head + header + draft_text(draft))]


def continued(solution: Solution, feedback: str) -> Example:
    """The next outer round of a failed solution: its feedback appended, its equilibrium the draft."""
    e = solution.example
    return replace(e, feedback=(*e.feedback, feedback), draft=solution.equilibrium)
