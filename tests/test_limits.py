"""Limits that hold: a sweep warns when its design would take hours at its measured rate,
and a case whose worker hangs is recorded as failed instead of stalling the sweep.

(The memory of a run at the longest allowed duration is measured by
benchmarks/bench_memory.py, too slow for the suite.)
"""

from __future__ import annotations

import statistics
import time
from concurrent.futures import Executor, Future, ThreadPoolExecutor

import pytest
from helpers.studies import ROOT, rows, write_study

from rearimpact.config.study import load_study
from rearimpact.studies import case_time, executors, sweep
from rearimpact.studies.case_run import CaseOutcome
from rearimpact.studies.case_time import LONG_DESIGN, long_design_line
from rearimpact.studies.executors import parallel_cases
from rearimpact.studies.sweep import run_sweep


def test_a_design_within_the_limit_is_not_warned_about():
    # 100 cases of 200 s on 8 workers: 13 rounds, 2600 s < 3 h
    assert long_design_line(200.0, 100, 8) is None


def test_a_design_beyond_the_limit_is_warned_about_with_its_estimate():
    # 1000 cases of 60 s on 4 workers: 250 rounds, 15000 s = 4.2 h
    assert long_design_line(60.0, 1000, 4) == (
        "rearimpact: warning: at the rate of the first case (60.0 s a case, 4 at a time) the "
        "1000 cases take about 4.2 h; Ctrl-C stops the sweep and --resume continues it"
    )
    assert LONG_DESIGN == 3 * 3600.0


def test_the_estimate_counts_whole_rounds_of_workers():
    # 9 cases on 4 workers take 3 rounds, not 2.25
    line = long_design_line(LONG_DESIGN / 2.5, 9, 4)
    assert line is not None and "about 3.6 h" in line


def test_a_sweep_warns_once_after_its_first_case(tmp_path, fake, monkeypatch, capsys):
    monkeypatch.setattr(case_time, "LONG_DESIGN", 0.0)
    study = load_study(write_study(tmp_path, "[9.0, 20.0]", '[[metrics]]\nchannel = "fake_deg"\n'))
    with ThreadPoolExecutor(2) as pool:
        assert parallel_cases(pool) == 2
        run_sweep(study, tmp_path / "out", pool)
    warnings = [
        line
        for line in capsys.readouterr().err.splitlines()
        if line.startswith("rearimpact: warning: at the rate of the first case")
    ]
    assert len(warnings) == 1
    assert "2 at a time) the 4 cases take about" in warnings[0]


@pytest.mark.parametrize("workers", [1, 3])
def test_parallel_cases_of_a_local_pool_are_its_workers(workers):
    from rearimpact.studies.executors import local_executor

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


def test_a_stored_rate_warns_before_the_first_case(tmp_path, fake, monkeypatch, capsys):
    """Before, the warning came only once the first case was in."""
    monkeypatch.setattr(case_time, "LONG_DESIGN", 0.0)
    path = write_study(tmp_path, "[9.0, 20.0]", '[[metrics]]\nchannel = "fake_deg"\n')
    case_time.store_rate(path, 250.0)  # [s/s]: 0.04 s simulated per case -> 10 s a case
    study = load_study(path)
    seen_before_first_case = []

    def on_case(case, outcome):
        if not seen_before_first_case:
            seen_before_first_case.append(capsys.readouterr().err)

    with ThreadPoolExecutor(2) as pool:
        run_sweep(study, tmp_path / "out", pool, on_case=on_case)
    assert (
        "rearimpact: warning: at the rate of an earlier sweep of this study (10.0 s a "
        "case, 2 at a time) the 4 cases take about 0.0 h"
    ) in seen_before_first_case[0]
    assert "rate of the first case" not in seen_before_first_case[0] + capsys.readouterr().err


def test_a_sweep_stores_its_measured_rate(tmp_path, fake):  # noqa: F811
    path = write_study(tmp_path, "[9.0]", '[[metrics]]\nchannel = "fake_deg"\n')
    with ThreadPoolExecutor(1) as pool:
        run_sweep(load_study(path), tmp_path / "out", pool)
    walls = [float(r["wall_s"]) for r in rows(tmp_path / "out")]
    # the median wall per 0.04 s simulated (20 ms settling + 20 ms); wall_s has 3 decimals
    assert case_time.stored_rate(path) == pytest.approx(
        statistics.median(walls) / 0.04, abs=0.0005 / 0.04
    )


