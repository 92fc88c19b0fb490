"""`embodied bench readout`: is the physics readout right about what rests on what?

For every fixture class in the catalog, small hand-built scenes (one fixture, on its first mount
host when it is mounted; CLOSED and OPEN in turn for classes that open; a new yaw per scene) get
props in adversarial spots (`readout_cases.SpotKind`: near every edge of every top, on the roofs
of closed containers, inside with doors open and closed, balanced on rims, under, beside, held
above, on a plate). After settling, the readout (`World.state()`) is compared per prop with the
truth from contacts and exact geometry (`readout_truth`): the relation and the host must match.
Mounted fixtures must read ON their host, free-standing ones ON nothing.
"""

from __future__ import annotations

import time
import zlib
from collections import defaultdict
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field, replace
from functools import partial
from pathlib import Path

import mujoco
import numpy as np
from tqdm import tqdm

from embodied.bench.readout_cases import SceneCase, draft_case, scene_cases, with_props
from embodied.bench.readout_spots import SpotConfig, SpotPlanner
from embodied.bench.readout_truth import TruthReader, Verdict, readout_verdict, wake_forward
from embodied.bench.results import write_bench
from embodied.physics.world import World
from embodied.scene.builder import build_scene
from embodied.scene.catalog import FIXTURE_CLASSES
from embodied.scene.spec import Relation

TARGET_ACCURACY = 0.995


@dataclass(frozen=True)
class ReadoutBenchConfig:
    classes: tuple[str, ...] = tuple(FIXTURE_CLASSES)  # every fixture class in the catalog
    scenes_per_class: int = 3
    settle_seconds: float = 1.5
    rest_speed: float = 0.02  # m/s: settling goes on (up to `max_settle_seconds`) while a prop is faster
    max_settle_seconds: float = 4.0
    seed: int = 0
    workers: int = 2
    spots: SpotConfig = field(default_factory=SpotConfig)

    @classmethod
    def quick(cls) -> ReadoutBenchConfig:
        return cls(settle_seconds=1.0, workers=1, spots=SpotConfig(edges_per_side=1, per_face=1, beside_per_side=1, max_props=10))


def _label(v: Verdict, names: dict[int, str]) -> str:
    """'ON kitchentable_4', 'INSIDE fridge_4', 'ON floor_3 | sink_4' (bridging), or 'none'."""
    if v.relation is None:
        return "none"
    return f"{v.relation.value} " + " | ".join(names.get(h, "nothing") if h is not None else "nothing" for h in (v.host, *v.also))


def _group(v: Verdict, floors: set[int]) -> str:
    """The truth's relation group: ON (a fixture or a plate), INSIDE, floor or none."""
    if v.relation is Relation.ON and v.host in floors:
        return "floor"
    return v.relation.value if v.relation is not None else "none"


def _settle(world: World, cfg: ReadoutBenchConfig) -> None:
    """Settle for `settle_seconds`, then on while any prop still moves faster than `rest_speed`."""
    world.settle(cfg.settle_seconds)
    dofs = np.array([b.dof_adr + k for b in world.scene.index.props.values() for k in range(3)], dtype=int)
    while len(dofs) and world.time < cfg.max_settle_seconds and np.abs(world.data.qvel[dofs]).max() > cfg.rest_speed:
        world.settle(0.25)


def run_scene(case: SceneCase, cfg: ReadoutBenchConfig) -> dict:
    """Plan, settle and judge one scene; returns its placements and its fixture check."""
    rng = np.random.default_rng([cfg.seed, zlib.crc32(case.fixture_class.encode()), case.index])
    draft, fixture, host = draft_case(case)
    base = draft.finish()
    spots = SpotPlanner(case, build_scene(base), fixture, host, rng, cfg.spots).plan()
    spec, ids = with_props(base, spots)
    world = World(build_scene(spec, validate=False))
    idx = world.scene.index
    for pid, spot in zip(ids, spots, strict=True):
        if spot.hover:
            world.model.body_gravcomp[idx.props[pid].body_id] = 1.0
        if spot.quat is not None:
            adr = idx.props[pid].qpos_adr
            world.data.qpos[adr + 3 : adr + 7] = spot.quat
    mujoco.mj_forward(world.model, world.data)
    _settle(world, cfg)
    mujoco.mj_forward(world.model, world.data)  # fresh kinematics; sleeping bodies stay asleep
    t0 = time.perf_counter()
    state = world.state()
    read_s = time.perf_counter() - t0
    wake_forward(world)
    truth = TruthReader(world).verdicts()
    names = {n: f"{i.class_name}_{n}" for n, i in idx.nodes.items()}
    floors, rooms = set(idx.floor_of_room.values()), set(idx.rooms)
    placements = []
    for pid, spot in zip(ids, spots, strict=True):
        t, r = truth[pid], readout_verdict(state, pid, rooms)
        placements.append({
            "class": case.fixture_class, "scene": case.index, "states": sorted(case.states), "yaw": case.yaw,
            "kind": spot.kind.value, "prop": spot.prop_class, "truth": _label(t, names), "readout": _label(r, names),
            "group": _group(t, floors), "correct": t.admits(r), "start": [round(float(v), 4) for v in spot.position],
            "end": [round(float(v), 4) for v in world.data.xpos[idx.props[pid].body_id]],
        })  # fmt: skip
    expected_on = [host] if host is not None else []
    return {"case": case, "placements": placements, "fixture_ok": state.targets(fixture, Relation.ON) == expected_on, "read_s": read_s}


