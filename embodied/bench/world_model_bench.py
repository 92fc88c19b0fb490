"""`embodied bench world-model`: how often the learned world model predicts the executor's feedback,
on tasks it was never trained on.

Symbolic: the held-out splits' expert plans and seeded corruptions of them (tasks taken in turn
from each template, `spread_over_templates`), labelled by the symbolic executor. Physical: the
first plan of every episode in physical evaluation logs (`physical_logs`, e.g. the oracle's on
novel_scene), labelled by what the skills did. For each: success/failure accuracy,
first-failing-step accuracy (over plans that fail at a step, both the step and the verdict right),
failure-kind accuracy, and exact sentence matches, by split and by template. For a step world
model, also what a lower bar on its `ok` would trade (`verdict_bar`), held out and on validation.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from tqdm import tqdm

from embodied.bench.results import write_bench
from embodied.bench.verdict_bar import bar_sweep, judged_plans, lowest, run_rows, validation_rows
from embodied.errors import UsageError
from embodied.execution.outcome import PlanEnd
from embodied.paths import ASSETS_DIR
from embodied.tasks.dataset import check_fresh
from embodied.tasks.spec import TaskSpec
from embodied.tasks.splits import split_tasks

HELD_OUT = ("novel_scene", "novel_task", "both_novel")
TARGETS = {"success_failure_accuracy": 0.90, "first_failing_step_accuracy": 0.80}  # the bar for a learned world model
LABELS = {"success_failure_accuracy": "success/failure", "first_failing_step_accuracy": "first failing step"}


@dataclass(frozen=True)
class WorldModelBenchConfig:
    checkpoint: str = str(ASSETS_DIR / "checkpoints" / "world-model")
    dataset: str | None = "runs/dataset"
    splits: tuple[str, ...] = HELD_OUT
    corruptions: int = 2  # per expert plan
    tasks_per_split: int | None = 40  # spread over each split's templates (`spread_over_templates`): 360 plans, about 6 min
    physical_logs: tuple[str, ...] = ("runs/eval/oracle_novel_scene.episodes.jsonl",)
    validation_tasks: int | None = 120  # validation houses' tasks for the verdict bars (`verdict_bar`), at even spacing
    seed: int = 0

    @classmethod
    def quick(cls) -> WorldModelBenchConfig:
        return cls(tasks_per_split=10, corruptions=1, validation_tasks=10)


def spread_over_templates(tasks: list[TaskSpec], count: int | None) -> list[TaskSpec]:
    """`count` of `tasks` taken in turn from each template (by name; within one, by id), so that a
    sample covers every template it can: a split's ids sort by template, and its first 40 can all
    be one template."""
    by_template: dict[str, list[TaskSpec]] = {}
    for task in sorted(tasks, key=lambda t: t.id):
        by_template.setdefault(task.template, []).append(task)
    queues = [by_template[name] for name in sorted(by_template)]
    rounds = max((len(q) for q in queues), default=0)
    spread = [q[i] for i in range(rounds) for q in queues if i < len(q)]
    return spread[:count] if count is not None else spread


def failing_line(sentence: str | None) -> str | None:
    """The step a failure sentence names (`[GRAB] <cup> (3)` of `[GRAB] <cup> (3) failed: ...`)."""
    if not sentence or " failed" not in sentence:
        return None
    return sentence.split(" failed", 1)[0].strip().lower()


def score(rows: list[dict]) -> dict:
    """Accuracies over rows of (true kind, true sentence, predicted kind, predicted sentence)."""
    if not rows:
        return {"plans": 0}
    ok = [(r["kind"] == PlanEnd.SUCCESS) == (r["pred_kind"] == PlanEnd.SUCCESS) for r in rows]
    steps = [r for r in rows if failing_line(r["sentence"])]
    step_ok = [failing_line(r["pred_sentence"]) == failing_line(r["sentence"]) for r in steps]
    failed = [r for r in rows if r["kind"] != PlanEnd.SUCCESS]
    return {
        "plans": len(rows), "success_failure_accuracy": float(np.mean(ok)),
        "first_failing_step_accuracy": float(np.mean(step_ok)) if steps else None, "step_failures": len(steps),
        "failure_kind_accuracy": float(np.mean([r["pred_kind"] == r["kind"] for r in failed])) if failed else None,
        "exact_sentence": float(np.mean([(r["pred_sentence"] or "").lower() == (r["sentence"] or "").lower() for r in rows])),
    }  # fmt: skip


def symbolic_rows(model, cfg: WorldModelBenchConfig) -> list[dict]:
    from planner.training.examples import example_of

    rng, rows = np.random.default_rng(cfg.seed), []
    for split in cfg.splits:
        tasks = spread_over_templates(split_tasks(split, cfg.dataset), cfg.tasks_per_split)
        check_fresh(tasks)  # a dataset the generator has moved on from: one line, not a traceback mid-run
        for task in tqdm(tasks, desc=f"world model on {split}", unit="task"):
            e = example_of(task)
            for plan in judged_plans(e, cfg.corruptions, rng):
                truth = e.outcome(plan)
                kind, sentence = truth.kind, truth.sentence
                pred_kind, pred, p_ok = model.outcome_with_ok(e.title, e.description, e.graph, list(plan))
                rows.append({"split": split, "template": task.template, "task_id": task.id, "kind": kind, "sentence": sentence,
                             "pred_kind": pred_kind, "pred_sentence": pred})  # fmt: skip
                if model.role.judges_steps:
                    rows[-1]["min_p_ok"] = lowest(p_ok)
    return rows


def physical_rows(model, cfg: WorldModelBenchConfig) -> list[dict]:
    """The first plan of each logged physical episode, judged from the task's start."""
    from embodied.tasks.dataset import SPLITS
    from planner.training.examples import example_of

    tasks = {t.id: t for split in SPLITS for t in split_tasks(split, cfg.dataset)}
    rows = []
    for path in cfg.physical_logs:
        if not Path(path).is_file():
            continue
        for line in Path(path).read_text().splitlines():
            r = json.loads(line)
            if "error" in r or r["task_id"] not in tasks or r.get("mode") != "physical":
                continue
            first, e = r["rounds"][0], example_of(tasks[r["task_id"]])
            kind = first["failure_kind"] or (PlanEnd.GOAL_UNMET if first["goal_unmet"] else PlanEnd.SUCCESS)
            sentence = first["failure"] or (None if kind == PlanEnd.SUCCESS else "goal unmet")
            pred_kind, pred = model.outcome(e.title, e.description, e.graph, first["plan"])
            rows.append({"split": r["split"], "task_id": r["task_id"], "kind": kind, "sentence": sentence, "pred_kind": pred_kind,
                         "pred_sentence": pred})  # fmt: skip
    return rows


