"""The planner interface: text in, script lines out. A planner never sees MuJoCo.

A planner gets a `PlannerInput` (the task's title and description, the scene as text and as a
VirtualHome-style graph, the feedback sentences so far and its own earlier plans) and returns
script lines such as `[GRAB] <cup> (12)`. Lines need not be valid: a malformed line is executed
as feedback ("... is not a script line"), never as a crash.

Optional attributes a planner may have, read with `getattr` by the episode runner:
- `reads_privileged = True`: it may read `PlannerInput.privileged` (the goal and the expert
  plan); every other planner gets an empty dict there. Only oracles declare it.
- `last_trace`: a `PlanTrace` of its last `plan` call (language-model planners), for the
  metrics (inner iterations, forward passes, generated tokens) and the report.
- `checkpoint_hash`: a hash of its learned weights, part of an evaluation's run identity.

A `WorldModel` predicts, for the scene it is shown and a plan, the feedback sentence the
executor would give (None: it predicts success), so a closed loop can refine a plan without
executing it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum
from typing import Protocol


@dataclass(frozen=True)
class PlannerInput:
    task_id: str
    title: str
    description: str
    scene_text: str  # `SymbolicState.describe()` of the current state
    scene_graph: dict  # `SymbolicState.to_graph()` of the current state (nodes, edges, robot_id)
    feedback: tuple[str, ...] = ()  # feedback sentences, oldest first
    previous_plans: tuple[tuple[str, ...], ...] = ()  # the plans already tried, oldest first
    privileged: dict = field(default_factory=dict)  # goal and expert plan: only for planners with `reads_privileged`
    failed_steps: tuple[int | None, ...] = ()  # per earlier plan, its failing step's index (None: none, or a world model's)

    def prompt(self) -> str:
        """The whole input as one text, for language-model planners."""
        parts = [f"Task: {self.title}", f"Description: {self.description}", "Scene:", self.scene_text]
        for i, (plan, fb) in enumerate(zip(self.previous_plans, self.feedback, strict=False)):
            parts += [f"Attempt {i + 1}:", *plan, f"Feedback: {fb}"]
        parts.append("Plan:")
        return "\n".join(parts)


@dataclass(frozen=True)
class PlanTrace:
    """How an iterative planner reached its plan: every draft of its inner loop, first to last."""

    drafts: tuple[tuple[str, ...], ...]  # each inner iterate's plan lines; the last is what `plan` returned (unless `kept_first`)
    converged: bool  # the last draft repeated the one before it (a fixed point), not the iteration cap
    forward_passes: int  # model forward passes over all drafts (prefill and decoding steps)
    generated_tokens: int  # tokens decoded over all drafts
    restarts: int = 0  # solves begun again from a sampled draft because the last repeated a plan already tried
    cycle: int = 0  # the period of the cycle the last solve's drafts entered (0: none); its last draft was not decoded again
    prompt_tokens: int = 0  # tokens the model read (prompts and drafts fed, not written): API planners' usage, Tree-Planner's scoring
    kept_first: bool = False  # no restart found a new plan, so the first solve's last draft was returned, not the last draft

    @property
    def inner_iterations(self) -> int:
        return len(self.drafts)

    def then(self, restart: PlanTrace) -> PlanTrace:
        """This trace followed by a restart's: every draft kept, costs added, converged as the restart."""
        return PlanTrace(self.drafts + restart.drafts, restart.converged, self.forward_passes + restart.forward_passes,
                         self.generated_tokens + restart.generated_tokens, self.restarts + restart.restarts + 1, restart.cycle,
                         self.prompt_tokens + restart.prompt_tokens)  # fmt: skip

    def to_json(self) -> dict:
        return {"drafts": [list(d) for d in self.drafts], "converged": self.converged, "cycle": self.cycle,
                "inner_iterations": self.inner_iterations, "forward_passes": self.forward_passes,
                "generated_tokens": self.generated_tokens, "prompt_tokens": self.prompt_tokens, "restarts": self.restarts,
                "kept_first": self.kept_first}  # fmt: skip


class Planner(Protocol):
    name: str

    def plan(self, inp: PlannerInput) -> list[str]:
        """Script lines for the task, one action per line."""
        ...


class WorldModel(Protocol):
    name: str

    def predict(self, inp: PlannerInput, plan: list[str]) -> str | None:
        """The feedback sentence executing `plan` from the scene of `inp` would give (the first
        failing step's sentence, or the unmet-goal sentence), or None for predicted success."""
        ...


