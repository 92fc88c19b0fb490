"""Training examples for the planner and the world model: text pairs, id relabelling, batches.

An `Example` is what the model reads and what it should write: the task's words, the scene graph
it starts from, the feedback so far and the draft plan (both empty for supervised examples), and
the target text. `relabel` renames every object id of an example at random (`planner.lm.id_schemes`:
random ids, or the class scheme's ranks shuffled), the same way in the scene lines, the
description, the feedback, the draft and the target, so that a model cannot succeed by
remembering the ids of the training houses.
`Batcher` turns examples into padded tensors whose labels are -100 on the prompt, so the loss
counts the target tokens only.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import torch

from embodied.execution.outcome import Outcome, plan_outcome
from embodied.scene.spec import SceneSpec
from embodied.state.declared import declared_state
from embodied.state.goals import goal_from_rows
from embodied.state.symbolic import SymbolicState
from embodied.tasks.spec import SceneRef, TaskSpec, apply_edits, load_scene
from planner.lm.id_schemes import IdScheme, model_ids, random_ids, renamed
from planner.lm.roles import Role
from planner.lm.text import prompt_text, step_world_model_segments, target_text, world_model_prompt
from planner.lm.tokenizer import PlanTokenizer

IGNORE = -100  # label of a position the loss skips


@dataclass(frozen=True)
class Example:
    task_id: str
    title: str
    description: str
    graph: dict  # `SymbolicState.to_graph()` of the state the plan starts from
    target: tuple[str, ...]  # the lines to write (a plan; a world model's feedback sentence is one line)
    feedback: tuple[str, ...] = ()
    draft: tuple[str, ...] | None = None
    goal: tuple[tuple, ...] = ()  # the task's goal rows (relation, node, target): never in the prompt; for the feedback it earns
    # A world-model example: `draft` is the plan judged, `target` its (kind, sentence); a step world model's, the
    # verdicts: an `ok` per step that runs, then the kind and sentence of the failing step or of the whole plan.
    role: Role = Role.PLANNER

    def segments(self, history: int) -> list[tuple[str, bool]]:
        """The example's text as (text, written by the model) pieces; the loss counts the written ones."""
        if self.role.judges_steps:
            tracked = self.role is Role.TRACKED_STEP_WORLD_MODEL
            return step_world_model_segments(self.title, self.description, self.graph, self.draft or (), self.target, tracked)
        if self.role is Role.WORLD_MODEL:
            prompt = world_model_prompt(self.title, self.description, self.graph, self.draft or ())
        else:
            prompt = prompt_text(self.title, self.description, self.graph, self.feedback, history, self.draft)
        return [(prompt, False), (target_text(self.target), True)]

    def text(self, history: int) -> str:
        return "".join(text for text, _ in self.segments(history))

    def prompt(self, history: int) -> str:
        """The text before the model's first written token."""
        return self.segments(history)[0][0]

    def target_text(self) -> str:
        return target_text(self.target)

    def outcome(self, plan: Sequence[str]) -> Outcome:
        """What the symbolic executor makes of `plan` run from this example's start, against its goal
        (`embodied.execution.outcome.plan_outcome`): the feedback it earns, or success."""
        return plan_outcome(SymbolicState.from_graph(self.graph), goal_from_rows(self.goal), plan)


def supervised_examples(tasks: list[TaskSpec]) -> list[Example]:
    """One example per task: Null draft, no feedback -> the expert plan."""
    return [example_of(t) for t in tasks]


def example_of(task: TaskSpec) -> Example:
    goal = tuple((g.relation, g.node, g.target) for g in task.goal)
    return Example(task.id, task.title, task.description, start_graph(task), tuple(task.expert_plan), goal=goal)


def start_graph(task: TaskSpec) -> dict:
    """The scene graph a planner sees at the task's start (initial edits applied). Houses are kept
    per scene reference, since tasks come grouped by house and generating one takes a while."""
    return declared_state(apply_edits(house(task.scene), task.initial_edits)).to_graph()


