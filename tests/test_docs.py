"""The documentation is current and builds; README stays a front page and CI runs its commands."""

from __future__ import annotations

import importlib.util
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")
CI = (ROOT / ".ci" / "run").read_text(encoding="utf-8")


def generator():
    spec = importlib.util.spec_from_file_location("docs_generate", ROOT / "docs" / "generate.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("page", ["scenario-format.md", "channels.md", "cli.md"])
def test_reference_page_is_what_the_generator_writes(page):
    committed = (ROOT / "docs" / "reference" / page).read_text(encoding="utf-8")
    python = ".".join(map(str, sys.version_info[:2]))
    if page == "cli.md" and f"with Python {python} " not in committed:
        pytest.skip(f"cli.md was generated with another Python than {python} (argparse layout)")
    made = generator().PAGES[page]()
    assert committed == made, f"docs/reference/{page} is stale: run python docs/generate.py"


def test_scenario_format_lists_every_key_the_reader_allows_and_refuses_a_probe():
    """The page's keys are the reader's: one probe table checked against the records."""
    from rearimpact.model.seat import SeatSpec

    gen = generator()
    allowed, required = gen.allowed_keys("seat")
    assert set(allowed) == {f for f in SeatSpec.__dataclass_fields__} | {"recliner"}
    assert required == set()
    allowed, required = gen.allowed_keys("seat.recliner")
    assert {"yield_moment", "stiffness", "unloading_stiffness"} <= required
    page = (ROOT / "docs" / "reference" / "scenario-format.md").read_text(encoding="utf-8")
    for key in allowed:
        assert f"| `{key}` |" in page


def test_channel_page_counts_the_catalogue_of_viano_22deg():
    from rearimpact.config.scenario import load_scenario
    from rearimpact.engine.channel_catalogue import channel_catalogue
    from rearimpact.engine.simulation import build

    count = len(channel_catalogue(build(load_scenario("viano_22deg"))))
    page = (ROOT / "docs" / "reference" / "channels.md").read_text(encoding="utf-8")
    assert f"{count} channels (`rearimpact channels viano_22deg`)" in page


def test_readme_is_a_front_page_under_150_lines():
    assert len(README.splitlines()) < 150


def commands(text: str, tool: str) -> list[str]:
    """Return the lines of ``text``'s code blocks that start with ``tool`` (comments cut)."""
    blocks = re.findall(r"```\n(.*?)```", text, flags=re.S)
    return [
        line.split("  #")[0].strip()
        for block in blocks
        for line in block.splitlines()
        if line.startswith(tool)
    ]


def test_ci_runs_the_install_test_lint_and_docs_commands_of_the_readme():
    wanted = [
        c
        for c in commands(README, "python -m ") + commands(README, "mkdocs ")
        if not c.startswith("python -m pytest -q -m")
    ]  # the fast subset is for people
    assert wanted, "README gives no commands"
    ci = [line.strip() for line in CI.splitlines()]
    for command in wanted:
        assert command in ci, f".ci/run does not run the README's {command!r}"


@pytest.mark.skipif(
    shutil.which("mkdocs") is None and importlib.util.find_spec("mkdocs") is None,
    reason="mkdocs not installed (the docs extra)",
)
def test_the_documentation_builds_strict(tmp_path):
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "mkdocs",
            "build",
            "--strict",
            "-q",
            "-f",
            str(ROOT / "mkdocs.yml"),
            "-d",
            str(tmp_path / "site"),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "site" / "reference" / "scenario-format" / "index.html").is_file()


@pytest.mark.slow
def test_the_readme_python_example_runs(tmp_path, monkeypatch):
    (code,) = re.findall(r"```python\n(.*?)```", README, flags=re.S)
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "README.md", "exec"), {})
    assert (tmp_path / "out" / "headrest_22deg" / "result.npz").is_file()
