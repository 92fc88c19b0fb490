"""`embodied bench feedback`: does a planner checkpoint use the executor's feedback?

On the training data's validation houses (training templates, houses neither trained on nor held
out), each task is solved to its fixed point from `Null` (`planner.training.equilibria.solve`, greedy), run
in the symbolic executor, and a failure re-solved from its equilibrium with the executor's sentence,
up to `corrections` times, as the paper's outer loop does (env feedback, `--replan-from reset`). A
failure whose next equilibrium repeats the last one ends there. Figures: SR after the first solve,
SR within the corrections, and how many failures ended on a repeat (the feedback changed nothing).
Batched and symbolic, so it takes minutes where `embodied evaluate` takes longer; it reads
validation houses only, so a checkpoint can be chosen on it without touching a held-out split.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np

from embodied.bench.results import write_bench
from embodied.paths import ASSETS_DIR
from embodied.tasks.dataset import VALIDATION_SCENES


@dataclass(frozen=True)
class FeedbackBenchConfig:
    checkpoint: str = str(ASSETS_DIR / "checkpoints" / "planner-equilibrium")
    validation_scenes: tuple[int, ...] = VALIDATION_SCENES  # the validation houses (128 tasks)
    corrections: int = 3  # re-solves with feedback after the first
    max_iters: int = 10  # inner-loop cap per solve (the paper's while training)
    history: int = 3
    tasks: int | None = None  # the first N validation tasks (None: all)


@dataclass
class TaskLoop:
    """One task's outer loop: the attempt that reached the goal (None: none did) and how it ended."""

    task_id: str
    solved_at: int | None  # 0: the first solve; k: after k corrections
    repeated: bool  # ended because an equilibrium repeated the last one after feedback


def outer_loops(model, tok, examples: list, cfg: FeedbackBenchConfig, scheme) -> list[TaskLoop]:
    """Every example's outer loop, all tasks solved together at each depth."""
    from planner.training.equilibria import continued, solve

    loops = [TaskLoop(e.task_id, None, False) for e in examples]
    current, last = list(examples), [None] * len(examples)
    frontier = list(range(len(examples)))
    for depth in range(cfg.corrections + 1):
        solutions = solve(model, tok, [current[i] for i in frontier], cfg.max_iters, cfg.history, progress=False, scheme=scheme)
        nxt = []
        for i, s in zip(frontier, solutions, strict=True):
            feedback = s.example.outcome(s.equilibrium).sentence
            if feedback is None:
                loops[i].solved_at = depth
            elif s.equilibrium == last[i]:
                loops[i].repeated = True
            else:
                last[i], current[i] = s.equilibrium, continued(s, feedback)
                nxt.append(i)
        frontier = nxt
    return loops


def score(loops: list[TaskLoop], corrections: int) -> dict:
    failed_first = [x for x in loops if x.solved_at != 0]
    return {
        "tasks": len(loops),
        "sr_first_solve": float(np.mean([x.solved_at == 0 for x in loops])),
        "sr_within_corrections": float(np.mean([x.solved_at is not None for x in loops])),
        "corrections": corrections,
        "failures_after_first_solve": len(failed_first),
        "ended_on_a_repeat": sum(x.repeated for x in loops),
        "solved_by_feedback": sum(x.solved_at not in (None, 0) for x in loops),
    }


def run(cfg: FeedbackBenchConfig) -> dict:
    from planner.lm.id_schemes import scheme_of
    from planner.lm.model import load_checkpoint, set_threads
    from planner.training.procedural_tasks import TrainingData

    set_threads(1)
    model, tok, manifest = load_checkpoint(Path(cfg.checkpoint))
    examples = TrainingData(validation_scenes=cfg.validation_scenes).examples("validation")[: cfg.tasks]
    t0 = time.perf_counter()
    loops = outer_loops(model, tok, examples, cfg, scheme_of(manifest))
    return {"checkpoint": cfg.checkpoint, **score(loops, cfg.corrections), "wall_s": time.perf_counter() - t0,
            "per_task": [asdict(x) for x in loops]}  # fmt: skip


def main(quick: bool, out: Path, workers: int | None = None, checkpoint: str | None = None) -> dict:
    """The bench's entry point; runs in this process (`workers` unused). `checkpoint`: a planner's
    folder (default: the committed equilibrium planner)."""
    cfg = FeedbackBenchConfig(**({"checkpoint": str(checkpoint)} if checkpoint else {}))
    if quick:
        cfg = replace(cfg, tasks=16, corrections=1, max_iters=3)
    result = {"config": asdict(cfg), **run(cfg)}
    return write_bench(out, "feedback", cfg, None, result, indent=1)
