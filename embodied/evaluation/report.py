"""Markdown reports with plots for evaluation summaries.

`write_report(folder)` reads every evaluation summary JSON in `folder` (files with `sr`, `gcr`,
`exec` and `planner` keys) and writes `folder/report.md` with a table of rates (SR, GCR, strict
and lax Exec), a table of what the planner cost, and four plots: success by split, failure
kinds, per-verb skill outcomes, and SR against the corrections used (for summaries that have it).
"""

from __future__ import annotations

import json
from collections import defaultdict
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

from embodied.episodes.config import Feedback, ReplanFrom  # noqa: E402
from embodied.evaluation.episode_report import episode_section  # noqa: E402


def load_summaries(folder: Path) -> list[dict]:
    out = []
    for path in sorted(Path(folder).glob("*.json")):
        try:
            d = json.loads(path.read_text())
        except (json.JSONDecodeError, UnicodeDecodeError):
            continue
        if isinstance(d, dict) and {"sr", "gcr", "exec", "planner", "split", "episodes"} <= d.keys():
            d["_file"] = path.name
            out.append(d)
    return out


def _label(s: dict) -> str:
    fb = "" if s.get("feedback", Feedback.NONE) == Feedback.NONE else f", {s['feedback']} K={s.get('max_corrections', 0)}"
    if s.get("replan_from", ReplanFrom.CURRENT) != ReplanFrom.CURRENT:
        fb += f", from {s['replan_from']}"
    return f"{s['planner']} ({s.get('mode', '?')}{fb})"


def _num(value, digits: int = 1) -> str:
    return "" if value is None else f"{value:.{digits}f}"


def plot_sr_by_corrections(summaries: list[dict], path: Path) -> bool:
    """SR against corrections used (`sr_at_corrections`), one line per summary; False: nothing to plot."""
    curves = [(f"{_label(s)} on {s['split']}", s["sr_at_corrections"]) for s in summaries if len(s.get("sr_at_corrections", {})) > 1]
    if not curves:
        return False
    fig, ax = plt.subplots(figsize=(6, 3.6))
    for label, curve in curves:
        ks = sorted(curve, key=int)
        ax.plot([int(k) for k in ks], [curve[k] for k in ks], marker="o", label=label)
    ax.set_xlabel("corrections used (at most)")
    ax.set_ylabel("SR")
    ax.set_ylim(0, 1.05)
    ax.set_title("SR against corrections used")
    ax.legend(fontsize=7)
    _save(fig, path)
    return True


def cost_table(summaries: list[dict]) -> list[str]:
    """What each run cost per episode: planner calls and seconds, inner iterations, model work, actions."""
    head = ("run", "split", "Exec (lax)", "planner calls", "planner s", "inner iterations / call", "forward passes", "tokens",
            "wm calls", "env interactions", "corrections", "repairs", "ended because")  # fmt: skip
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for s in sorted(summaries, key=lambda s: (_label(s), s["split"])):
        ended = ", ".join(f"{k} {v}" for k, v in s.get("ended_because", {}).items())
        lines.append(f"| {_label(s)} | {s['split']} | {_num(s.get('exec_lax'), 3)} | {_num(s.get('planner_calls_per_episode'))} | "
                     f"{_num(s.get('planner_s_per_episode'), 3)} | {_num(s.get('mean_inner_iterations'))} | "
                     f"{_num(s.get('forward_passes_per_episode'))} | {_num(s.get('generated_tokens_per_episode'))} | "
                     f"{_num(s.get('wm_calls_per_episode'))} | {_num(s.get('env_interactions_per_episode'))} | "
                     f"{_num(s.get('corrections_per_episode'), 2)} | {_num(s.get('repairs'), 2)} | {ended} |")  # fmt: skip
    return lines


def plot_success(summaries: list[dict], path: Path) -> None:
    splits = sorted({s["split"] for s in summaries})
    labels = sorted({_label(s) for s in summaries})
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.6), sharey=True)
    width = 0.8 / max(1, len(labels))
    for ax, metric in zip(axes, ("sr", "gcr", "exec"), strict=True):
        for i, lab in enumerate(labels):
            vals = [next((s[metric] for s in summaries if s["split"] == sp and _label(s) == lab), np.nan) for sp in splits]
            ax.bar(np.arange(len(splits)) + i * width, vals, width, label=lab)
        ax.set_xticks(np.arange(len(splits)) + 0.4 - width / 2, splits, rotation=20)
        ax.set_title(metric.upper())
        ax.set_ylim(0, 1.05)
    axes[0].legend(fontsize=7, loc="lower left")
    _save(fig, path)


def plot_failures(summaries: list[dict], path: Path) -> None:
    _save(failures_figure(summaries), path)