def _rates(records: list[dict], key: str) -> dict[str, dict]:
    groups: dict[str, list[bool]] = defaultdict(list)
    for r in records:
        groups[r[key]].append(r["correct"])
    return {k: {"n": len(v), "correct": int(sum(v)), "accuracy": float(np.mean(v))} for k, v in sorted(groups.items())}


def summarise(scenes: list[dict]) -> dict:
    """Accuracy overall, per truth relation, per fixture class and per spot kind, and the wrong cases."""
    records = [p for s in scenes for p in s["placements"]]
    n = len(records)
    correct = sum(r["correct"] for r in records)
    return {
        "placements": n,
        "correct": correct,
        "accuracy": correct / n if n else float("nan"),
        "target": TARGET_ACCURACY,
        "scenes": len(scenes),
        "fixtures_on_host_correct": sum(s["fixture_ok"] for s in scenes),
        "fixture_checks": len(scenes),
        "per_relation": _rates(records, "group"),
        "per_class": _rates(records, "class"),
        "per_kind": _rates(records, "kind"),
        "per_prop": _rates(records, "prop"),
        "read_ms_median": 1e3 * float(np.median([s["read_s"] for s in scenes])) if scenes else float("nan"),
        "wrong": [r for r in records if not r["correct"]],
        "wrong_fixtures": [s["case"].fixture_class for s in scenes if not s["fixture_ok"]],
        "cases": records,
    }


def run_readout_bench(cfg: ReadoutBenchConfig) -> dict:
    cases = scene_cases(cfg.classes, cfg.scenes_per_class)
    t0 = time.perf_counter()
    job = partial(run_scene, cfg=cfg)
    pool = ProcessPoolExecutor(cfg.workers) if cfg.workers > 1 else None
    try:
        runs = pool.map(job, cases) if pool else map(job, cases)
        scenes = list(tqdm(runs, total=len(cases), desc="bench readout", unit="scene"))
    finally:
        if pool:
            pool.shutdown()
    result = summarise(scenes)
    result["wall_s"] = time.perf_counter() - t0
    return result


def plot(result: dict, path: Path) -> None:
    """Bar chart of the accuracy per fixture class, placements counted on each bar."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    per = result["per_class"]
    names = list(per)
    acc = [per[k]["accuracy"] for k in names]
    fig, ax = plt.subplots(figsize=(11, 4))
    bars = ax.bar(names, acc, color=["tab:green" if a >= TARGET_ACCURACY else "tab:red" for a in acc])
    for b, k in zip(bars, names, strict=True):
        ax.text(b.get_x() + b.get_width() / 2, 0.905, str(per[k]["n"]), ha="center", va="bottom", fontsize=7, color="white")
    ax.axhline(TARGET_ACCURACY, color="k", lw=0.8, ls="--")
    ax.set_ylim(0.9, 1.001)
    ax.set_ylabel(f"readout correct (dashed: {TARGET_ACCURACY:.1%})")
    ax.set_title(f"Readout audit: {result['correct']}/{result['placements']} placements correct ({result['accuracy']:.2%})")
    ax.tick_params(axis="x", rotation=60, labelsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(quick: bool, out: Path, workers: int | None = None) -> dict:
    """The bench's entry point (`embodied.bench.BENCHES`)."""
    cfg = ReadoutBenchConfig.quick() if quick else ReadoutBenchConfig()
    if workers:
        cfg = replace(cfg, workers=workers)
    result = run_readout_bench(cfg)
    write_bench(out, "readout", cfg, cfg.seed, result)
    plot(result, Path(out).with_suffix(".png"))
    return result
