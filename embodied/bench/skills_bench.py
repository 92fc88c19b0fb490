"""`embodied bench skills`: success rates over randomised feasible instances, failure kinds on
infeasible ones, simulation speed and the IK share, plus a captioned MP4 per skill.

Trials run in worker processes, one house per task; every trial starts from a reset house with
its joint edits and base pose applied (`skill_trials.prepare`; drawn by `trial_draws`). A feasible trial succeeds when the
skill reports success and its postcondition holds in physics; an infeasible trial is correct when
the reported `FailureKind` is the expected one.
"""

from __future__ import annotations

import json
import math
import time
from collections import defaultdict
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from scipy.stats import binomtest
from tqdm import tqdm

from embodied.bench.results import write_bench
from embodied.bench.skill_trials import FEASIBLE_BUCKETS, MOTION_CHECKS, Trial, check, load_scene, prepare
from embodied.bench.trial_draws import feasible_trials, infeasible_trials
from embodied.physics.world import World
from embodied.render.video import VideoRecorder
from skills.executor import SkillExecutor
from skills.postconditions import MotionLog

MAIN_SKILLS = ("navigate", "grab", "putback", "putin", "open", "close", "switchon", "switchoff")


@dataclass(frozen=True)
class SkillBenchConfig:
    # Many houses, a few trials each: a rate over 8 houses measured those houses' quirks.
    seeds: tuple[int, ...] = tuple(range(40))
    trials_per_skill: int = 120  # for each main skill, spread over the seeds (others get a quarter)
    workers: int = 2
    videos: bool = True

    @classmethod
    def quick(cls) -> SkillBenchConfig:
        return cls(seeds=(0, 1), trials_per_skill=2, workers=2, videos=False)

    @classmethod
    def fresh(cls, n: int, seed: int) -> SkillBenchConfig:
        """`n` houses from seeds no dataset uses (`embodied.tasks.fresh`), drawn with `seed`."""
        from embodied.tasks.fresh import fresh_seeds

        return cls(seeds=fresh_seeds(n, seed), trials_per_skill=3 * n)


def run_trial(world: World, trial: Trial, recorder: VideoRecorder | None = None) -> dict:
    """Run one trial in `world` (reset first); returns its JSON record."""
    prepare(world, trial)
    executor = SkillExecutor(world)
    if recorder is not None:
        executor.frame_hooks.append(recorder)
    results = []
    for action in trial.setup:
        r = executor.execute(action)
        results.append(r)
        if not r.success:
            return _record(trial, results, None, setup_failed=True)
    log = MotionLog(world, trial.check[1]) if trial.check and trial.check[0] in MOTION_CHECKS else None
    if log is not None:
        executor.frame_hooks.append(log)
    r = executor.execute(trial.action)
    results.append(r)
    if recorder is not None and not r.success:
        recorder.note = r.message
        recorder.add_frame(world.data, r.action.script(executor.ctx.class_names()), repeat=recorder.fps)
    ok = (r.success and check(world, trial, log)) if trial.expected == "NONE" else r.kind.value == trial.expected
    return _record(trial, results, ok)


def _record(trial: Trial, results, ok: bool | None, setup_failed: bool = False) -> dict:
    last = results[-1]
    return {
        "bucket": trial.bucket, "seed": trial.seed, "scene": trial.scene, "note": trial.note,
        "action": last.message.split(" failed:")[0].split(" succeeded")[0], "expected": trial.expected,
        "kind": last.kind.value, "phase": last.phase, "message": last.message, "success": last.success, "ok": ok,
        "setup_failed": setup_failed, "symbolic": last.symbolic,
        "sim_s": sum(r.sim_seconds for r in results), "wall_s": sum(r.wall_seconds for r in results),
        "ik_s": sum(r.ik_seconds for r in results), "action_wall_s": last.wall_seconds,
        "trial": trial_to_json(trial),
    }  # fmt: skip


def trial_to_json(t: Trial) -> dict:
    act = lambda a: {"verb": a.verb, "args": list(a.args)}  # noqa: E731
    return {"bucket": t.bucket, "seed": t.seed, "scene": t.scene, "action": act(t.action), "setup": [act(a) for a in t.setup],
            "base": list(t.base) if t.base else None, "joints": [list(j) for j in t.joints], "expected": t.expected,
            "check": list(t.check), "note": t.note}  # fmt: skip


def trial_from_json(d: dict) -> Trial:
    """Rebuild a trial from its record, to rerun a failure by hand."""
    from skills.actions import Action

    act = lambda a: Action(a["verb"], tuple(a["args"]))  # noqa: E731
    base = tuple(d["base"]) if d["base"] else None
    joints = tuple(tuple(j) for j in d["joints"])
    setup = tuple(act(a) for a in d["setup"])
    return Trial(d["bucket"], d["seed"], act(d["action"]), d["scene"], setup, base, joints, d["expected"], tuple(d["check"]), d["note"])


def _run_group(trials: list[Trial]) -> list[dict]:
    """Run trials that share a scene in one process (the house is built once)."""
    world = World.from_spec(load_scene(trials[0]))
    return [run_trial(world, t) for t in trials]


def _wilson_low(successes: int, trials: int) -> float:
    return float(binomtest(successes, trials).proportion_ci(0.95, method="wilson").low) if trials else 0.0


