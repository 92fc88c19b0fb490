"""`embodied bench planners`: the paper's tables for the learned planners, in one command.

Every cell is one symbolic `embodied evaluate` run of a learned planner with its committed
checkpoint (`PlannerOptions()`), written to `<out stem>/` (episode logs, summaries, the harness's
report), so an interrupted bench resumes where it stopped and any cell can be re-read alone:

- (a) no correction and (b) up to `corrections` corrections with env+wm feedback, for
  supervised, self-refine and equilibrium on each held-out split, `--replan-from reset` (the
  paper's protocol);
- (c) the feedback ablation none / env / wm / env+wm for the equilibrium planner on novel_scene;
- current against reset re-planning for the equilibrium planner with env feedback on novel_scene;
- Tree-Planner (`planner.lm.tree_planner`, over the supervised checkpoint) with N = 25 and 50
  sampled plans, in (a) and (b) on novel_scene and both_novel, and below the tables the tokens
  each planner generated against equilibrium's at their SR.

Symbolic only: physical cells cost minutes per episode on this machine and are run with
`embodied evaluate` (BENCHMARKS.md gives those commands). `out` gets the cells' figures in JSON, a
markdown table beside it (`.md`) and SR against the corrections used (`.png`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

from embodied.bench.results import write_bench
from embodied.episodes.config import EpisodeConfig, Feedback, ReplanFrom
from embodied.evaluation.evaluate import EvalConfig, evaluate
from embodied.paths import ASSETS_DIR
from planner.base import PlannerOptions

TREE_PLANNER_ROWS = {"tree-planner-25": 25, "tree-planner-50": 50}  # row name -> plans sampled into the tree (N)
TREE_PLANNER_SPLITS = ("novel_scene", "both_novel")  # N samples a task cost seconds each: the splits the comparison needs
LEARNED = ("supervised", "self-refine", "equilibrium", *TREE_PLANNER_ROWS)
HELD_OUT = ("novel_scene", "novel_task", "both_novel")
ABLATION_SPLIT = "novel_scene"  # the split whose templates the planners were trained on: where feedback has something to repair
FIGURES = ("sr", "gcr", "exec", "exec_lax", "mean_inner_iterations", "forward_passes_per_episode", "generated_tokens_per_episode",
           "prompt_tokens_per_episode", "env_interactions_per_episode", "wm_calls_per_episode", "planner_s_per_episode",
           "corrections_per_episode")  # fmt: skip


@dataclass(frozen=True)
class Cell:
    """One evaluation of the grid: a planner on a split with one feedback setting."""

    table: str  # "a", "b", "ablation" or "replanning"
    planner: str
    split: str
    feedback: Feedback
    corrections: int
    replan_from: ReplanFrom = ReplanFrom.RESET

    @property
    def name(self) -> str:
        """The cell's file stem, unique in the grid."""
        feedback = self.feedback.value.replace("+", "_")
        return f"{self.planner}_{self.split}_{feedback}_k{self.corrections}_{self.replan_from.value}"


@dataclass(frozen=True)
class PlannersBenchConfig:
    dataset: str = "runs/dataset"  # from `embodied dataset build`
    world_model: str = str(ASSETS_DIR / "checkpoints" / "world-model")
    planners: tuple[str, ...] = LEARNED
    splits: tuple[str, ...] = HELD_OUT
    corrections: int = 10  # the paper's budget of environment corrections
    episodes: int | None = 80  # tasks per split, a seeded draw (novel_scene has 80; None: every task of each split)
    seed: int = 0
    workers: int = 2  # episode processes; each decodes with one torch thread
    cells: tuple[Cell, ...] = ()  # empty: `grid(self)`

    @classmethod
    def quick(cls) -> PlannersBenchConfig:
        return cls(splits=("novel_scene",), episodes=2, corrections=2)


