"""The code is layered one way: scene spec -> MJCF model -> physics -> symbolic state -> planner text.

Read from the source's own import statements (module level and inside functions alike), so a
lazy import that runs back up is caught too. Each layer may import its own and lower layers only;
`planner.lm` (inference) never imports `planner.training`, and below the command line and the
benches nothing in `embodied/` imports training either. The planner's face (interface, registries,
baselines) imports no torch.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

from embodied.paths import REPO_ROOT

# Lowest first. A module belongs to the longest prefix listed; each may import its own layer and those before it.
LAYERS: list[tuple[str, ...]] = [
    ("embodied.errors", "embodied.paths", "embodied.manifest", "embodied"),
    ("embodied.scene",),
    ("embodied.state", "embodied.render"),
    ("embodied.physics",),
    ("skills",),
    ("embodied.script", "embodied.virtualhome"),
    ("embodied.execution",),
    ("embodied.tasks",),
    ("planner.base",),
    ("planner.lm",),
    ("planner", "planner.baselines", "planner.oracle", "planner.script_file", "planner.registry", "planner.world_models"),
    ("planner.training",),
    ("embodied.episodes",),
    ("embodied.evaluation", "embodied.gym_env", "embodied.dm_env_adapter"),
    ("embodied.bench",),
    ("embodied.cli", "embodied.__main__", "embodied.planner_flags"),
]
MAY_IMPORT_TRAINING = ("planner.training", "embodied.bench", "embodied.cli")  # the training commands and the benches
TORCH_FREE = (
    "planner.base",
    "planner.registry",
    "planner.world_models",
    "planner.baselines",
    "planner.oracle",
    "planner.script_file",
    "planner.plans_file",
    "planner.openai_compatible",
)


def _module_name(path: Path) -> str:
    parts = path.relative_to(REPO_ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _project_modules() -> dict[str, Path]:
    return {_module_name(p): p for package in ("embodied", "planner", "skills") for p in (REPO_ROOT / package).rglob("*.py")}


def _imports(path: Path) -> set[str]:
    """Every absolute module name `path` imports, at any depth of its code."""
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            found.add(node.module)
            found |= {f"{node.module}.{a.name}" for a in node.names}  # `from planner import lm` imports planner.lm
    return found


def _layer(module: str) -> int | None:
    """The index of the layer whose longest listed prefix names `module` (None: not a project module)."""
    best, best_len = None, -1
    for i, prefixes in enumerate(LAYERS):
        for prefix in prefixes:
            if (module == prefix or module.startswith(prefix + ".")) and len(prefix) > best_len:
                best, best_len = i, len(prefix)
    return best


def _within(module: str, prefixes: tuple[str, ...]) -> bool:
    return any(module == p or module.startswith(p + ".") for p in prefixes)


def test_every_project_module_has_a_layer():
    assert not [m for m in _project_modules() if _layer(m) is None]


def test_no_module_imports_a_layer_above_its_own():
    modules = _project_modules()
    upward = []
    for name, path in modules.items():
        for imported in _imports(path):
            if imported in modules and _layer(imported) > _layer(name):
                upward.append(f"{name} -> {imported}")
    assert not upward, "imports that run back up: " + ", ".join(sorted(upward))


def test_inference_and_the_lower_layers_never_import_training():
    modules = _project_modules()
    offending = [f"{name} -> {imported}" for name, path in modules.items() if not _within(name, MAY_IMPORT_TRAINING)
                 for imported in _imports(path) if _within(imported, ("planner.training",))]  # fmt: skip
    assert not offending, "imports of planner.training: " + ", ".join(sorted(offending))


def test_the_layer_check_sees_a_lazy_import_that_runs_back_up(tmp_path):
    """The check reads imports inside functions too: a lazy import of training from inference is found."""
    module = tmp_path / "lazy.py"
    module.write_text("def f():\n    from planner.training.supervised import fit\n    return fit\n")
    assert "planner.training.supervised" in _imports(module)
    assert _layer("planner.lm.planners") < _layer("planner.training.supervised")


@pytest.mark.parametrize("module", TORCH_FREE)
def test_the_planner_face_imports_no_torch(module):
    code = f"import sys, {module}; print('torch' in sys.modules, 'mujoco' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=REPO_ROOT).stdout.split()
    assert out == ["False", "False"], f"{module} imports torch or mujoco"