def make_trials(cfg: SkillBenchConfig) -> tuple[list[Trial], list[Trial]]:
    per_house = max(1, math.ceil(cfg.trials_per_skill / len(cfg.seeds)))
    feasible, infeasible = [], []
    for seed in cfg.seeds:
        rng = np.random.default_rng(1000 + seed)
        feasible += feasible_trials(seed, per_house, rng)
        infeasible += infeasible_trials(seed, rng)
    return feasible, infeasible


def run_skills_bench(cfg: SkillBenchConfig, out: Path) -> dict:
    feasible, infeasible = make_trials(cfg)
    groups: dict[tuple, list[Trial]] = defaultdict(list)
    for t in feasible + infeasible:
        groups[(t.scene, t.seed)].append(t)
    records: list[dict] = []
    log = out.with_suffix(".trials.jsonl")
    log.parent.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    with log.open("w") as f, tqdm(total=len(feasible) + len(infeasible), desc="bench skills", unit="trial") as bar:
        pool = ProcessPoolExecutor(cfg.workers) if cfg.workers > 1 else None
        try:
            runs = pool.map(_run_group, groups.values()) if pool else map(_run_group, groups.values())
            for group in runs:
                for rec in group:
                    records.append(rec)
                    f.write(json.dumps(rec) + "\n")
                bar.update(len(group))
        finally:
            if pool:
                pool.shutdown()
    elapsed = time.perf_counter() - t0
    result = summarize(records)
    result["bench_wall_s"] = elapsed
    result["seeds"] = list(cfg.seeds)
    if cfg.videos:
        result["videos"] = record_videos(feasible, out.parent / "skill_videos")
    return result


def summarize(records: list[dict]) -> dict:
    per_skill = {}
    feasible = [r for r in records if r["expected"] == "NONE" and not r["setup_failed"]]
    for bucket in FEASIBLE_BUCKETS:
        rs = [r for r in feasible if r["bucket"] == bucket]
        if not rs:
            continue
        wins = sum(bool(r["ok"]) for r in rs)
        per_skill[bucket] = {"trials": len(rs), "successes": wins, "success_rate": wins / len(rs), "wilson_low": _wilson_low(wins, len(rs)),
                             "scenes": len({r["seed"] for r in rs}), "failures": _kinds(r for r in rs if not r["ok"])}  # fmt: skip
    infeasible = [r for r in records if r["expected"] != "NONE" and not r["setup_failed"]]
    physical = [r for r in feasible if not r["symbolic"]]
    sim = sum(r["sim_s"] for r in physical)
    wall = sum(r["wall_s"] for r in physical)
    return {
        "per_skill": per_skill,
        "infeasible_trials": len(infeasible),
        "infeasible_correct_kind_rate": (sum(bool(r["ok"]) for r in infeasible) / len(infeasible)) if infeasible else 0.0,
        "infeasible_by_expected": {
            k: {"trials": len(v), "correct": sum(bool(r["ok"]) for r in v)} for k, v in _group(infeasible, "expected").items()
        },  # fmt: skip
        "infeasible_mistakes": [
            {"action": r["action"], "expected": r["expected"], "kind": r["kind"], "message": r["message"], "note": r["note"]}
            for r in infeasible
            if not r["ok"]
        ],  # fmt: skip
        "setup_failures": sum(r["setup_failed"] for r in records),
        "realtime_factor": sim / wall if wall else 0.0,
        "ik_share": sum(r["ik_s"] for r in physical) / wall if wall else 0.0,
        "mean_wall_s_per_skill": float(np.mean([r["action_wall_s"] for r in feasible])) if feasible else 0.0,
        "failures_with_kind_and_message": all(r["kind"] != "NONE" and r["message"] for r in feasible if not r["ok"] and not r["success"]),
        "internal_errors": sum(r["kind"] == "INTERNAL_ERROR" for r in records),
    }


def _kinds(records) -> dict[str, int]:
    out: dict[str, int] = defaultdict(int)
    for r in records:
        out[r["kind"]] += 1
    return dict(out)


def _group(records: list[dict], key: str) -> dict[str, list[dict]]:
    out: dict[str, list[dict]] = defaultdict(list)
    for r in records:
        out[r[key]].append(r)
    return out


def record_videos(feasible: list[Trial], out_dir: Path) -> dict[str, str]:
    """One captioned MP4 per skill bucket, from its first feasible trial."""
    paths: dict[str, str] = {}
    worlds: dict[tuple, World] = {}
    for bucket in FEASIBLE_BUCKETS:
        trial = next((t for t in feasible if t.bucket == bucket), None)
        if trial is None:
            continue
        key = (trial.scene, trial.seed)
        if key not in worlds:
            worlds[key] = World.from_spec(load_scene(trial))
        world = worlds[key]
        recorder = VideoRecorder(world.model, "follow", fps=15)
        try:
            run_trial(world, trial, recorder)
            path = recorder.save(out_dir / f"{bucket}.mp4")
        finally:
            recorder.close()
        if path:
            paths[bucket] = str(path)
    return paths


def main(quick: bool, out: Path, workers: int | None = None, fresh: tuple[int, int] | None = None) -> dict:
    """`fresh`: (houses, seed) of fresh houses instead of the fixed ones."""
    cfg = SkillBenchConfig.fresh(*fresh) if fresh else SkillBenchConfig()
    if quick:  # two houses (fresh ones, if asked), two trials per skill
        cfg = replace(SkillBenchConfig.quick(), **({"seeds": cfg.seeds[:2]} if fresh else {}))
    if workers:
        cfg = replace(cfg, workers=workers)
    out = Path(out)
    result = run_skills_bench(cfg, out)
    return write_bench(out, "skills", cfg, list(cfg.seeds), result)
