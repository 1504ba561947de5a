"""The output rule (:mod:`rearimpact.outputs`) through every command that writes.

Each test is one of the experiments of issue 27 (or a variant): a command is pointed at a
folder or file holding the user's data, or at one of its own inputs, and must refuse with
one line and exit 2 before the long work, leaving every byte as it was. The commands'
own earlier outputs, by contrast, are replaced. Each test fails on the code before the
rule: there a file named ``result.npz`` was the only sign of a result folder, and outputs
were never compared with inputs.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from helpers.cli import SHORT, one_error_line, write
from helpers.results import synthetic

import rearimpact.engine.simulation
import rearimpact.paper.calibration
import rearimpact.paper.reproduce
from rearimpact import outputs
from rearimpact.cli import main
from rearimpact.exceptions import OutputError, RearImpactError
from rearimpact.io import playback
from rearimpact.results.result import Result

ROOT = Path(__file__).resolve().parents[1]
URDF = ROOT / "urdf" / "occupant_50m.urdf"


def snapshot(folder: Path) -> dict[str, bytes | None]:
    """Every entry under ``folder`` and the bytes of each file (None for a folder)."""
    return {
        str(p.relative_to(folder)): (p.read_bytes() if p.is_file() else None)
        for p in sorted(folder.rglob("*"))
    }


@pytest.fixture
def users_folder(tmp_path) -> Path:
    """A folder of the user's: files, a sub-folder, and an empty file named result.npz."""
    folder = tmp_path / "work"
    (folder / "thesis").mkdir(parents=True)
    (folder / "thesis" / "chapter1.tex").write_text("months of work")
    (folder / "data.csv").write_text("1,2,3\n")
    (folder / "result.npz").write_bytes(b"")
    return folder


@pytest.fixture
def saved(tmp_path) -> Path:
    out = tmp_path / "res"
    synthetic(duration=0.05).save(out)
    return out


def test_run_out_dot_in_a_users_folder_is_refused(
    users_folder, tmp_path, monkeypatch, capsys, no_simulation
):
    scenario = write(tmp_path, SHORT)
    before = snapshot(users_folder)
    monkeypatch.chdir(users_folder)
    assert main(["run", str(scenario), "--out", "."]) == 2
    line = one_error_line(capsys)
    assert "not written by rearimpact" in line and "data.csv" in line
    assert snapshot(users_folder) == before


def test_run_out_dot_beside_its_scenario_is_refused(tmp_path, monkeypatch, capsys, no_simulation):
    folder = tmp_path / "study"
    folder.mkdir()
    scenario = write(folder, SHORT)
    monkeypatch.chdir(folder)
    assert main(["run", "scenario.toml", "--out", "."]) == 2
    assert f"contains the input {scenario}" in one_error_line(capsys)
    assert [p.name for p in folder.iterdir()] == ["scenario.toml"]


def test_a_result_folder_the_user_added_a_file_to_is_not_replaced(
    saved, tmp_path, capsys, no_simulation
):
    (saved / "my_notes.txt").write_text("keep me")
    before = snapshot(saved)
    assert main(["run", str(write(tmp_path, SHORT)), "--out", str(saved)]) == 2
    assert "holds my_notes.txt, not written by rearimpact" in one_error_line(capsys)
    assert snapshot(saved) == before


def test_a_result_npz_of_the_users_own_is_never_replaced(tmp_path):
    folder = tmp_path / "theirs"
    folder.mkdir()
    (folder / "result.npz").write_bytes(b"")
    with pytest.raises(OutputError, match="holds result.npz, not written by rearimpact"):
        synthetic(duration=0.05).save(folder)
    assert snapshot(folder) == {"result.npz": b""}


def test_view_html_onto_its_own_result_is_refused(saved, capsys):
    target = saved / "result.npz"
    before = snapshot(saved)
    assert main(["view", str(saved), "--html", str(target)]) == 2
    assert f"lies inside the input {saved}" in one_error_line(capsys)
    assert snapshot(saved) == before
    Result.load(saved)


