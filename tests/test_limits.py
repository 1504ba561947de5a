"""Limits that hold: a sweep warns when its design would take hours at its measured rate.

(The memory of a run at the longest allowed duration is measured by
benchmarks/bench_memory.py, too slow for the suite.)
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import pytest
from helpers.studies import write_study

import rearimpact.studies.sweep
from rearimpact.config.study import load_study
from rearimpact.studies.sweep import LONG_DESIGN, long_design_line, parallel_cases, run_sweep


def test_a_design_within_the_limit_is_not_warned_about():
    # 100 cases of 200 s on 8 workers: 13 rounds, 2600 s < 3 h
    assert long_design_line(200.0, 100, 8) is None


def test_a_design_beyond_the_limit_is_warned_about_with_its_estimate():
    # 1000 cases of 60 s on 4 workers: 250 rounds, 15000 s = 4.2 h
    assert long_design_line(60.0, 1000, 4) == (
        "rearimpact: warning: at the rate of the first case (60.0 s, 4 at a time) the 1000 "
        "cases take about 4.2 h; Ctrl-C stops the sweep and --resume continues it")
    assert LONG_DESIGN == 3 * 3600.0


def test_the_estimate_counts_whole_rounds_of_workers():
    # 9 cases on 4 workers take 3 rounds, not 2.25
    line = long_design_line(LONG_DESIGN / 2.5, 9, 4)
    assert line is not None and "about 3.6 h" in line


def test_a_sweep_warns_once_after_its_first_case(tmp_path, fake, monkeypatch, capsys):
    monkeypatch.setattr(rearimpact.studies.sweep, "LONG_DESIGN", 0.0)
    study = load_study(write_study(tmp_path, "[9.0, 20.0]", '[[metrics]]\nchannel = "fake_deg"\n'))
    with ThreadPoolExecutor(2) as pool:
        assert parallel_cases(pool) == 2
        run_sweep(study, tmp_path / "out", pool)
    warnings = [line for line in capsys.readouterr().err.splitlines()
                if line.startswith("rearimpact: warning: at the rate of the first case")]
    assert len(warnings) == 1
    assert "2 at a time) the 4 cases take about" in warnings[0]


@pytest.mark.parametrize("workers", [1, 3])
def test_parallel_cases_of_a_local_pool_are_its_workers(workers):
    from rearimpact.studies.sweep import local_executor

    with local_executor(workers) as pool:
        assert parallel_cases(pool) == workers


def test_the_csv_written_a_chunk_at_a_time_holds_every_number(tmp_path, monkeypatch):
    """channels.csv is formatted CSV_CHUNK rows at a time (its text is several times the
    arrays: whole, it took 120 MB per simulated second); rows across chunk boundaries
    read back exactly."""
    import csv

    import numpy as np
    from helpers.results import synthetic

    import rearimpact.results.result as result_module

    monkeypatch.setattr(result_module, "CSV_CHUNK", 7)
    result = synthetic(duration=0.05)
    result.write_csv(tmp_path / "channels.csv")
    with (tmp_path / "channels.csv").open(newline="") as handle:
        rows = list(csv.reader(handle))
    header, values = rows[0], np.array(rows[1:], dtype=float)
    assert len(values) == len(result.time)
    np.testing.assert_array_equal(values[:, 0], result.time)
    for name, column in result.channels.items():
        np.testing.assert_array_equal(values[:, header.index(name)], column)
