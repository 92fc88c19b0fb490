"""`embodied choose`: a checkpoint's manifest records the validation runs it won, and nothing else is accepted."""

import json

import pytest

from embodied.cli import main


def _run(folder, name, split="validation", episodes=154, sr=0.5):
    path = folder / f"{name}.json"
    path.write_text(json.dumps({"split": split, "episodes": episodes, "planner": "equilibrium", "world_model": "learned", "sr": sr,
                                "gcr": sr, "exec": sr, "repairs": 0.6, "wm_false_pass_rate": 0.7}))  # fmt: skip
    (folder / f"{name}.manifest.json").write_text(json.dumps({"argv": ["evaluate", "--split", split]}))
    return path


@pytest.fixture
def checkpoint(tmp_path):
    folder = tmp_path / "ckpt"
    folder.mkdir()
    (folder / "manifest.json").write_text(json.dumps({"kind": "planner", "stage": "equilibrium"}))
    return folder


def test_a_choice_on_validation_is_written_into_the_manifest(checkpoint, tmp_path, capsys):
    won, lost = _run(tmp_path, "new", sr=0.55), _run(tmp_path, "old", sr=0.52)
    assert main(["choose", "--checkpoint", str(checkpoint), "--run", str(won), "--against", str(lost)]) == 0
    manifest = json.loads((checkpoint / "manifest.json").read_text())
    assert manifest["kind"] == "planner" and manifest["chosen_on"]["split"] == "validation"
    assert manifest["chosen_on"]["chosen"]["sr"] == 0.55 and manifest["chosen_on"]["against"]["sr"] == 0.52
    assert manifest["chosen_on"]["chosen"]["command"] == ["evaluate", "--split", "validation"]
    assert "0.550 against 0.520" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("runs", "said"),
    [
        ({"split": "novel_task"}, "a checkpoint is chosen on 'validation' only"),
        ({"episodes": 80}, "compare runs over the same tasks"),
        ({"sr": 0.5}, "does not beat"),
    ],
)
def test_a_choice_on_held_out_data_or_without_a_win_is_refused_and_nothing_written(checkpoint, tmp_path, capsys, runs, said):
    before = (checkpoint / "manifest.json").read_text()
    won, lost = _run(tmp_path, "new", **{"sr": 0.6, **runs}), _run(tmp_path, "old", sr=0.5)
    assert main(["choose", "--checkpoint", str(checkpoint), "--run", str(won), "--against", str(lost)]) == 2
    err = capsys.readouterr().err.strip()
    assert said in err and len(err.splitlines()) == 1 and (checkpoint / "manifest.json").read_text() == before