def test_view_html_never_overwrites_a_file_rearimpact_did_not_write(saved, tmp_path, capsys):
    page = tmp_path / "index.html"
    page.write_text("<p>the user's page</p>")
    assert main(["view", str(saved), "--html", str(page)]) == 2
    assert "is an existing file not written by rearimpact" in one_error_line(capsys)
    assert page.read_text() == "<p>the user's page</p>"


def test_write_html_twice_replaces_its_own_page(tmp_path, monkeypatch):
    monkeypatch.setattr(playback, "html", lambda scene: f"<!DOCTYPE html>{scene}")
    page = tmp_path / "pages" / "run.html"
    playback.write_html("first", page)
    playback.write_html("second", page)
    assert page.read_text() == "<!DOCTYPE html>second"


def test_scale_onto_its_source_is_refused(tmp_path, capsys):
    source = tmp_path / "occ.urdf"
    source.write_bytes(URDF.read_bytes())
    before = snapshot(tmp_path)
    assert (
        main(
            ["scale", "--stature", "1.6", "--mass", "60", "--from", str(source), "-o", str(source)]
        )
        == 2
    )
    assert f"is the input {source}" in one_error_line(capsys)
    assert snapshot(tmp_path) == before


def test_scale_never_overwrites_a_urdf_of_the_user(tmp_path, capsys):
    mine = tmp_path / "mine.urdf"
    mine.write_text("<robot name='mine'/>")
    assert main(["scale", "--stature", "1.6", "--mass", "60", "-o", str(mine)]) == 2
    assert "not written by rearimpact" in one_error_line(capsys)
    assert mine.read_text() == "<robot name='mine'/>"
    assert not (tmp_path / "mine.joints.toml").exists()


def test_scale_again_replaces_its_own_files(tmp_path, capsys):
    out = tmp_path / "small.urdf"
    assert main(["scale", "--stature", "1.6", "--mass", "60", "-o", str(out)]) == 0
    assert main(["scale", "--stature", "1.5", "--mass", "50", "-o", str(out)]) == 0
    assert "1.500" in capsys.readouterr().out


def test_export_into_its_result_folder_is_refused(saved, capsys):
    before = snapshot(saved)
    assert main(["export", str(saved), "--iso-mme", str(saved / "iso")]) == 2
    assert f"lies inside the input {saved}" in one_error_line(capsys)
    assert snapshot(saved) == before


@pytest.mark.parametrize(
    "scenarios", [["--scenarios", str(ROOT / "scenarios")], []], ids=["given", "shipped"]
)
def test_calibrate_refuses_a_users_file_before_any_run(tmp_path, monkeypatch, capsys, scenarios):
    """Also with the shipped scenarios (no --scenarios), which once gave a TypeError."""

    def calibrate(*args, **kwargs):
        raise AssertionError("calibrated although --out holds a file of the user")

    monkeypatch.setattr(rearimpact.paper.calibration, "calibrate", calibrate)
    out = tmp_path / "cal"
    out.mkdir()
    (out / "calibration.toml").write_text("# my own notes")
    assert main(["calibrate", "--out", str(out), *scenarios]) == 2
    assert "calibration.toml: is an existing file not written by rearimpact" in one_error_line(
        capsys
    )
    assert (out / "calibration.toml").read_text() == "# my own notes"


def test_reproduce_refuses_a_users_file_before_any_run(tmp_path, monkeypatch, capsys):
    def run_all(*args, **kwargs):
        raise AssertionError("ran although --out holds a file of the user")

    monkeypatch.setattr(rearimpact.paper.reproduce, "run_all", run_all)
    out = tmp_path / "rep"
    out.mkdir()
    (out / "summary.md").write_text("# my summary")
    assert (
        main(
            [
                "reproduce",
                "--out",
                str(out),
                "--scenarios",
                str(ROOT / "scenarios"),
                "--validation",
                str(tmp_path / "none"),
            ]
        )
        == 2
    )
    assert "summary.md: is an existing file not written by rearimpact" in one_error_line(capsys)
    assert (out / "summary.md").read_text() == "# my summary"


