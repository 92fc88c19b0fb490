"""The inner loop x_{t+1} = f(x_t, c): one function for the planner at test time and for training.

`fixed_points` iterates a batched step over many rows at once; each row stops when its last draft
repeats an earlier one, or when it has run `max_steps` steps. A greedy draft depends only on the
draft before it and the context, so once a draft repeats an earlier one the iterates cycle with
that period for good: a period of 1 is a fixed point, and a longer cycle is cut short there, its
last draft the iterate the cap would have ended on (`cycle_end`), without decoding the rest of
the cycle again. The equilibrium planner (`planner.lm.planners`) runs it on one row with its
cached prefix, the training rounds (`planner.training.equilibria`) on hundreds of rows, batched.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

Plan = tuple[str, ...]
# The step: (the rows to step, their current drafts; None: Null) -> each row's next draft.
Step = Callable[[list[int], list[Plan | None]], list[Plan]]


@dataclass(frozen=True)
class InnerLoop:
    """One row's iterates, its start first (when it had one), the equilibrium last."""

    drafts: tuple[Plan, ...]
    period: int  # 1: a fixed point; more: a cycle of that period; 0: the step cap came first

    @property
    def converged(self) -> bool:
        """The last draft repeated the one before it (a fixed point), not the cap or a longer cycle."""
        return self.period == 1

    @property
    def equilibrium(self) -> Plan:
        return self.drafts[-1]


def fixed_points(step: Step, starts: Sequence[Plan | None], max_steps: int) -> list[InnerLoop]:
    """Run `step` on every row from its start until its drafts repeat or it has stepped `max_steps` times."""
    drafts: list[list[Plan]] = [[s] if s is not None else [] for s in starts]
    current, period = list(starts), [0] * len(starts)
    cap = [len(d) + max_steps for d in drafts]  # drafts a row holds when the cap stops it
    done = [max_steps <= 0] * len(starts)
    while active := [i for i, d in enumerate(done) if not d]:
        for i, new in zip(active, step(active, [current[i] for i in active]), strict=True):
            drafts[i].append(new)
            current[i] = new
            period[i], end = cycle_end(drafts[i], cap[i])
            if period[i]:
                drafts[i] += [drafts[i][end]] if drafts[i][end] != new else []
            done[i] = bool(period[i]) or len(drafts[i]) >= cap[i]
    return [InnerLoop(tuple(d), p) for d, p in zip(drafts, period, strict=True)]


def cycle_end(drafts: list[Plan], max_drafts: int) -> tuple[int, int]:
    """(period, end) of an inner loop whose last draft repeats an earlier one (drafts[0] the start,
    each next one decoded from the one before, so the iterates repeat with that period from then
    on; period 1 is a fixed point): `end` indexes the draft that running on to `max_drafts` drafts
    would end on. (0, len(drafts) - 1) when the last draft is new."""
    first = drafts.index(drafts[-1])
    period = len(drafts) - 1 - first
    return (period, first + (max_drafts - 1 - first) % period) if period else (0, first)