def grid(cfg: PlannersBenchConfig) -> tuple[Cell, ...]:
    """The cells of the tables in the order they run: (a) on every split, (b), then the ablations."""
    k = cfg.corrections
    runs = [(p, s) for s in cfg.splits for p in cfg.planners if p not in TREE_PLANNER_ROWS or s in TREE_PLANNER_SPLITS]
    cells = [Cell("a", p, s, Feedback.NONE, 0) for p, s in runs]
    cells += [Cell("b", p, s, Feedback.ENV_WM, k) for p, s in runs]
    if "equilibrium" in cfg.planners and ABLATION_SPLIT in cfg.splits:
        cells += [Cell("ablation", "equilibrium", ABLATION_SPLIT, f, k) for f in (Feedback.ENV, Feedback.WM)]
        cells += [Cell("replanning", "equilibrium", ABLATION_SPLIT, Feedback.ENV, k, ReplanFrom.CURRENT)]
    assert len({c.name for c in cells}) == len(cells), "two cells share a file"
    return tuple(cells)


def eval_config(cell: Cell, cfg: PlannersBenchConfig) -> EvalConfig:
    episode = EpisodeConfig(symbolic=True, feedback=cell.feedback, max_corrections=cell.corrections, replan_from=cell.replan_from)
    planner, options = cell.planner, PlannerOptions()
    if cell.planner in TREE_PLANNER_ROWS:
        planner, options = "tree-planner", PlannerOptions(tree_samples=TREE_PLANNER_ROWS[cell.planner])
    return EvalConfig(planner=planner, split=cell.split, episodes=cfg.episodes, dataset=cfg.dataset, episode=episode,
                      workers=cfg.workers, seed=cfg.seed, planner_options=options,
                      world_model=cfg.world_model if cell.feedback.uses_world_model else None)  # fmt: skip


def cell_row(cell: Cell, summary: dict) -> dict:
    return {"cell": cell.name, "table": cell.table, "planner": cell.planner, "split": cell.split, "feedback": cell.feedback.value,
            "corrections": cell.corrections, "replan_from": cell.replan_from.value, "episodes": summary["episodes"],
            **{k: summary.get(k) for k in FIGURES}, "sr_at_corrections": summary.get("sr_at_corrections", {}),
            "ended_because": summary.get("ended_because", {})}  # fmt: skip


def _f(value, digits: int = 3) -> str:
    return "" if value is None else f"{value:.{digits}f}"


def markdown(rows: list[dict]) -> str:
    """The tables as markdown: SR / GCR / Exec per split for (a) and (b), then the ablation and re-planning cells."""
    lines = []
    for table, title in (("a", "(a) no correction"), ("b", "(b) env+wm feedback")):
        part = [r for r in rows if r["table"] == table]
        splits = list(dict.fromkeys(r["split"] for r in part))
        if not part:
            continue
        lines += [f"**{title}**, SR / GCR / Exec, symbolic, `--replan-from reset`", "",
                  "| planner | " + " | ".join(splits) + " |", "| --- |" + " --- |" * len(splits)]  # fmt: skip
        for planner in dict.fromkeys(r["planner"] for r in part):
            by_split = {r["split"]: r for r in part if r["planner"] == planner}
            cells = [" / ".join(_f(by_split[s][k]) for k in ("sr", "gcr", "exec")) if s in by_split else "" for s in splits]
            lines.append(f"| {planner} | " + " | ".join(cells) + " |")
        lines.append("")
    ablation = [r for r in rows if r["planner"] == "equilibrium" and r["split"] == ABLATION_SPLIT]
    if any(r["table"] in ("ablation", "replanning") for r in ablation):
        lines += [f"**(c) feedback and re-planning**, equilibrium on {ABLATION_SPLIT}", "",
                  "| feedback | K | re-plan from | SR / GCR / Exec | SR after k corrections |",
                  "| --- | --- | --- | --- | --- |"]  # fmt: skip
        for r in ablation:
            curve = " / ".join(_f(r["sr_at_corrections"][k]) for k in sorted(r["sr_at_corrections"], key=int))
            lines.append(f"| {r['feedback']} | {r['corrections']} | {r['replan_from']} | {_f(r['sr'])} / {_f(r['gcr'])} / {_f(r['exec'])} "
                         f"| {curve} |")  # fmt: skip
        lines.append("")
    lines += token_ratios(rows)
    lines.append("Every cell's costs and per-template rates: `report.md` in the cells' folder (`embodied.evaluation.report`).")
    return "\n".join(lines) + "\n"


