"""The import contracts of ``pyproject.toml`` hold: layers one way, no cycles.

The contracts (``[tool.importlinter]``) are checked by import-linter on the source tree,
and, to show the check can fail, on a copy of it with one forbidden import added.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LINT_IMPORTS = shutil.which("lint-imports", path=str(Path(sys.executable).parent))


def lint_imports(tree: Path) -> subprocess.CompletedProcess:
    """Run import-linter with ``tree/pyproject.toml`` on the package in ``tree``."""
    assert LINT_IMPORTS, "import-linter is not installed (pip install '.[test]')"
    env = {**os.environ, "PYTHONPATH": str(tree)}
    return subprocess.run(
        [LINT_IMPORTS, "pyproject.toml", "--no-cache"],
        cwd=tree,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )


def test_the_package_keeps_its_import_contracts():
    proc = lint_imports(ROOT)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "2 kept, 0 broken" in proc.stdout, proc.stdout


@pytest.fixture
def copy_of_tree(tmp_path: Path) -> Path:
    """A copy of the package sources and ``pyproject.toml`` (import-linter reads no more)."""
    shutil.copytree(
        ROOT / "rearimpact",
        tmp_path / "rearimpact",
        ignore=shutil.ignore_patterns("__pycache__", "data"),
    )
    shutil.copy(ROOT / "pyproject.toml", tmp_path)
    return tmp_path


@pytest.mark.parametrize(
    ("module", "line", "reported"),
    [
        # results below analysis: the Result.injury_criteria cycle this layering removed
        (
            "results/result.py",
            "from rearimpact.analysis import injury",
            "rearimpact.results is not allowed to import rearimpact.analysis",
        ),
        # model below forces: the seat's planes, the mounted bodies and the joint laws are the
        # model's own, the force elements apply them
        (
            "model/seat.py",
            "from rearimpact.forces import plane_contact",
            "rearimpact.model is not allowed to import rearimpact.forces",
        ),
        # a function-level import counts as much as a module-level one
        (
            "model/seat.py",
            "def _f():\n    from rearimpact.engine import simulation",
            "rearimpact.model is not allowed to import rearimpact.engine",
        ),
        # a module of no layer: the contract is exhaustive
        ("stray.py", "", "rearimpact.stray"),
        # a cycle inside one layer: drawing <-> simulation
        (
            "engine/drawing.py",
            "from rearimpact.engine import simulation",
            "No cycles are allowed in rearimpact.engine",
        ),
    ],
)
def test_a_forbidden_import_breaks_a_contract(copy_of_tree, module, line, reported):
    path = copy_of_tree / "rearimpact" / module
    text = path.read_text() if path.exists() else ""
    path.write_text(f"{text}\n{line}\n")
    proc = lint_imports(copy_of_tree)
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert reported in proc.stdout.partition("Broken contracts")[2], proc.stdout
