"""`embodied virtualhome import`: every apartment imported and checked in physics, every program grounded.

The report holds, per apartment and overall: how many nodes were imported (of those that are not
structure or the character), how many props settle and whether the physics reads back their
edges (`embodied.virtualhome.check`), what was left out by class and reason, and the task suite's card (programs,
programs grounded, tasks per split). `physical_step_fraction` is the share of the grounded
programs' steps whose verb a physical skill executes (the rest are VirtualHome's symbolic verbs:
SIT, LOOKAT, ...).
"""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

from tqdm import tqdm

from embodied.tasks.virtualhome_programs import load_programs, parse_steps
from embodied.tasks.virtualhome_suite import SuiteConfig, build_suite
from embodied.virtualhome.check import SETTLED_DRIFT, check_apartment
from embodied.virtualhome.graph import SCENE_NUMBERS
from embodied.virtualhome.importer import cached_apartment
from embodied.virtualhome.left_out import Reason
from skills.verbs import PHYSICAL_VERBS

NOT_COUNTED = (Reason.STRUCTURE, Reason.CHARACTER, Reason.OUTSIDE_DOOR)  # not candidates for import


def apartment_report(data_dir: str, number: int) -> dict:
    apt = cached_apartment(data_dir, number)
    check = check_apartment(apt)
    candidates = [n for n in apt.graph.nodes if n not in {lo.node for lo in apt.left_out if lo.reason in NOT_COUNTED}]
    imported = apt.imported_ids()
    return {
        "scene": apt.scene.name,
        "rooms": len(apt.scene.rooms),
        "doorways": len(apt.scene.doorways),
        "nodes": len(apt.graph.nodes),
        "candidate_nodes": len(candidates),
        "imported_nodes": len(imported),
        "fixtures": len(apt.scene.fixtures),
        "props": len(apt.scene.props),
        "settled": check.settled,
        "relations_read_back": check.relations_read_back,
        "settled_fraction": check.settled_fraction,
        "relation_agreement": check.relation_agreement,
        "stable": check.stable,
        "unsettled": check.unsettled,
        "relations_missed": check.relations_missed,
        "left_out": dict(Counter(lo.reason.name for lo in apt.left_out)),
        "doors_rehung": apt.doors_rehung,
    }


def physical_step_fraction(data_dir: str, program_indices: set[int]) -> float:
    programs = load_programs(data_dir)
    verbs = [s.verb for i in sorted(program_indices) for s in parse_steps(programs[i].lines)]
    return sum(v in PHYSICAL_VERBS for v in verbs) / len(verbs) if verbs else 0.0


def import_report(data_dir: str, suite_out: Path | None, cfg: SuiteConfig | None = None) -> dict:
    """Import all apartments, check them, ground every program; write the suite to `suite_out`."""
    scenes = [apartment_report(data_dir, n) for n in tqdm(SCENE_NUMBERS, desc="import", unit="apartment")]
    card = build_suite(data_dir, suite_out, cfg)
    left: dict[str, Counter] = {}
    for n in SCENE_NUMBERS:
        for lo in cached_apartment(data_dir, n).left_out:
            if lo.reason not in NOT_COUNTED:
                left.setdefault(lo.class_name, Counter())[lo.reason.name] += 1
    props, settled = sum(s["props"] for s in scenes), sum(s["settled"] for s in scenes)
    read = sum(s["relations_read_back"] for s in scenes)
    return {
        "scenes": scenes,
        "nodes_imported_fraction": sum(s["imported_nodes"] for s in scenes) / sum(s["candidate_nodes"] for s in scenes),
        "settled_fraction": settled / props if props else 1.0,
        "settled_drift_m": SETTLED_DRIFT,
        "relation_agreement": read / props if props else 1.0,
        "programs": card["programs"],
        "programs_grounded": card["programs_grounded"],
        "programs_grounded_fraction": card["programs_grounded_fraction"],
        "tasks_grounded": card["tasks_grounded"],
        "tasks_per_split": card["tasks_per_split"],
        "tasks_per_scene": card["tasks_per_scene"],
        "physical_step_fraction": physical_step_fraction(data_dir, set(card["grounded_programs"])),
        "programs_dropped": card["dropped"],
        "left_out_by_class": {k: dict(v) for k, v in sorted(left.items(), key=lambda kv: -sum(kv[1].values()))},
        "left_out_reasons": {r.name: r.value for r in Reason},
        "suite": str(suite_out) if suite_out else None,
    }


def print_report(report: dict) -> None:
    print(f"{'scene':<11} {'rooms':>5} {'fixtures':>8} {'props':>5} {'imported':>9} {'settled':>8} {'relations':>9}")
    for s in report["scenes"]:
        print(f"{s['scene']:<11} {s['rooms']:>5} {s['fixtures']:>8} {s['props']:>5} {s['imported_nodes']:>4}/{s['candidate_nodes']:<4} "
              f"{s['settled_fraction']:>8.3f} {s['relation_agreement']:>9.3f}")  # fmt: skip
    print(f"nodes imported {report['nodes_imported_fraction']:.3f}, settled {report['settled_fraction']:.3f}, "
          f"relation agreement {report['relation_agreement']:.3f}")  # fmt: skip
    print(f"programs {report['programs']}, grounded {report['programs_grounded']} ({report['programs_grounded_fraction']:.1%}), "
          f"tasks {report['tasks_grounded']} {report['tasks_per_split']}, "
          f"physical steps {report['physical_step_fraction']:.1%}")  # fmt: skip
    top = ", ".join(f"{c} {sum(r.values())}" for c, r in list(report["left_out_by_class"].items())[:12])
    print(f"left out (most frequent classes): {top}")


def write_report(report: dict, path: Path) -> None:
    from embodied.manifest import versions

    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({**report, "versions": versions()}, indent=1, default=str) + "\n")
