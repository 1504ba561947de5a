"""Child processes exit when their parent is SIGKILLed: reproduce's and calibrate's workers,
and the Meshcat server of ``rearimpact view``.

A plain ProcessPoolExecutor's workers outlive a killed parent, take the queued runs and
then block forever (about 220 MB each); :func:`rearimpact.studies.pool.process_pool` workers poll
their parent. The sweep's own test is in test_sweep_reliability.py.
"""

from __future__ import annotations

import signal
import subprocess
import sys
from pathlib import Path

import pytest
from helpers.processes import children, expect_workers_to_exit, wait_for

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc")
@pytest.mark.parametrize(
    "command",
    [
        ["reproduce", "--scenarios", str(ROOT / "scenarios"), "--workers", "2"],
        ["calibrate", "--scenarios", str(ROOT / "scenarios"), "--workers", "2"],
    ],
)
def test_workers_exit_when_the_parent_is_killed(tmp_path, command):
    process = subprocess.Popen(
        [sys.executable, "-m", "rearimpact.cli", *command, "--out", str(tmp_path / "out")],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        wait_for(lambda: len(children(process.pid)) == 2, 120, "two worker processes")
        workers = children(process.pid)
    finally:
        process.send_signal(signal.SIGKILL)
        process.wait()
    expect_workers_to_exit(workers)


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc")
def test_the_viewer_server_exits_when_view_is_killed(tmp_path):
    pytest.importorskip("meshcat")
    from helpers.cli import SHORT, write

    from rearimpact.config.scenario import load_scenario
    from rearimpact.engine.simulation import simulate

    simulate(load_scenario(write(tmp_path, SHORT))).save(tmp_path / "res")
    process = subprocess.Popen(
        [sys.executable, "-m", "rearimpact.cli", "view", str(tmp_path / "res")],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
    )
    try:
        # the server is serving once view prints its address (the scene has been sent)
        assert any(line.startswith("http") for line in process.stdout)
        server = children(process.pid)
        assert len(server) == 1
    finally:
        process.send_signal(signal.SIGKILL)
        process.wait()
        process.stdout.close()
    expect_workers_to_exit(server)
