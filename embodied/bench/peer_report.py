"""The readable table of `embodied bench peer`: agreement per plan group, then each disagreement
class with its count per group and its reason (Markdown, so it pastes into BENCHMARKS.md)."""

from __future__ import annotations

_GROUPS = ("expert", "drop_step", "swap_steps", "replace_object", "programs")


def _pct(x: float | None) -> str:
    return "n/a" if x is None else f"{100 * x:.1f} %"


def agreement_table(result: dict) -> list[str]:
    lines = ["| plans | count | steps agree | first failing step agrees | goals agree (both ran to the end) |", "|---|---|---|---|---|"]
    groups = result["groups"]
    rows = [(g, groups[g]) for g in _GROUPS if g in groups]
    rows.insert(4 if "programs" in groups else len(rows), ("all corrupted", result["corrupted"]))
    for name, t in rows:
        lines.append(f"| {name} | {t['plans']} | {t['steps_agree']} / {t['steps']} ({_pct(t['step_agreement'])}) | "
                     f"{t['first_failure_agree']} / {t['plans']} ({_pct(t['first_failure_agreement'])}) | "
                     f"{t['goals_agree']} / {t['goals']} ({_pct(t['goal_agreement'])}) |")  # fmt: skip
    return lines


def class_table(result: dict) -> list[str]:
    lines = ["| class | count | by plan group | reason |", "|---|---|---|---|"]
    for name, c in result["disagreements"].items():
        by = ", ".join(f"{g} {n}" for g, n in c["by_group"].items())
        lines.append(f"| {name} | {c['count']} | {by} | {c['reason']} |")
    return lines


def print_table(result: dict) -> None:
    print(f"\nbench peer: {result['tasks']} tasks of {', '.join(result['splits'])}; "
          f"{result['programs_bound']} VirtualHome programs on TestScene{result['program_scene']}\n")  # fmt: skip
    print("\n".join(agreement_table(result)))
    print()
    print("\n".join(class_table(result) if result["disagreements"] else ["no disagreements"]))
    for name, cases in result["cases"].items():
        e = cases[0]
        print(f"\n{name} e.g. ({e['group']}, {e['where']}): {e['line'] or 'final state'}")
        if e["line"]:
            print(f"  ours: {e['ours']}\n  VirtualHome: {e['virtualhome']}")
        else:  # the plan ran to its end in both; the final facts differ
            print(f"  facts only ours has: {e['ours_only']}\n  facts only VirtualHome's has: {e['virtualhome_only']}")