def token_ratios(rows: list[dict]) -> list[str]:
    """Per table and split, each planner's generated tokens per episode against equilibrium's, beside both SRs."""
    lines = []
    for table in ("a", "b"):
        for split in dict.fromkeys(r["split"] for r in rows if r["table"] == table):
            cell = {r["planner"]: r for r in rows if r["table"] == table and r["split"] == split}
            eq = cell.get("equilibrium")
            if eq is None or not eq["generated_tokens_per_episode"] or len(cell) < 2:
                continue
            lines += [f"**Tokens generated against equilibrium**, table ({table}), {split}", "",
                      "| planner | SR | tokens / episode | x equilibrium's |", "| --- | --- | --- | --- |"]  # fmt: skip
            for name, r in cell.items():
                ratio = r["generated_tokens_per_episode"] / eq["generated_tokens_per_episode"]
                lines.append(f"| {name} | {_f(r['sr'])} | {r['generated_tokens_per_episode']:.0f} | {ratio:.2f} |")
            lines.append("")
    return lines


def run(cfg: PlannersBenchConfig, out: Path, progress: bool = True) -> list[dict]:
    """Run (or resume) every cell into `out`'s sibling folder `<stem>/`; the rows, in grid order."""
    folder = out.with_suffix("")
    folder.mkdir(parents=True, exist_ok=True)
    rows = []
    for cell in cfg.cells or grid(cfg):
        summary = evaluate(eval_config(cell, cfg), folder / f"{cell.name}.json", progress=progress)
        rows.append(cell_row(cell, summary))
    return rows


def plot_corrections(rows: list[dict], path: Path) -> bool:
    """SR against corrections used, one panel per split and one line per planner; False: no rows."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    splits = list(dict.fromkeys(r["split"] for r in rows))
    if not splits:
        return False
    fig, axes = plt.subplots(1, len(splits), figsize=(3.4 * len(splits), 3.2), sharey=True, squeeze=False)
    for ax, split in zip(axes[0], splits, strict=True):
        for r in (r for r in rows if r["split"] == split):
            ks = sorted(r["sr_at_corrections"], key=int)
            ax.plot([int(k) for k in ks], [r["sr_at_corrections"][k] for k in ks], marker="o", markersize=3, label=r["planner"])
        ax.set_title(split)
        ax.set_xlabel("corrections used (at most)")
        ax.set_ylim(0, 1.02)
    axes[0][0].set_ylabel("SR")
    axes[0][0].legend(loc="lower right", fontsize=8)
    fig.suptitle(f"SR against corrections, {rows[0]['feedback']} feedback, symbolic")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def write_results(cfg: PlannersBenchConfig, rows: list[dict], out: Path) -> dict:
    """`out` (JSON), the tables beside it (`.md`), SR against corrections for table (b) (`.png`) and the manifest."""
    result = {"config": {"dataset": cfg.dataset, "world_model": cfg.world_model, "episodes_per_split": cfg.episodes,
                         "corrections": cfg.corrections, "seed": cfg.seed}, "cells": rows}  # fmt: skip
    write_bench(out, "planners", cfg, cfg.seed, result, indent=1)
    out.with_suffix(".md").write_text(markdown(rows))
    plot_corrections([r for r in rows if r["table"] == "b"], out.with_suffix(".png"))
    return result


def main(quick: bool, out: Path, workers: int | None = None, episodes: int | None = None) -> dict:
    """The bench's entry point: `workers` episode processes (default 2), `episodes` tasks a split (default 80)."""
    cfg = PlannersBenchConfig.quick() if quick else PlannersBenchConfig()
    if workers is not None:
        cfg = replace(cfg, workers=workers)
    if episodes is not None:
        cfg = replace(cfg, episodes=episodes)
    out = Path(out)
    return write_results(cfg, run(cfg, out), out)
