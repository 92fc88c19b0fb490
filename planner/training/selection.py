"""The record of why a checkpoint was chosen: the validation runs it won, written into its manifest.

A checkpoint is committed after its evaluation beat the one it replaces on data kept for choosing
(the `validation` split: training templates and curriculum tasks in houses 1200-1209, never a
held-out house or template). `record_choice` reads the two `embodied evaluate --json` summaries
(and their run manifests), refuses any run on another split, and writes what was compared into the
checkpoint's `manifest.json` as `chosen_on`, so that a reader of the checkpoint can rerun the
comparison without trusting a note elsewhere.
"""

from __future__ import annotations

import json
from pathlib import Path

from embodied.errors import UsageError
from embodied.manifest import manifest_beside

CHOICE_SPLIT = "validation"  # the only split a checkpoint may be chosen on
COMPARED = ("sr", "gcr", "exec", "repairs", "wm_false_pass_rate", "mean_inner_iterations")  # what the record keeps of each run


def run_summary(path: Path) -> dict:
    """The comparable figures of one `embodied evaluate --json` summary, with the command that made it."""
    if not path.is_file():
        raise UsageError(f"{path} is not an evaluation summary; write one with `embodied evaluate ... --json {path}`")
    summary = json.loads(path.read_text())
    if summary.get("split") != CHOICE_SPLIT:
        raise UsageError(f"{path} evaluates split {summary.get('split')!r}; a checkpoint is chosen on {CHOICE_SPLIT!r} only")
    manifest = manifest_beside(path)
    command = json.loads(manifest.read_text()).get("argv") if manifest.is_file() else None
    return {"run": str(path), "command": command, "episodes": summary["episodes"], "planner": summary.get("planner"),
            "world_model": summary.get("world_model"), **{k: summary.get(k) for k in COMPARED}}  # fmt: skip


def record_choice(checkpoint: Path, chosen: Path, against: Path, metric: str = "sr") -> dict:
    """Write `chosen_on` into `checkpoint`'s manifest: the run of it (`chosen`) and the run it beat
    (`against`), both on the validation split and over the same number of episodes; refused (the
    manifest untouched) when `chosen` does not score higher on `metric`."""
    manifest_path = checkpoint / "manifest.json"
    if not manifest_path.is_file():
        raise UsageError(f"{checkpoint} is not a checkpoint folder (no manifest.json)")
    if metric not in COMPARED:
        raise UsageError(f"unknown metric {metric!r}; valid: {', '.join(COMPARED)}")
    won, lost = run_summary(chosen), run_summary(against)
    if won["episodes"] != lost["episodes"]:
        raise UsageError(f"{chosen} has {won['episodes']} episodes and {against} {lost['episodes']}; compare runs over the same tasks")
    if (won[metric] or 0.0) <= (lost[metric] or 0.0):
        raise UsageError(f"{chosen} does not beat {against} on {metric} ({won[metric]} against {lost[metric]}); nothing recorded")
    choice = {"split": CHOICE_SPLIT, "metric": metric, "chosen": won, "against": lost}
    manifest = json.loads(manifest_path.read_text())
    manifest_path.write_text(json.dumps({**manifest, "chosen_on": choice}, indent=2) + "\n")
    return choice
