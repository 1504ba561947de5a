"""Sweeps that are interrupted, overlap or lose their workers end cleanly, in one line.

Real short runs of scenarios/headrest_22deg.toml (no settling) through the ``rearimpact``
command line, most in a subprocess so that they can be killed. Waits poll with generous
deadlines (the machine is shared); no test asserts a wall-clock time.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from helpers.cli import error_line
from helpers.processes import children, expect_workers_to_exit, wait_for

import rearimpact.studies.executors
from rearimpact.cli import main
from rearimpact.outputs import MANIFEST
from rearimpact.studies.dir_lock import LOCK_FILE, locked
from rearimpact.studies.results_table import TABLE, read_table

ROOT = Path(__file__).resolve().parents[1]
BASE = ROOT / "scenarios" / "headrest_22deg.toml"
METRIC = '[[metrics]]\nchannel = "head_chest_rotation_deg"\n'


def write_study(tmp_path: Path, fixed: str, parameters: str, metrics: str = METRIC) -> Path:
    path = tmp_path / "study.toml"
    path.write_text(
        f'name = "r"\nbase = "{BASE.as_posix()}"\n[fixed]\n'
        f'"simulation.settle_time" = 0.0\n"simulation.output_interval" = 1e-3\n'
        f'{fixed}[design]\ntype = "grid"\n[design.parameters]\n{parameters}'
        f"{metrics}"
    )
    return path


SHORT = '"simulation.duration" = 0.005\n'
TWO = '"seat.backset" = [0.1, 0.14]\n'
SLOW = '"simulation.duration" = 0.1\n"integrator.step" = 2e-5\n'
"""A case of a second or two: 5000 RK4 steps."""


def sweep_process(study: Path, out: Path, *options: str) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.Popen(
        [sys.executable, "-m", "rearimpact.cli", "sweep", str(study), "--out", str(out), *options],
        env=env,
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def test_second_sweep_on_a_locked_directory_exits_2_naming_the_holder(tmp_path):
    study = write_study(tmp_path, SHORT, TWO)
    out = tmp_path / "out"
    with locked(out):  # this test process is the first sweep
        second = sweep_process(study, out, "--workers", "1", "--resume")
        _, err = second.communicate(timeout=300)
        assert second.returncode == 2, err
        line = error_line(err)
        assert (
            f"{out}: in use by another sweep (pid {os.getpid()} on "
            f"{socket.gethostname()} since " in line
        )
        assert not (out / TABLE).exists()
    assert not (out / LOCK_FILE).exists()
    # the lock is gone with its holder: the same sweep now runs, and leaves no lock file
    assert main(["sweep", str(study), "--out", str(out), "--workers", "1"]) == 0
    assert sorted(p.name for p in out.iterdir()) == [MANIFEST, TABLE]


EIGHT = '"seat.backset" = [0.1, 0.11, 0.12, 0.13, 0.14, 0.15, 0.16, 0.17]\n'


def test_sweep_running_on_out_refuses_another_and_its_lock_dies_with_it(tmp_path, capsys):
    study = write_study(tmp_path, SLOW, EIGHT)
    out = tmp_path / "out"
    first = sweep_process(study, out, "--workers", "1")
    try:
        wait_for(lambda: (out / TABLE).exists(), 300, "the first sweep's table")
        assert (out / LOCK_FILE).read_text().startswith(f"pid {first.pid} on ")
        # the second sweep needs a few seconds to start; the first has 8 cases of 1-2 s
        assert main(["sweep", str(study), "--out", str(out), "--workers", "1", "--resume"]) == 2
        line = error_line(capsys.readouterr().err)
        assert f"{out}: in use by another sweep (pid {first.pid} on " in line, line
        assert first.poll() is None, "the first sweep ended before the second was refused"
    finally:
        first.kill()
        first.wait()
    # resume after SIGKILL: every case once, sorted
    assert main(["sweep", str(study), "--out", str(out), "--workers", "1", "--resume"]) == 0
    columns, rows = read_table(out / TABLE)
    assert [row[0] for row in rows] == [f"case_{i:04d}" for i in range(8)]
    assert all(row[columns.index("status")] == "ok" for row in rows)


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc")
def test_workers_of_a_killed_sweep_exit_and_write_nothing_more(tmp_path):
    study = write_study(tmp_path, SLOW, EIGHT)
    out = tmp_path / "out"
    sweep = sweep_process(study, out, "--workers", "2", "--save-results")
    try:
        wait_for(
            lambda: (out / TABLE).exists() and len(read_table(out / TABLE)[1]) >= 1,
            300,
            "the first finished case",
        )
        workers = children(sweep.pid)
        assert len(workers) == 2, workers
    finally:
        sweep.send_signal(signal.SIGKILL)
        sweep.wait()
    expect_workers_to_exit(workers)
    written = sorted((out / "cases").iterdir()) if (out / "cases").exists() else []
    time.sleep(3.0)  # a worker left running would finish a 1-2 s case by now
    assert (sorted((out / "cases").iterdir()) if (out / "cases").exists() else []) == written
    assert len(written) < 8


def test_malformed_scheduler_address_is_one_line_before_anything_runs(tmp_path, capsys):
    study = write_study(tmp_path, SHORT, TWO)
    for address in ("not a url", "tcp://[::1"):
        out = tmp_path / "out"
        assert main(["sweep", str(study), "--out", str(out), "--scheduler", address]) == 2
        line = error_line(capsys.readouterr().err)
        assert f"--scheduler {address!r}: " in line and "allowed: an address such as" in line
        assert not out.exists()


def test_dask_sweep_whose_only_worker_dies_ends_with_one_line(tmp_path, capsys, monkeypatch):
    distributed = pytest.importorskip("distributed")
    monkeypatch.setattr(rearimpact.studies.executors, "LOST_WORKER_GRACE", 3.0)
    study = write_study(tmp_path, SLOW, TWO)
    out = tmp_path / "out"
    with (
        distributed.LocalCluster(
            n_workers=0, host="127.0.0.1", dashboard_address=None, processes=True
        ) as cluster,
        distributed.Client(cluster.scheduler_address) as client,
    ):
        env = {**os.environ, "PYTHONPATH": str(ROOT)}
        worker = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "distributed.cli.dask_worker",
                cluster.scheduler_address,
                "--no-nanny",
                "--nthreads",
                "1",
                "--no-dashboard",
            ],
            env=env,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        try:
            client.wait_for_workers(1, timeout=120)
            status: list[int] = []
            thread = threading.Thread(
                daemon=True,
                target=lambda: status.append(
                    main(
                        [
                            "sweep",
                            str(study),
                            "--out",
                            str(out),
                            "--scheduler",
                            cluster.scheduler_address,
                        ]
                    )
                ),
            )
            thread.start()
            wait_for(lambda: any(client.processing().values()), 300, "a case on the worker")
        finally:
            worker.kill()
            worker.wait()
        # the grace (3 s), polling and the scheduler noticing the lost connection
        thread.join(timeout=120)
        assert not thread.is_alive(), "the sweep hangs after its only worker died"
    assert status == [2]
    line = error_line(capsys.readouterr().err)
    assert "has had no worker for 3 s" in line and "run again with --resume" in line
    assert read_table(out / TABLE)[1] == []


def test_unusable_out_is_one_line_before_any_case(tmp_path, capsys):
    study = write_study(tmp_path, SHORT, TWO)
    afile = tmp_path / "afile"
    afile.write_text("not a directory")
    for out in (afile, afile / "out"):
        assert main(["sweep", str(study), "--out", str(out), "--workers", "1"]) == 2
        line = error_line(capsys.readouterr().err)
        assert line.startswith(f"rearimpact: error: --out {out}: "), line
        assert "allowed: a directory or a path that can be created" in line, line
    assert afile.read_text() == "not a directory"


def test_resuming_a_table_that_is_a_directory_is_one_line(tmp_path, capsys):
    study = write_study(tmp_path, SHORT, TWO)
    out = tmp_path / "out"
    (out / TABLE).mkdir(parents=True)
    assert main(["sweep", str(study), "--out", str(out), "--workers", "1", "--resume"]) == 2
    line = error_line(capsys.readouterr().err)
    assert f"{out / TABLE}: is a directory; allowed: a file name" in line, line
