"""Warnings raised in sweep workers reach the user once each, one line, with no source path.

Each case runs in a worker process; a warning there (numpy's divide by zero, SALib's,
Dask's) was printed by that process with its source path and line (``/.../x.py:12:
RuntimeWarning: ...``), once per worker, before the sweep's summary or one-line error.
The script below runs ``rearimpact sweep`` on two local workers with ``simulate`` replaced
by one that raises a numpy RuntimeWarning and a UserWarning in every case in a worker (the
workers are forked, so they run the replacement); before, forked from the CLI's warning
collection, the workers dropped them (and printed them with paths under spawn).
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

from helpers.studies import write_study

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = """
import multiprocessing, sys, warnings
import numpy as np
import rearimpact.engine.simulation
from helpers.studies import FakeResult

def simulate(scenario):
    if multiprocessing.parent_process() is not None:  # in the workers, not in the probe
        np.float64(1.0) / np.float64(0.0)
        warnings.warn("a library's warning", UserWarning)
    if scenario.seat.backset > 0.05:
        raise rearimpact.exceptions.SimulationError("integration diverged at t = 0.01 s")
    return FakeResult(scenario)

rearimpact.engine.simulation.simulate = simulate
from rearimpact.cli import main
sys.exit(main(["sweep", sys.argv[1], "--out", sys.argv[2], "--workers", "2"]))
"""
SOURCE_LINE = re.compile(r"\.py:\d+: \w*Warning")


def test_worker_warnings_are_one_line_each_without_source_paths(tmp_path):
    study = write_study(tmp_path, "[9.0, 20.0]", '[[metrics]]\nchannel = "fake_deg"\n')
    done = subprocess.run(
        [sys.executable, "-c", SCRIPT, str(study), str(tmp_path / "out")],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=300,
        env={
            "PYTHONPATH": f"{ROOT}:{ROOT / 'tests'}",
            "PATH": "/usr/bin:/bin",
            "REARIMPACT_CACHE_DIR": "off",
        },
    )
    assert done.returncode == 1, done.stderr  # two cases failed
    assert not SOURCE_LINE.search(done.stderr), done.stderr
    assert "Traceback" not in done.stderr
    warned = [line for line in done.stderr.splitlines() if "warning" in line.lower()]
    assert warned == [
        "rearimpact: warning: divide by zero encountered in scalar divide",
        "rearimpact: warning: a library's warning",
    ], done.stderr