class FirstDraft(StrEnum):
    """How an iterative planner decodes the first draft of a re-solve from its last equilibrium (an
    outer round). The first draft from `Null` is always sampled (top-k, seeded)."""

    SAMPLED = "sampled"  # x_1 = f(x*, c) sampled from the 10 most likely tokens, as the paper's outer loop does
    GREEDY = "greedy"  # the most likely tokens: feedback that leaves them unchanged gives the same plan back


class RestartFrom(StrEnum):
    """Where a restart (`PlannerOptions.restarts`) begins when a solution repeats a plan already tried."""

    NULL = "null"  # a first draft sampled from `Null`: a new plan, the feedback read only through the prompt
    LAST = "last"  # x_1 = f(x*, c) sampled from the repeated solution (planners that refine their last plan): a plan near it


DEVICES = ("cpu", "cuda")
DTYPES = ("float32", "bfloat16", "float16")


@dataclass(frozen=True)
class PlannerOptions:
    checkpoint: str | None = None  # a checkpoint folder (`embodied train ...`); None: the planner's committed default
    max_iters: int = 20  # inner-loop cap of iterative planners (the paper: 10 while training, 20 at test time)
    history: int = 3  # feedback sentences kept in the prompt (the last K)
    seed: int = 0  # sampling seed of the first draft
    constrained: bool = True  # decode only well-formed lines over the scene's objects (language-model planners)
    # Language-model planners: a plan that repeats one already tried is solved again from a sampled draft, up to this many
    # times per call. 0 is the paper's protocol (a repeated equilibrium ends the episode).
    restarts: int = 0
    resolve_first_draft: FirstDraft = FirstDraft.GREEDY  # a `FirstDraft` or its name
    restart_from: RestartFrom = RestartFrom.NULL  # a `RestartFrom` or its name
    # Language-model planners: never write a plan that begins with the lines up to and with the failing step of a plan that
    # failed there (`planner.lm.pruning`); sound when every plan runs from the task's start (`--replan-from reset`).
    prune_failed: bool = False
    plans: str | None = None  # the `plans` planner's file of task id -> plan lines (`embodied evaluate --plans`)
    # Any local Hugging Face causal LM instead of the committed checkpoints (`planner.lm.hf`).
    model: str | None = None  # a folder with config.json, weights and a tokenizer
    lora: str | None = None  # a LoRA adapter folder (`embodied train ... --lora-r`) loaded over `model`
    device: str = "cpu"  # cpu | cuda
    dtype: str = "float32"  # float32 | bfloat16 | float16
    few_shot: int = 0  # expert examples of the train split put before the task (for untrained models)
    # API models behind an OpenAI-compatible server (`planner.openai_compatible`).
    base_url: str | None = None  # e.g. http://127.0.0.1:8000/v1
    api_model: str | None = None  # the served model's name
    api_key_env: str = "OPENAI_API_KEY"  # the variable the key is read from; the key itself is never stored
    timeout_s: float = 60.0  # per request
    retries: int = 2  # further tries after a timeout, a refused connection, 429 or 5xx
    tree_samples: int = 25  # Tree-Planner: plans sampled into its action tree (N)
    batch_size: int = 1  # Tree-Planner: plans sampled at once (1: one after another, each after the cached prompt)
    # A learned step world model fails the first step whose p(ok) is under this; None: the first whose likeliest verdict is
    # not ok. Above 0.5 it rejects more plans (`embodied bench world-model` shows the trade bar by bar).
    wm_bar: float | None = None

    def __post_init__(self) -> None:
        for name, kind, what in (("resolve_first_draft", FirstDraft, "first draft"), ("restart_from", RestartFrom, "restart start")):
            try:
                object.__setattr__(self, name, kind(getattr(self, name)))
            except ValueError:
                valid = ", ".join(m.value for m in kind)
                raise ValueError(f"unknown {what} {getattr(self, name)!r}; valid: {valid}") from None
        if self.prune_failed and not self.constrained:
            raise ValueError("prune_failed forbids failed prefixes through the plan grammar: it needs constrained decoding")
        if self.device not in DEVICES:
            raise ValueError(f"unknown device {self.device!r}; valid: {', '.join(DEVICES)}")
        if self.dtype not in DTYPES:
            raise ValueError(f"unknown dtype {self.dtype!r}; valid: {', '.join(DTYPES)}")