def plot(result: dict, path: Path) -> None:
    """Bars per template of success/failure and first-failing-step accuracy (dashed: the targets);
    templates of novel_scene are the ones the world model was trained on."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    per = result["symbolic_by_template"]
    seen = {r["template"] for r in result.get("rows", []) if r.get("split") == "novel_scene" and "template" in r}
    names = sorted(per, key=lambda t: (t not in seen, t))
    fig, ax = plt.subplots(figsize=(12, 4.5))
    width, x = 0.4, np.arange(len(names))
    for k, ((metric, target), color) in enumerate(zip(TARGETS.items(), ("tab:blue", "tab:orange"), strict=True)):
        values = [per[t][metric] if per[t][metric] is not None else np.nan for t in names]
        ax.bar(x + (k - 0.5) * width, values, width, label=LABELS[metric], color=color)
        ax.axhline(target, color=color, lw=0.8, ls="--")
    ax.set_xticks(x, [f"{t}{'' if t in seen else ' *'}" for t in names], rotation=60, ha="right", fontsize=8)
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("accuracy")
    sym = result["symbolic"]
    ax.set_title(f"World model on held-out symbolic plans (* unseen template): success/failure {sym['success_failure_accuracy']:.3f}, "
                 f"first failing step {sym['first_failing_step_accuracy']:.3f}", fontsize=10)  # fmt: skip
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(quick: bool, out: Path, workers: int | None = None, checkpoint: str | None = None, run: str | None = None) -> dict:
    """The bench's entry point; runs in this process (`workers` unused). `checkpoint`: a world
    model's folder (default: the committed one); `run`: an evaluation whose world model's plans are
    judged too (`run_rows`: a planner's own plans)."""
    from planner.lm.model import set_threads
    from planner.lm.world_model import LearnedWorldModel

    cfg = WorldModelBenchConfig.quick() if quick else WorldModelBenchConfig()
    if checkpoint is not None:
        cfg = replace(cfg, checkpoint=str(checkpoint))
    set_threads()  # one per core, or $EMBODIED_TORCH_THREADS
    model = LearnedWorldModel(Path(cfg.checkpoint))
    if run is not None and not model.role.judges_steps:
        raise UsageError(f"--run judges p(ok) at each step; {cfg.checkpoint} is a {model.role.value}, which writes none")
    judged = run_rows(model, Path(run)) if run is not None else None  # the planner's own plans; a bad --run fails first
    sym, phys = symbolic_rows(model, cfg), physical_rows(model, cfg)
    result = {"checkpoint": cfg.checkpoint, "checkpoint_hash": model.checkpoint_hash, "role": model.role.value,
              "symbolic": score(sym), "physical": score(phys),
              "symbolic_by_split": {s: score([r for r in sym if r["split"] == s]) for s in cfg.splits},
              "symbolic_by_template": {t: score([r for r in sym if r["template"] == t]) for t in sorted({r["template"] for r in sym})},
              }  # fmt: skip
    if model.role.judges_steps:
        validation = validation_rows(model, cfg.validation_tasks, cfg.corruptions, cfg.seed)
        result["verdict_bars"] = {"held_out": bar_sweep(sym), "validation": bar_sweep(validation)}
        if judged is not None:
            result["verdict_bars"]["run"] = {"run": run, **bar_sweep(judged)}
    write_bench(out, "world-model", cfg, cfg.seed, result | {"rows": sym + phys, "run_rows": judged}, indent=1)
    plot(result | {"rows": sym + phys}, Path(out).with_suffix(".png"))
    return result
