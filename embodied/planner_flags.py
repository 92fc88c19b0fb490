"""The command line's planner flags, shared by `evaluate`, `bench planners` and `prompts`: one
place that turns them into a `PlannerOptions` (an unset flag keeps the planner's default)."""

from __future__ import annotations

import argparse
from dataclasses import replace

from planner.base import DEVICES, DTYPES, FirstDraft, PlannerOptions, RestartFrom

# flag dest -> PlannerOptions field, for every flag whose unset value (None) means "the default"
FIELDS = {
    "checkpoint": "checkpoint", "max_iters": "max_iters", "history": "history", "restarts": "restarts",
    "restart_from": "restart_from", "prune_failed": "prune_failed", "resolve_first_draft": "resolve_first_draft", "plans": "plans",
    "model": "model", "lora": "lora",
    "model_device": "device", "dtype": "dtype", "few_shot": "few_shot", "base_url": "base_url", "api_model": "api_model",
    "api_key_env": "api_key_env", "timeout": "timeout_s", "retries": "retries", "tree_samples": "tree_samples",
    "batch_size": "batch_size", "wm_bar": "wm_bar",
}  # fmt: skip


def add_planner_flags(p: argparse.ArgumentParser) -> None:
    """The learned and bring-your-own planners' flags."""
    d = PlannerOptions()
    p.add_argument("--checkpoint", default=None, help="the planner's checkpoint folder (learned planners)")
    p.add_argument("--max-iters", type=int, default=None, help=f"inner-iteration cap of iterative planners (default {d.max_iters})")
    p.add_argument("--history", type=int, default=None, help=f"feedback sentences kept in the prompt, the last K (default {d.history})")
    p.add_argument("--restarts", type=int, default=None,
                   help="language-model planners: solve again from a sampled draft when a plan repeats one already tried, "
                        "up to N times per call (default 0: the paper's protocol, a repeat ends the episode)")  # fmt: skip
    p.add_argument("--restart-from", choices=[m.value for m in RestartFrom], default=None,
                   help="where a restart's first draft is sampled from: null, a new plan, or last, the repeated solution "
                        f"(planners that refine their last plan; default {d.restart_from.value})")  # fmt: skip
    p.add_argument("--prune-failed", action="store_true", default=None,
                   help="language-model planners: never write a plan that begins as a failed plan did, through its failing "
                        "step (needs --replan-from reset, where that prefix fails again)")  # fmt: skip
    p.add_argument("--resolve-first-draft", choices=[m.value for m in FirstDraft], default=None,
                   help="equilibrium: the first step of a re-solve from the last equilibrium, sampled top-k 10 (the paper's) "
                        f"or greedy (default {d.resolve_first_draft.value})")  # fmt: skip
    g = p.add_argument_group("bring your own planner")
    g.add_argument("--plans", default=None, help="score a file of plans (`embodied prompts export` answered elsewhere), one-shot")
    g.add_argument("--model", default=None, help="the learned planners: any local Hugging Face causal LM folder")
    g.add_argument("--lora", default=None, help="a LoRA adapter folder loaded over --model")
    g.add_argument("--model-device", choices=DEVICES, default=None, help=f"where --model runs (default {d.device})")
    g.add_argument("--dtype", choices=DTYPES, default=None, help=f"--model's weights at inference (default {d.dtype})")
    g.add_argument("--few-shot", type=int, default=None, help="expert examples of the train split before the task (default 0)")
    g.add_argument("--base-url", default=None, help="openai-compatible: the server, e.g. http://127.0.0.1:8000/v1")
    g.add_argument("--api-model", default=None, help="openai-compatible: the served model's name")
    g.add_argument("--api-key-env", default=None, help=f"openai-compatible: the variable holding the key (default {d.api_key_env})")
    g.add_argument("--timeout", type=float, default=None, help=f"openai-compatible: seconds per request (default {d.timeout_s:g})")
    g.add_argument("--retries", type=int, default=None, help=f"openai-compatible: further tries of a failed request (default {d.retries})")
    g.add_argument("--tree-samples", type=int, default=None, help=f"tree-planner: plans sampled into its tree (default {d.tree_samples})")
    g.add_argument("--batch-size", type=int, default=None, help=f"tree-planner: plans sampled at once, for a GPU (default {d.batch_size})")


def planner_options(args: argparse.Namespace) -> PlannerOptions:
    """The options the flags give; flags this parser does not have keep their defaults."""
    given = {field: getattr(args, dest) for dest, field in FIELDS.items() if getattr(args, dest, None) is not None}
    return replace(PlannerOptions(), **given)