def test_reproduce_into_its_scenario_folder_is_refused(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(rearimpact.paper.reproduce, "run_all", None)
    scenarios = tmp_path / "scenarios"
    scenarios.mkdir()
    assert (
        main(
            [
                "reproduce",
                "--out",
                str(scenarios / "out"),
                "--scenarios",
                str(scenarios),
                "--validation",
                str(tmp_path / "none"),
            ]
        )
        == 2
    )
    assert f"lies inside the input {scenarios}" in one_error_line(capsys)


def test_an_html_file_saved_as_result_npz_is_not_advised_to_be_unpickled(saved, capsys):
    (saved / "result.npz").write_text("<!DOCTYPE html><html></html>")
    assert main(["assess", str(saved)]) == 2
    line = one_error_line(capsys)
    assert "not a readable result file" in line
    assert "pickle" not in line


def test_write_file_replaces_only_files_its_folder_lists(tmp_path):
    path = tmp_path / "table.csv"
    outputs.write_text(path, "first")
    outputs.write_text(path, "second")
    assert path.read_text() == "second"
    other = tmp_path / "other.csv"
    other.write_text("the user's")
    with pytest.raises(OutputError, match="not written by rearimpact"):
        outputs.write_text(other, "ours")
    assert other.read_text() == "the user's"
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        ".rearimpact-written",
        "other.csv",
        "table.csv",
    ]


def test_a_failing_writer_leaves_the_file_and_folder_as_they_were(tmp_path):
    path = tmp_path / "table.csv"
    outputs.write_text(path, "first")
    before = snapshot(tmp_path)

    def fail(staged: Path) -> None:
        staged.write_text("half")
        raise OSError(28, "No space left on device")

    with pytest.raises(OutputError, match="writing failed"):
        outputs.write_file(path, fail)
    assert snapshot(tmp_path) == before


STAGER = """
import sys, time
from pathlib import Path
from rearimpact import outputs
from rearimpact.io import playback
with outputs._staging(Path(sys.argv[1]), "res") as staging:
    (staging / "result.npz").write_bytes(b"x" * 1000)
    print(staging, flush=True)
    time.sleep(60)
"""


def _start_stager(folder: Path) -> tuple[subprocess.Popen, Path]:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    process = subprocess.Popen(
        [sys.executable, "-c", STAGER, str(folder)], env=env, stdout=subprocess.PIPE, text=True
    )
    return process, Path(process.stdout.readline().strip())


def test_staging_of_a_killed_save_is_removed_and_a_live_one_kept(tmp_path):
    killed, stale = _start_stager(tmp_path)
    live, running = _start_stager(tmp_path)
    try:
        killed.send_signal(signal.SIGKILL)
        killed.wait(10)
        assert stale.is_dir()
        not_ours = tmp_path / ".rearimpact-something-of-the-user"
        not_ours.mkdir()
        assert outputs.remove_stale_staging(tmp_path) == [stale]
        assert not stale.exists() and not stale.with_name(stale.name + ".owner").exists()
        assert running.is_dir() and not_ours.is_dir()
    finally:
        live.kill()
        live.wait(10)
        killed.stdout.close()
        live.stdout.close()


def test_a_later_save_removes_the_staging_of_a_killed_one(tmp_path):
    killed, stale = _start_stager(tmp_path)
    killed.send_signal(signal.SIGKILL)
    killed.wait(10)
    killed.stdout.close()
    deadline = time.monotonic() + 5
    while not stale.is_dir() and time.monotonic() < deadline:
        time.sleep(0.05)
    synthetic(duration=0.05).save(tmp_path / "res")
    assert not stale.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["res"]


def test_a_resumed_sweep_removes_the_staging_of_a_killed_case_save(tmp_path, fake):
    from concurrent.futures import ThreadPoolExecutor

    from helpers.studies import write_study

    from rearimpact.config.study import load_study
    from rearimpact.studies.sweep import run_sweep

    study = load_study(write_study(tmp_path, "[9.0]", '[[metrics]]\nchannel = "fake_deg"\n'))
    out = tmp_path / "out"
    with ThreadPoolExecutor(1) as pool:
        run_sweep(study, out, pool)
    (out / "cases").mkdir()
    killed, stale = _start_stager(out / "cases")
    killed.send_signal(signal.SIGKILL)
    killed.wait(10)
    killed.stdout.close()
    with ThreadPoolExecutor(1) as pool:
        run_sweep(study, out, pool, resume=True)
    assert not stale.exists()
    assert list((out / "cases").iterdir()) == []


