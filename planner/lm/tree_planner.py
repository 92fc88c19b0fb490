"""Tree-Planner (Hu et al. 2023), the paper's strongest baseline, over any planner checkpoint or `--model`.

Plan sampling: N plans are sampled from the model's first draft (nucleus sampling, top-p
`TOP_P`, seeded, under the grammar unless unconstrained). Action-tree construction: they are
merged into a trie of script lines (`ActionTree`), each edge counting the plans through it, every
plan ending in an `END` node. Grounded deciding: from the root, wherever a node has more than one
child still open, the model chooses the child whose line it finds most likely after the task,
the scene, the feedback so far (the latest observation) and the lines already chosen (the sum of
the line's token log-probabilities, read from the prefix cache); a node with one open child is
followed without asking. The chosen path is the plan. On a failure, the step that failed
(`PlannerInput.failed_steps`; for a plan that ran to its end without the goal, its last
decision) is closed, and the next call decides again from the root: the same choices lead to the
closed node's next best sibling, which is backtracking. When every path is closed the plan
already tried comes back, which ends the episode. Costs: tokens written by the N samples, tokens
read (`prompt_tokens`: the prompt, each sample's draft header, and what scoring feeds), and every
forward pass of both.

Made for `--replan-from reset`, as the paper's protocol runs it: each plan is a whole path from
the task's start. With `PlannerOptions.batch_size` B > 1 the N samples are drawn B at a time in
one batch (`batch_decoding.decode_batch`), which a GPU runs in the time of one; the draws then
differ from the one-by-one ones, for the same seed.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import torch

from planner.base import PlannerInput, PlanTrace
from planner.lm.batch_decoding import decode_batch
from planner.lm.planners import Context, LMPlanner
from planner.lm.text import END

TOP_P = 0.95  # nucleus of the plan samples


@dataclass
class Node:
    line: str  # the script line (END for a plan's end; "" at the root)
    count: int = 0  # sampled plans through this node
    children: dict[str, Node] = field(default_factory=dict)
    closed: bool = False  # failed, or every path below it did

    def open_children(self) -> list[Node]:
        return [c for c in self.children.values() if not c.closed]


class ActionTree:
    """The sampled plans as a trie of lines; every plan ends in an END leaf."""

    def __init__(self, plans: list[tuple[str, ...]]):
        self.root = Node("")
        for plan in plans:
            node = self.root
            node.count += 1
            for line in (*plan, END):
                node = node.children.setdefault(line, Node(line))
                node.count += 1

    def close(self, path: tuple[str, ...], step: int) -> None:
        """Close the node of `path`'s line `step` (len(path): its END), then every node all of whose children are closed."""
        nodes, node = [self.root], self.root
        for line in (*path, END)[: step + 1]:
            node = node.children.get(line)
            if node is None:
                return  # not a path of this tree (a plan the episode was given another way)
            nodes.append(node)
        nodes[-1].closed = True
        for parent in reversed(nodes[:-1]):
            parent.closed = parent.closed or not parent.open_children()

    def last_decision(self, path: tuple[str, ...]) -> int:
        """The index of the deepest line of `path` that was chosen among open siblings (0 when none was)."""
        node, deepest = self.root, 0
        for i, line in enumerate((*path, END)):
            if len(node.open_children()) > 1:
                deepest = i
            node = node.children.get(line)
            if node is None:
                break
        return deepest

    @property
    def exhausted(self) -> bool:
        return self.root.closed or not self.root.open_children()