@lru_cache(maxsize=4)
def house(ref: SceneRef) -> SceneSpec:
    """The house of a scene reference, kept for the next tasks of the same house."""
    return load_scene(ref)


def relabel(example: Example, rng: np.random.Generator, scheme: IdScheme = IdScheme.RAW) -> Example:
    """`example` with its ids drawn at random: RAW, every node a distinct random id below
    NUMBER_TOKENS; CLASS and MENTION, the class scheme with ranks shuffled (MENTION: after the
    objects the words name, `planner.lm.id_schemes`)."""
    if IdScheme(scheme) is IdScheme.RAW:
        return renamed(example, random_ids(example.graph, rng))
    return renamed(example, model_ids(scheme, example.graph, rng, (example.title, example.description)))


def in_model_ids(example: Example, scheme: IdScheme) -> Example:
    """`example` as a model of `scheme` reads it at inference (CLASS: ranks in id order)."""
    ids = model_ids(scheme, example.graph, words=(example.title, example.description))
    return example if ids is None else renamed(example, ids)


@dataclass(frozen=True)
class Encoded:
    ids: list[int]
    prompt_length: int  # tokens before the first one the model writes (the [bos] included)
    written: tuple[bool, ...]  # per token: written by the model (the loss counts it) or read


def encode(example: Example, tokenizer: PlanTokenizer, history: int) -> Encoded:
    ids, written = [tokenizer.bos_id], [False]
    for text, by_model in example.segments(history):
        tokens = tokenizer.encode(text)
        ids += tokens
        written += [by_model] * len(tokens)
    return Encoded(ids, written.index(True) if True in written else len(ids), tuple(written))


Augment = Callable[[Example, np.random.Generator], Example]  # an example as drawn for one epoch (e.g. `drafts.DraftMix`)


class Batcher:
    """Shuffled batches of encoded examples in the ids of `scheme`, drawn at random afresh each
    epoch with probability `relabel_p` (else as at inference), each then passed through `augment`
    (which so sees the ids the model reads: `plan_order` sorts by them)."""

    def __init__(self, examples: list[Example], tokenizer: PlanTokenizer, batch_size: int, relabel_p: float, history: int, seed: int,
                 scheme: IdScheme = IdScheme.RAW, augment: Augment | None = None):  # fmt: skip
        self.examples, self.tok, self.batch_size = examples, tokenizer, batch_size
        self.relabel_p, self.history, self.scheme, self.augment = relabel_p, history, IdScheme(scheme), augment
        self.rng = np.random.default_rng(seed)

    def epoch(self) -> Iterator[dict[str, torch.Tensor]]:
        order = self.rng.permutation(len(self.examples))
        for start in range(0, len(order), self.batch_size):
            chosen = [self.examples[int(i)] for i in order[start : start + self.batch_size]]
            chosen = [relabel(e, self.rng, self.scheme) if self.rng.random() < self.relabel_p else in_model_ids(e, self.scheme)
                      for e in chosen]  # fmt: skip
            if self.augment is not None:
                chosen = [self.augment(e, self.rng) for e in chosen]
            yield collate([encode(e, self.tok, self.history) for e in chosen], self.tok.pad_id)

    def __len__(self) -> int:
        return (len(self.examples) + self.batch_size - 1) // self.batch_size


def collate(batch: list[Encoded], pad_id: int) -> dict[str, torch.Tensor]:
    """input_ids, attention_mask, labels (B, T): right-padded; labels are IGNORE on the prompt and the padding."""
    width = max(len(e.ids) for e in batch)
    ids = torch.full((len(batch), width), pad_id, dtype=torch.long)
    labels = torch.full((len(batch), width), IGNORE, dtype=torch.long)
    mask = torch.zeros((len(batch), width), dtype=torch.long)
    for row, e in enumerate(batch):
        n = len(e.ids)
        ids[row, :n] = torch.tensor(e.ids)
        written = torch.tensor(e.written)
        labels[row, :n] = torch.where(written, torch.tensor(e.ids), IGNORE)
        mask[row, :n] = 1
    return {"input_ids": ids, "attention_mask": mask, "labels": labels}