class HangingExecutor(Executor):
    """Runs every case at once in the calling thread, except case 0, whose future never
    completes: a worker that is alive (its future is not failed) but never answers."""

    def submit(self, fn, /, *args, **kwargs):
        future = Future()
        if args[0].index != 0:
            future.set_result(fn(*args, **kwargs))
        return future


@pytest.fixture
def quick_hang(monkeypatch):
    """A hung case is declared after 0.3 s without a finished case (not minutes)."""
    monkeypatch.setattr(case_time, "HUNG_MINIMUM", 0.3)
    monkeypatch.setattr(sweep, "POLL_INTERVAL", 0.05)


def test_a_hung_case_is_recorded_as_failed_and_retried(
    tmp_path,
    fake,
    quick_hang,  # noqa: F811
    monkeypatch,
    capsys,
):
    """Before, the sweep waited for case 0 forever."""
    study = load_study(write_study(tmp_path, "[9.0, 20.0]", '[[metrics]]\nchannel = "fake_deg"\n'))
    start = time.monotonic()
    summary = run_sweep(study, tmp_path / "out", HangingExecutor())
    assert time.monotonic() - start < 20
    table = {r["case"]: r for r in rows(tmp_path / "out")}
    assert table["case_0000"]["status"] == "failed"
    assert table["case_0000"]["error"].startswith("hung: no case finished for ")
    assert "--retry-failed runs it again" in table["case_0000"]["error"]
    assert "\n" not in table["case_0000"]["error"]
    assert [r["status"] for c, r in sorted(table.items())][1:] == ["ok"] * 3
    assert list(summary.failed) == ["case_0000"]
    monkeypatch.setattr(case_time, "LONG_DESIGN", 0.0)
    capsys.readouterr()
    with ThreadPoolExecutor(1) as pool:
        again = run_sweep(study, tmp_path / "out", pool, resume=True, retry_failed=True)
    assert again.failed == {} and again.ran == (0,)
    assert "at the rate of the cases already in the table" in capsys.readouterr().err


def sleeps_on_case_0(task):
    """A worker's case function that never returns for case 0 (a hung worker)."""
    if task.index == 0:
        time.sleep(3600)
    return CaseOutcome(task.index, {"fake_deg": 1.0, "fake_deg_time_s": 0.05}, "", 0.01)


def test_a_hung_local_worker_is_killed_and_the_sweep_ends(
    tmp_path,
    fake,
    quick_hang,  # noqa: F811
    monkeypatch,
):
    monkeypatch.setattr(sweep, "run_case", sleeps_on_case_0)
    study = load_study(write_study(tmp_path, "[9.0]", '[[metrics]]\nchannel = "fake_deg"\n'))
    start = time.monotonic()
    with executors.local_executor(2) as pool:
        summary = run_sweep(study, tmp_path / "out", pool)
        processes = list(pool._processes.values())
    assert time.monotonic() - start < 60
    assert list(summary.failed) == ["case_0000"] and summary.failed["case_0000"].startswith(
        "hung: "
    )
    assert not any(p.is_alive() for p in processes)


def test_the_hang_deadline_follows_the_slowest_case():
    assert case_time.hung_after(None) == case_time.UNMEASURED_LIMIT
    assert case_time.hung_after(1.0) == case_time.HUNG_MINIMUM
    assert case_time.hung_after(60.0) == 60.0 * case_time.HUNG_FACTOR


@pytest.mark.slow
def test_a_hung_dask_worker_is_detected(tmp_path, fake, quick_hang, monkeypatch):  # noqa: F811
    """A Dask worker (a LocalCluster's process) whose case sleeps forever: the case is
    recorded as hung and the sweep, the client and the cluster all end."""
    distributed = pytest.importorskip("distributed")
    monkeypatch.setenv("PYTHONPATH", str(ROOT))  # the workers import this module
    monkeypatch.setattr(sweep, "run_case", sleeps_on_case_0)
    study = load_study(write_study(tmp_path, "[9.0]", '[[metrics]]\nchannel = "fake_deg"\n'))
    with (
        distributed.LocalCluster(
            n_workers=1,
            threads_per_worker=2,
            host="127.0.0.1",
            dashboard_address=None,
            processes=True,
        ) as cluster,
        distributed.Client(cluster.scheduler_address) as client,
    ):
        summary = run_sweep(study, tmp_path / "out", executors.DaskExecutor(client))
    assert list(summary.failed) == ["case_0000"]
    assert summary.failed["case_0000"].startswith("hung: no case finished for ")
    assert [r["status"] for r in rows(tmp_path / "out")] == ["failed", "ok"]
