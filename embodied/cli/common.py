"""What the `embodied` subcommands share: the help layout, the VirtualHome data and suite paths."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from embodied.paths import virtualhome_dir

DEFAULT_SEED = 0


VIRTUALHOME_SUITE = Path("runs/virtualhome")  # where `embodied virtualhome import` writes the task suite
DATA_HELP = "the VirtualHome data directory (default: $VIRTUALHOME_DIR or ../shared/virtualhome)"


def use_virtualhome_data(data: str | None) -> Path:
    """Point VIRTUALHOME_DIR at `--data` (worker processes inherit it); error out when the data is missing."""
    import os

    from embodied.virtualhome.graph import data_file

    if data:
        os.environ["VIRTUALHOME_DIR"] = str(Path(data).resolve())
    root = virtualhome_dir()
    data_file(root, "programs.jsonl")
    return root


def virtualhome_suite(data: str | None, dataset: str | None) -> Path:
    """The VirtualHome task suite folder: `dataset`, else VIRTUALHOME_SUITE, built there when missing."""
    root = use_virtualhome_data(data)
    out = Path(dataset) if dataset else VIRTUALHOME_SUITE
    if not (out / "data_card.json").is_file():
        from embodied.tasks.virtualhome_suite import build_suite

        print(f"building the VirtualHome task suite into {out} (once)", file=sys.stderr)
        build_suite(str(root), out)
    return out


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    """Every option's default shown (unless it is unset or the help already says it); the examples kept as written."""

    def _get_help_string(self, action: argparse.Action) -> str:
        said = "(default" in (action.help or "")
        return action.help if said or action.default is None or action.default is False else super()._get_help_string(action)


def subcommand(sub: argparse._SubParsersAction, name: str, summary: str, *examples: str) -> argparse.ArgumentParser:
    """A subcommand whose --help opens with `summary` and ends with runnable examples."""
    epilog = "examples:\n" + "\n".join(f"  {e}" for e in examples) if examples else None
    return sub.add_parser(name, help=summary, description=summary[0].upper() + summary[1:] + ".", epilog=epilog,
                          formatter_class=HelpFormatter)  # fmt: skip


def planner_help(default_note: str) -> str:
    from planner.registry import planner_names

    return f"one of {', '.join(planner_names())}, or package.module:Name; {default_note}"
