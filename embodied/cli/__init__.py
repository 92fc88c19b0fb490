"""The `embodied` command line (also `python -m embodied`).

embodied demo   [--task ID] [--out DIR]          plan a task with the equilibrium planner, execute it
                                                 physically, write the report and a video (the quick start)
embodied evaluate --planner P --split S ...      SR / GCR / Exec over a split, report with plots
embodied run --task ID --plan FILE [--symbolic]  execute a script a person wrote, step by step
embodied tasks list --split S                    task ids and titles
embodied dataset build --out DIR                 the four splits as JSONL, with a data card
embodied train supervised|planner|world-model    train the planner from scratch, then in equilibrium rounds; the world model
embodied render [--seed S] --out house.png       a labelled floor plan or a camera image (--suite virtualhome --scene N)
embodied virtualhome import [--data DIR]         VirtualHome's apartments in physics and its programs as tasks
embodied state  [--seed S] [--json OUT]          the symbolic state after settling
embodied bench NAME --json OUT                   benchmark figures (world, skills, symbolic, ...)
"""

from __future__ import annotations

import argparse
import sys
from typing import NoReturn

from embodied.cli.bench import add_bench, add_choose
from embodied.cli.episodes import DEMO_TASK, add_demo, add_run, add_tasks
from embodied.cli.evaluate import add_evaluate, add_prompts
from embodied.cli.houses import add_dataset, add_render, add_state, add_virtualhome
from embodied.cli.train import add_train
from embodied.errors import Interrupted, UsageError

__all__ = ["DEMO_TASK", "build_parser", "main"]


class _Parser(argparse.ArgumentParser):
    """Bad flags give one line on stderr (and exit status 2), like every other refusal."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


SUBCOMMANDS = (
    add_demo,
    add_evaluate,
    add_prompts,
    add_run,
    add_tasks,
    add_train,
    add_dataset,
    add_render,
    add_virtualhome,
    add_state,
    add_bench,
    add_choose,
)  # in the order `embodied --help` lists them


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="embodied", description="Physics-grounded household planning benchmark")
    sub = parser.add_subparsers(dest="command", required=True)
    for add in SUBCOMMANDS:
        add(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run one command; bad input prints one line on stderr and returns 2, Ctrl-C returns 130."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except UsageError as e:
        print(f"embodied {args.command}: error: {e}", file=sys.stderr)
        return 2
    except Interrupted as e:
        print(e, file=sys.stderr)
        return 130
    except KeyboardInterrupt:
        print(f"embodied {args.command}: interrupted", file=sys.stderr)
        return 130