def _aged(folder: Path, seconds: float) -> Path:
    """Set the times of ``folder`` and everything in it ``seconds`` into the past."""
    then = time.time() - seconds
    for path in (*folder.rglob("*"), folder):
        os.utime(path, (then, then), follow_symlinks=False)
    return folder


def test_an_old_staging_folder_without_owner_file_is_removed_once_old_enough(tmp_path):
    """Versions before the owner lock left ``.rearimpact-res-<hex>`` folders with no owner
    file; the cleanup before the fix looked only at owner files, so they stayed forever."""
    old = tmp_path / ".rearimpact-res-0a1b2c3d"
    (old / "sub").mkdir(parents=True)
    (old / "sub" / "result.npz").write_bytes(b"x" * 100)
    _aged(old, outputs.ORPHAN_AGE + 60)
    recent = tmp_path / ".rearimpact-case_003-deadbeef"
    recent.mkdir()
    (recent / "result.npz").write_bytes(b"x")
    _aged(recent, outputs.ORPHAN_AGE + 60)
    (recent / "result.npz").write_bytes(b"still being written")
    users = [
        tmp_path / name
        for name in (".rearimpact-notes", ".rearimpact-res-0A1B2C3D", ".rearimpact-res-0a1b2c3")
    ]
    for folder in users:
        folder.mkdir()
        _aged(folder, outputs.ORPHAN_AGE + 60)
    link = tmp_path / ".rearimpact-res-11111111"
    link.symlink_to(users[0])
    assert outputs.remove_stale_staging(tmp_path) == [old]
    assert not old.exists()
    assert recent.is_dir() and link.is_symlink() and all(f.is_dir() for f in users)


def test_an_old_staging_folder_with_a_held_owner_lock_is_kept(tmp_path):
    live, running = _start_stager(tmp_path)
    try:
        _aged(running, outputs.ORPHAN_AGE + 60)
        assert outputs.remove_stale_staging(tmp_path) == []
        assert running.is_dir()
    finally:
        live.kill()
        live.wait(10)
        live.stdout.close()


def test_a_lock_file_that_is_a_link_is_never_written_through(tmp_path, capsys):
    """Fuzzing files left in an output folder: ``.rearimpact.lock`` as a link to another
    file made the sweep truncate and write that file (run as root, a link to /etc/passwd
    replaced the system's user table with 'pid ... on ... since ...')."""
    from rearimpact.studies.dir_lock import LOCK_FILE, locked

    victim = tmp_path / "precious.txt"
    victim.write_text("the user's own text\n")
    out = tmp_path / "out"
    out.mkdir()
    (out / LOCK_FILE).symlink_to(victim)
    with pytest.raises(
        RearImpactError,
        match=r"\.rearimpact\.lock is not the lock file "
        r"rearimpact makes \(a link or not a regular file\), so it is never "
        r"written; allowed: a directory without it",
    ):
        with locked(out):
            pass
    assert victim.read_text() == "the user's own text\n"
    assert (out / LOCK_FILE).is_symlink()


def test_a_manifest_that_is_a_link_is_neither_trusted_nor_written_through(tmp_path):
    """``.rearimpact-written`` as a link: writing a file into the folder appended its name
    to the link's target."""
    victim = tmp_path / "precious.txt"
    victim.write_text(f"{outputs.MANIFEST_HEADER}\nnotes.txt\n")
    folder = tmp_path / "out"
    folder.mkdir()
    (folder / outputs.MANIFEST).symlink_to(victim)
    (folder / "notes.txt").write_text("mine")
    with pytest.raises(OutputError, match="is an existing file not written by rearimpact"):
        outputs.write_text(folder / "notes.txt", "replaced")  # the link's list is not proof
    with pytest.raises(OutputError, match="cannot record what rearimpact wrote here"):
        outputs.write_text(folder / "new.txt", "x")
    assert victim.read_text() == f"{outputs.MANIFEST_HEADER}\nnotes.txt\n"
    assert (folder / "notes.txt").read_text() == "mine" and not (folder / "new.txt").exists()