class TreePlanner(LMPlanner):
    """Sample N plans, merge them into an action tree, decide along it, backtrack on failures."""

    name = "tree-planner"
    default_checkpoint = "planner-supervised"

    def __init__(self, options):
        super().__init__(options)
        self.samples = options.tree_samples
        self.tree: ActionTree | None = None
        self.task_id: str | None = None

    def plan(self, inp: PlannerInput) -> list[str]:
        ctx = self.prefix(inp)
        costs = [0, 0]  # forward passes, tokens written
        if not inp.previous_plans or self.tree is None or inp.task_id != self.task_id:
            self.tree, self.task_id = self._grow(ctx, costs), inp.task_id
        else:
            last = tuple(inp.previous_plans[-1])
            step = inp.failed_steps[-1] if len(inp.failed_steps) == len(inp.previous_plans) else None
            self.tree.close(last, step if step is not None else self.tree.last_decision(last))
        path = tuple(inp.previous_plans[-1]) if self.tree.exhausted and inp.previous_plans else self._decide(ctx, costs)
        self.last_trace = PlanTrace((path,), False, costs[0], costs[1], prompt_tokens=ctx.read)
        return list(path)

    def _grow(self, ctx: Context, costs: list[int]) -> ActionTree:
        costs[0] += 1  # the prefix
        if self.options.batch_size > 1:
            return ActionTree(self._sample_batched(ctx, costs))
        plans = []
        for _ in range(self.samples):
            lines, passes, written = self.draft(ctx, None, rng=self.rng, top_p=TOP_P)
            plans.append(lines)
            costs[0], costs[1] = costs[0] + passes, costs[1] + written
        return ActionTree(plans)

    def _sample_batched(self, ctx: Context, costs: list[int]) -> list[tuple[str, ...]]:
        """The N samples, `batch_size` rows at a time, each row the whole prompt (no shared cache: on a GPU the rows cost one pass)."""
        prompt = ctx.cache.tokens + self.continuation(ctx, None)
        plans: list[tuple[str, ...]] = []
        while len(plans) < self.samples:
            rows = min(self.options.batch_size, self.samples - len(plans))
            results = decode_batch(self.model, self.tok, [prompt] * rows, [ctx.grammar] * rows, self.max_plan_tokens,
                                   self.options.device, rng=self.rng, top_p=TOP_P)  # fmt: skip
            for result in results:
                lines, _ = self.tok.decode_lines(result.tokens)
                plans.append(ctx.ids.lines(lines, to_model=False) if ctx.ids else tuple(lines))
                costs[1] += len(result.tokens)
            costs[0], ctx.read = costs[0] + results[0].forward_passes, ctx.read + rows * len(prompt)
        return plans

    def _decide(self, ctx: Context, costs: list[int]) -> tuple[str, ...]:
        """The path the model chooses from the root, following open children until END."""
        node, path = self.tree.root, []
        while True:
            options = node.open_children()
            if not options:
                return tuple(path)
            node = options[0] if len(options) == 1 else max(zip(self._scores(ctx, path, options, costs), options, strict=True),
                                                             key=lambda x: x[0])[1]  # fmt: skip
            if node.line == END:
                return tuple(path)
            path.append(node.line)

    def _scores(self, ctx: Context, path: list[str], options: list[Node], costs: list[int]) -> list[float]:
        """Each option's log-probability (summed over its tokens) after the prompt and the lines of `path`."""
        shown = (lambda lines: ctx.ids.lines(lines)) if ctx.ids else (lambda lines: lines)
        base = self.continuation(ctx, None) + self.tok.encode("".join(f"{x}\n" for x in shown(path)))
        ctx.cache.reset()
        last = ctx.cache.feed_all(base)[-1]
        start = ctx.cache.length + len(base)
        scores = []
        for option in options:
            tokens = self.tok.encode(END if option.line == END else shown([option.line])[0] + "\n")
            ctx.cache.rewind(start)
            logits = torch.cat([last[None], ctx.cache.feed_all(tokens[:-1])]) if len(tokens) > 1 else last[None]
            scores.append(float(torch.log_softmax(logits.float(), -1)[torch.arange(len(tokens)), tokens].sum()))
            costs[0], ctx.read = costs[0] + (len(tokens) > 1), ctx.read + len(tokens) - 1
        costs[0], ctx.read = costs[0] + 1, ctx.read + len(base)
        return scores
