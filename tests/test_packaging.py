"""What a user expects of a package: a licence, a version flag and a citation file."""

from __future__ import annotations

import contextlib
import io
import tomllib
from importlib.metadata import version
from pathlib import Path

import pytest
import yaml

import rearimpact
from rearimpact.cli import main

ROOT = Path(__file__).resolve().parents[1]


def test_license_file_is_the_mit_licence_pyproject_declares():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert project["license"] == "MIT"  # an SPDX expression (PEP 639)
    assert project["license-files"] == ["LICENSE"]
    text = (ROOT / "LICENSE").read_text()
    assert text.startswith("MIT License")
    assert "Copyright (c) 2026 the rearimpact developers" in text
    assert 'THE SOFTWARE IS PROVIDED "AS IS", WITHOUT WARRANTY OF ANY KIND' in text


def test_version_flag_prints_the_installed_package_version():
    out = io.StringIO()
    with contextlib.redirect_stdout(out), pytest.raises(SystemExit) as info:
        main(["--version"])
    assert info.value.code == 0
    # the independent answer: the installed distribution's metadata, which pip wrote from
    # pyproject.toml
    assert out.getvalue().strip() == f"rearimpact {version('rearimpact')}"
    assert rearimpact.__version__ == version("rearimpact")


def test_citation_file_parses_and_names_huang_1998_as_the_reimplemented_work():
    citation = yaml.safe_load((ROOT / "CITATION.cff").read_text())
    assert citation["cff-version"] == "1.2.0"
    assert citation["type"] == "software"
    assert citation["license"] == "MIT"
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert citation["version"] == project["version"]
    for work in (citation["preferred-citation"], *citation["references"]):
        assert work["title"] == "Analysis of human body dynamics in simulated rear-end impacts"
        assert work["authors"][0]["family-names"] == "Huang"
        assert work["journal"] == "Human Movement Science"
        assert (work["year"], work["volume"], work["start"], work["end"]) == (1998, 17, 821, 838)
