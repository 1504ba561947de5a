"""Bad output locations for ``run``, ``sweep``, ``export`` and ``view --html``.

Each must be refused with one line and exit 2 before the long work starts (the simulation,
the study, the scene), and leave nothing behind. ISO-MME exports are staged and renamed:
a failing export leaves no partial directory.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from helpers.cli import SHORT, one_error_line, write
from helpers.results import synthetic, with_sample
from helpers.studies import write_study

import rearimpact.engine.simulation
import rearimpact.studies.sweep
from rearimpact.cli import main
from rearimpact.exceptions import ChannelError
from rearimpact.io import playback
from rearimpact.io.iso_mme import read_iso_mme, write_iso_mme

READ_ONLY = Path("/sys/rearimpact-test")


def _read_only_location() -> Path:
    """A folder nobody may create in, root included (sysfs); skip where there is none."""
    try:
        READ_ONLY.mkdir()
    except OSError:
        return READ_ONLY / "out"
    READ_ONLY.rmdir()
    pytest.skip("no read-only location on this machine (/sys accepts new folders)")


def _bad_target(kind: str, tmp_path: Path) -> tuple[Path, str]:
    """Return a bad output path of ``kind`` and the text its message must hold."""
    file = tmp_path / "taken.txt"
    file.write_text("a file")
    if kind == "an existing file":
        return file, "is an existing file"
    if kind == "a path under a file":
        return file / "out", f"lies under {file}, which is an existing file"
    if kind == "a read-only location":
        return _read_only_location(), "cannot write there"
    raise AssertionError(kind)


KINDS = ("an existing file", "a path under a file", "a read-only location")


@pytest.mark.parametrize("kind", KINDS)
def test_run_refuses_a_bad_out_before_simulating(kind, tmp_path, capsys, no_simulation):
    out, expected = _bad_target(kind, tmp_path)
    status = main(["run", str(write(tmp_path, SHORT)), "--out", str(out)])
    line = one_error_line(capsys)
    assert status == 2
    assert f"--out {out}" in line and expected in line
    assert (tmp_path / "taken.txt").read_text() == "a file"
    assert not list(tmp_path.glob(".rearimpact-*"))


def test_run_refuses_a_directory_that_holds_no_result(tmp_path, capsys, no_simulation):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("not ours")
    assert main(["run", str(write(tmp_path, SHORT)), "--out", str(out)]) == 2
    line = one_error_line(capsys)
    assert f"--out {out}: holds notes.txt, not written by rearimpact" in line
    assert [p.name for p in out.iterdir()] == ["notes.txt"]


@pytest.mark.parametrize("kind", KINDS)
def test_sweep_refuses_a_bad_out_before_the_study(kind, tmp_path, capsys, monkeypatch):
    def run_study(*args, **kwargs):
        raise AssertionError("the study started although --out is bad")

    monkeypatch.setattr(rearimpact.studies.sweep, "run_study", run_study)
    out, expected = _bad_target(kind, tmp_path)
    study = write_study(tmp_path, "[10.0]", '[[metrics]]\nchannel = "neck_rotation_deg"\n')
    assert main(["sweep", str(study), "--out", str(out)]) == 2
    line = one_error_line(capsys)
    assert f"--out {out}" in line and expected in line


@pytest.fixture
def saved(tmp_path) -> Path:
    out = tmp_path / "run"
    synthetic(duration=0.05).save(out)
    return out


@pytest.mark.parametrize("kind", KINDS)
def test_export_refuses_a_bad_target(kind, saved, tmp_path, capsys):
    target, expected = _bad_target(kind, tmp_path)
    assert main(["export", str(saved), "--iso-mme", str(target)]) == 2
    line = one_error_line(capsys)
    assert f"--iso-mme {target}" in line and expected in line


def test_export_refuses_a_folder_with_a_file_of_the_user_up_front(saved, tmp_path, capsys):
    target = tmp_path / "iso"
    target.mkdir()
    (target / "report.docx").write_text("the user's")
    assert main(["export", str(saved), "--iso-mme", str(target)]) == 2
    line = one_error_line(capsys)
    assert f"--iso-mme {target}: holds report.docx, not written by rearimpact" in line
    assert [p.name for p in target.iterdir()] == ["report.docx"]


def test_export_again_replaces_the_earlier_export(saved, tmp_path, capsys):
    target = tmp_path / "iso"
    assert main(["export", str(saved), "--iso-mme", str(target)]) == 0
    first = sorted(p.relative_to(target) for p in target.rglob("*"))
    assert main(["export", str(saved), "--iso-mme", str(target)]) == 0
    assert sorted(p.relative_to(target) for p in target.rglob("*")) == first
    assert not list(tmp_path.glob(".rearimpact-*"))


def test_export_into_an_empty_directory(saved, tmp_path):
    target = tmp_path / "iso"
    target.mkdir()
    write_iso_mme(synthetic(duration=0.05), target)
    assert len(read_iso_mme(target).channels) == 15


def test_a_nan_channel_leaves_nothing_behind(tmp_path):
    result = with_sample(synthetic(duration=0.05), "lumbar_fz_N", 7, np.nan)
    target = tmp_path / "iso"
    with pytest.raises(ChannelError, match="lumbar_fz_N has non-finite samples"):
        write_iso_mme(result, target)
    assert list(tmp_path.iterdir()) == []


@pytest.fixture
def no_scene(monkeypatch):
    def build_scene(*args, **kwargs):
        raise AssertionError("built the scene although --html is bad")

    monkeypatch.setattr(playback, "build_scene", build_scene)


@pytest.mark.parametrize("kind", ("a directory", "a path under a file", "a read-only location"))
def test_view_html_refuses_a_bad_path(kind, saved, tmp_path, capsys, no_scene):
    if kind == "a directory":
        page, expected = tmp_path, "is a directory; allowed: a file name"
    else:
        page, expected = _bad_target(kind, tmp_path)
        page = page / "page.html" if kind == "a read-only location" else page
    assert main(["view", str(saved), "--html", str(page)]) == 2
    line = one_error_line(capsys)
    assert f"--html {page}" in line and expected in line
