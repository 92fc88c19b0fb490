"""`embodied bench planners`: the grid of the paper's tables, its evaluation settings, and its tables
written from real evaluations (the oracle and the keyword baseline on the small dataset)."""

import json

from embodied.bench.planners_bench import (
    FIGURES,
    HELD_OUT,
    LEARNED,
    TREE_PLANNER_ROWS,
    TREE_PLANNER_SPLITS,
    Cell,
    PlannersBenchConfig,
    eval_config,
    grid,
    run,
    write_results,
)
from embodied.episodes.config import Feedback, ReplanFrom


def test_the_grid_holds_both_tables_for_every_planner_and_split_and_the_ablations_once():
    cfg = PlannersBenchConfig()
    cells = grid(cfg)
    assert len({c.name for c in cells}) == len(cells)
    for table, feedback, k in (("a", Feedback.NONE, 0), ("b", Feedback.ENV_WM, cfg.corrections)):
        part = [c for c in cells if c.table == table]
        expected = {(p, s) for p in LEARNED for s in HELD_OUT if p not in TREE_PLANNER_ROWS or s in TREE_PLANNER_SPLITS}
        assert {(c.planner, c.split) for c in part} == expected
        assert all(c.feedback is feedback and c.corrections == k and c.replan_from is ReplanFrom.RESET for c in part)
    ablation = [c.feedback for c in cells if c.table == "ablation"]
    assert sorted(ablation) == sorted([Feedback.ENV, Feedback.WM])  # none and env+wm are in (a) and (b)
    (replanning,) = [c for c in cells if c.table == "replanning"]
    assert replanning.replan_from is ReplanFrom.CURRENT and replanning.planner == "equilibrium"


def test_without_the_equilibrium_planner_there_is_no_ablation():
    cells = grid(PlannersBenchConfig(planners=("supervised",), splits=("both_novel",)))
    assert [(c.table, c.planner, c.split) for c in cells] == [("a", "supervised", "both_novel"), ("b", "supervised", "both_novel")]


def test_only_cells_that_ask_a_world_model_are_given_one():
    cfg = PlannersBenchConfig()
    for cell in grid(cfg):
        ec = eval_config(cell, cfg)
        assert ec.episode.symbolic and ec.episode.feedback is cell.feedback and ec.episode.replan_from is cell.replan_from
        assert (ec.world_model is not None) == cell.feedback.uses_world_model
        assert ec.episode.max_corrections == cell.corrections and ec.episodes == cfg.episodes
        if cell.planner in TREE_PLANNER_ROWS:  # a Tree-Planner row runs the tree-planner with its N
            assert ec.planner == "tree-planner" and ec.planner_options.tree_samples == TREE_PLANNER_ROWS[cell.planner]
        else:
            assert ec.planner == cell.planner


def test_cells_are_real_evaluations_and_resume_from_their_logs(small_dataset, tmp_path):
    cells = (Cell("a", "oracle", "novel_scene", Feedback.NONE, 0), Cell("a", "noop", "novel_scene", Feedback.NONE, 0),
             Cell("b", "keyword", "novel_scene", Feedback.ENV_WM, 2))  # fmt: skip
    cfg = PlannersBenchConfig(dataset=small_dataset, world_model="symbolic", episodes=3, workers=1, cells=cells)
    out = tmp_path / "planners.json"
    rows = run(cfg, out, progress=False)
    assert [r["cell"] for r in rows] == [c.name for c in cells]
    assert rows[0]["sr"] == 1.0 and rows[1]["sr"] == 0.0 and rows[0]["episodes"] == 3
    assert rows[0]["wm_calls_per_episode"] == 0 and rows[2]["wm_calls_per_episode"] > 0  # only env+wm asks the world model
    assert (out.with_suffix("") / f"{cells[0].name}.episodes.jsonl").is_file()
    assert run(cfg, out, progress=False) == rows  # every episode read back from the cells' logs


def _row(table: str, planner: str, split: str, sr: float, curve: dict[str, float]) -> dict:
    figures = dict.fromkeys(FIGURES, 0.5) | {"sr": sr}
    return {"cell": f"{planner}_{split}_{table}", "table": table, "planner": planner, "split": split, "feedback": "env+wm",
            "corrections": 2, "replan_from": "reset", "episodes": 4, **figures, "sr_at_corrections": curve,
            "ended_because": {}}  # fmt: skip


def test_tables_put_each_figure_under_its_planner_and_split(tmp_path):
    rows = [_row("a", "supervised", "novel_scene", 0.25, {"0": 0.25}), _row("a", "supervised", "both_novel", 0.0, {"0": 0.0}),
            _row("b", "equilibrium", "novel_scene", 0.75, {"0": 0.25, "1": 0.5, "2": 0.75})]  # fmt: skip
    out = tmp_path / "planners.json"
    write_results(PlannersBenchConfig(), rows, out)
    table = out.with_suffix(".md").read_text()
    assert "| supervised | 0.250 / 0.500 / 0.500 | 0.000 / 0.500 / 0.500 |" in table  # (a): novel_scene, then both_novel
    assert "| equilibrium | 0.750 / 0.500 / 0.500 |" in table
    assert json.loads(out.read_text())["cells"] == rows
    assert out.with_suffix(".png").is_file()  # table (b)'s SR against corrections


def test_token_ratios_compare_each_planner_with_equilibrium(tmp_path):
    eq, tree = _row("b", "equilibrium", "both_novel", 0.5, {}), _row("b", "tree-planner-25", "both_novel", 0.25, {})
    eq["generated_tokens_per_episode"], tree["generated_tokens_per_episode"] = 200.0, 1500.0
    out = tmp_path / "planners.json"
    write_results(PlannersBenchConfig(), [eq, tree], out)
    table = out.with_suffix(".md").read_text()
    assert "| tree-planner-25 | 0.250 | 1500 | 7.50 |" in table and "| equilibrium | 0.500 | 200 | 1.00 |" in table