def failures_figure(summaries: list[dict]) -> plt.Figure:
    """Failed steps by kind over all rounds; with none, a figure that says so."""
    kinds: dict[str, int] = defaultdict(int)
    for s in summaries:
        for k, v in s.get("failure_kinds", {}).items():
            kinds[k] += v
    fig, ax = plt.subplots(figsize=(6, 3.2))
    items = sorted(kinds.items(), key=lambda kv: -kv[1])
    if items:
        ax.barh([k for k, _ in items][::-1], [v for _, v in items][::-1], color="#c0504d")
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))  # counts of steps
    else:  # an empty bar chart would draw an axis of -0.04..0.04 around nothing
        ax.text(0.5, 0.5, "no step failed", ha="center", va="center", fontsize=12, transform=ax.transAxes)
        ax.set_axis_off()
    ax.set_xlabel("failed steps (all rounds)")
    ax.set_title("Failure kinds")
    return fig


def plot_skills(summaries: list[dict], path: Path) -> None:
    _save(skills_figure(summaries), path)


def skills_figure(summaries: list[dict]) -> plt.Figure:
    """Each verb's executed steps, stacked by outcome (success first)."""
    outcomes: dict[str, dict[str, int]] = defaultdict(lambda: defaultdict(int))
    for s in summaries:
        for verb, c in s.get("skill_outcomes", {}).items():
            for k, v in c.items():
                outcomes[verb][k] += v
    verbs = sorted(outcomes)
    kinds = sorted({k for c in outcomes.values() for k in c}, key=lambda k: (k != "success", k))
    fig, ax = plt.subplots(figsize=(7, 0.35 * max(4, len(verbs)) + 1))
    left = np.zeros(len(verbs))
    for k in kinds:
        vals = np.array([outcomes[v].get(k, 0) for v in verbs], float)
        ax.barh(verbs, vals, left=left, label=k, color="#4f81bd" if k == "success" else None)
        left += vals
    ax.set_xlabel("steps")
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))  # counts of steps: no fractional ticks
    ax.set_title("Skill outcomes per verb")
    if kinds:  # a planner that wrote nothing has no outcomes to label
        ax.legend(fontsize=7)
    return fig


def _save(fig: plt.Figure, path: Path) -> None:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_report(folder: Path) -> Path:
    folder = Path(folder)
    summaries = load_summaries(folder)
    plot_success(summaries, folder / "success_by_split.png")
    plot_failures(summaries, folder / "failure_kinds.png")
    plot_skills(summaries, folder / "skill_outcomes.png")
    lines = ["# Evaluation report", "", "| planner | split | mode | feedback | episodes | SR | GCR | Exec | Exec (lax) | wall s / episode "
             "| agreement |", "|---|---|---|---|---|---|---|---|---|---|---|"]  # fmt: skip
    for s in sorted(summaries, key=lambda s: (s["planner"], s["split"], s.get("mode", ""))):
        agree = s.get("symbolic_physical_agreement")
        fb = f"{s.get('feedback', Feedback.NONE)} K={s.get('max_corrections', 0)}" + (
            f" {s['replan_from']}" if s.get("replan_from") else ""
        )
        lines.append(f"| {s['planner']} | {s['split']} | {s.get('mode', '')} | {fb} | "
                     f"{s['episodes']} | {s['sr']:.3f} | {s['gcr']:.3f} | {s['exec']:.3f} | {_num(s.get('exec_lax'), 3)} | "
                     f"{s.get('wall_s_per_episode', 0):.1f} | {'n/a' if agree is None else f'{agree:.3f}'} |")  # fmt: skip
    lines += ["", "`agreement`: fraction of episodes whose expert plan had the same outcome (executable, goal reached) "
              "in physics and in the symbolic executor; measured on the oracle's physical episodes only (n/a otherwise). "
              "`Exec (lax)` (the paper's) also counts a last plan that stopped "
              "at a failed precondition.", "", "## Cost per episode", "", *cost_table(summaries), "",
              "`inner iterations / call`: drafts per planner call, over calls that have a trace (learned planners); "
              "`wm calls`: world-model predictions; `env interactions`: actions executed, over all rounds.", "",
              "![success by split](success_by_split.png)", "", "![failure kinds](failure_kinds.png)", "",
              "![skill outcomes](skill_outcomes.png)", ""]  # fmt: skip
    if plot_sr_by_corrections(summaries, folder / "sr_by_corrections.png"):
        lines += ["![SR against corrections used](sr_by_corrections.png)", ""]
    for s in summaries:
        lines += [f"## {_label(s)} on {s['split']}", "", "| template | episodes | SR | GCR | Exec | Exec (lax) |", "|" + "---|" * 6]
        for name, t in s.get("by_template", {}).items():
            lines.append(f"| {name} | {t['episodes']} | {t['sr']:.2f} | {t['gcr']:.2f} | {t['exec']:.2f} | {_num(t.get('exec_lax'), 2)} |")
        lines.append("")
    if (folder / "episode.json").is_file():  # a demo's one episode: its rounds in full
        lines += episode_section(json.loads((folder / "episode.json").read_text()), folder)
    path = folder / "report.md"
    path.write_text("\n".join(lines))
    return path
