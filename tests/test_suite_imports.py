"""The test suite's own layout: no module of ``tests/`` imports a test module.

What several test modules share lives in ``tests/helpers/`` (fixtures in ``conftest.py``);
importing a helper from a test module would run that module's import-time work, tie the two
modules together and, collected under another name, make two copies of it.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

TESTS = Path(__file__).resolve().parent


def imported_test_modules(source: str) -> list[str]:
    """What ``source`` imports, at any depth, of the suite's test modules: ``test_*`` or
    ``tests.test_*`` (``tests/`` and the checkout are both on the path of a test run)."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            names = [base, *(f"{base}.{alias.name}".lstrip(".") for alias in node.names)]
        else:
            continue
        found += [name for name in names if name.removeprefix("tests.").startswith("test_")]
    return sorted(set(found))


@pytest.mark.parametrize(
    "path", sorted(TESTS.rglob("*.py")), ids=lambda p: str(p.relative_to(TESTS))
)
def test_no_module_of_the_suite_imports_a_test_module(path):
    assert imported_test_modules(path.read_text()) == [], f"{path.name}: import from tests/helpers"


@pytest.mark.parametrize(
    "line, imported",
    [
        ("from tests.test_cli import SHORT", ["tests.test_cli", "tests.test_cli.SHORT"]),
        ("from test_cli import SHORT, write", ["test_cli", "test_cli.SHORT", "test_cli.write"]),
        ("import tests.test_sweep", ["tests.test_sweep"]),
        ("def f():\n    from tests import test_injury", ["tests.test_injury"]),
        ("from . import test_belt", ["test_belt"]),
    ],
)
def test_the_check_finds_an_import_of_a_test_module(line, imported):
    assert imported_test_modules(line) == imported


def test_the_check_passes_helpers_and_other_packages_test_modules():
    assert (
        imported_test_modules(
            "from helpers.cli import SHORT\nimport rearimpact.testing\n"
            "from SALib.test_functions import Ishigami"
        )
        == []
    )
