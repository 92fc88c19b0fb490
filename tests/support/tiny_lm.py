"""Tiny language-model pieces for the planner's tests: a config small enough to train in
seconds, the kitchen's scene graph and expert plan, examples of it, and a few optimiser steps."""

import torch

from embodied.state.declared import declared_state
from planner.lm.model import ModelConfig
from planner.training.examples import Example
from planner.training.supervised import train_step
from tests.support.kitchen import SPEC, kitchen_task

TINY = ModelConfig(hidden=32, layers=2, heads=2, intermediate=64, max_positions=512)


GRAPH = declared_state(SPEC).to_graph()


PLAN = tuple(kitchen_task().expert_plan)


def tiny_example(**kw) -> Example:
    task = kitchen_task()
    return Example(task.id, task.title, task.description, GRAPH, PLAN, **kw)


def fit_steps(model, batch, steps: int) -> None:
    """`steps` optimiser steps on one batch (the production step, unclipped)."""
    opt = torch.optim.AdamW(model.parameters(), lr=3e-3)
    for _ in range(steps):
        train_step(model, opt, batch, lr=3e-3, grad_clip=float("inf"))


def goal_example():
    return tiny_example(goal=tuple((g.relation, g.node, g.target) for g in kitchen_task().goal))


def dropped(plan: tuple[str, ...], i: int) -> tuple[str, ...]:
    return plan[:i] + plan[i + 1 :]
