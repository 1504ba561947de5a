"""Sweeps: streamed table, failures recorded, resume, local pool and Dask give equal tables.

The bookkeeping tests run in-process (a thread pool) with ``simulate`` replaced by a fake
whose channel peak is known: ``x(t) = a (1 + b) sin(pi t / 0.1)`` for seatback angle ``a``
[deg] and backset ``b`` [m], peaking at ``a (1 + b)`` at t = 0.05 s. The pool and Dask tests
run four real 20 ms cases (after 20 ms of settling) through ``rearimpact sweep``.
"""

from __future__ import annotations

import io
from concurrent.futures import ThreadPoolExecutor

import pytest
from helpers.studies import BASE, FakeResult, fake_simulate, rows, write_study

import rearimpact.engine.simulation
from rearimpact.cli import main
from rearimpact.config.study import load_study
from rearimpact.exceptions import ScenarioError, SimulationError
from rearimpact.results.result import Result
from rearimpact.studies.case_run import CaseTask, run_case
from rearimpact.studies.results_table import TABLE, header, read_table
from rearimpact.studies.sweep import SweepProgress, run_sweep
from rearimpact.studies.sweep_plots import plot_sweep

METRIC = '[[metrics]]\nchannel = "fake_deg"\n'
CASES = [f"case_{i:04d}" for i in range(6)]
"""The six cases of the 3 x 2 grid of back angles [9, 35, 70] deg and backsets [0, 0.1] m."""


@pytest.fixture(scope="module")
def failing_sweep(tmp_path_factory):
    """``(study, out, summary)`` of the 3 x 2 grid on the fake simulate, in two threads:
    case 3 (35 deg, 0.1 m) diverges, cases 4 and 5 (70 deg) are out of range."""
    out = tmp_path_factory.mktemp("failing") / "out"
    study = load_study(write_study(out.parent, "[9.0, 35.0, 70.0]", METRIC))
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(rearimpact.engine.simulation, "simulate", fake_simulate([]))
        with ThreadPoolExecutor(2) as pool:
            summary = run_sweep(study, out, pool)
    return study, out, summary


def test_the_table_has_a_row_per_case_in_order_under_its_header(failing_sweep):
    study, out, _ = failing_sweep
    table = rows(out)
    assert [r["case"] for r in table] == CASES
    assert list(table[0]) == header(study)


def test_the_failed_cases_are_the_diverging_and_the_invalid_ones(failing_sweep):
    assert set(failing_sweep[2].failed) == {"case_0003", "case_0004", "case_0005"}


@pytest.mark.parametrize(
    "case, cause",
    [
        ("case_0003", "SimulationError: integration diverged"),
        ("case_0004", "seat.back_angle_deg = 70.0; allowed: a number in [0, 60]"),
    ],
)
def test_a_failed_case_records_its_cause(failing_sweep, case, cause):
    assert cause in failing_sweep[2].failed[case]


def test_the_summary_counts_the_ok_and_failed_cases(failing_sweep):
    assert "3 of 6 ok, 3 failed" in failing_sweep[2].lines()[0]


def test_a_failed_row_has_no_metric(failing_sweep):
    failed = [r for r in rows(failing_sweep[1]) if r["case"] in failing_sweep[2].failed]
    assert [(r["status"], r["fake_deg_max"]) for r in failed] == [("failed", "")] * 3


def test_an_ok_row_holds_the_peak_of_its_channel_and_its_time(failing_sweep):
    """The fake channel is a·(1 + b)·sin(πt/0.1 s): its peak a·(1 + b) at 50 ms (1e-12:
    sin(π/2) = 1 times a (1 + b) computed in floats)."""
    ok = [r for r in rows(failing_sweep[1]) if r["case"] not in failing_sweep[2].failed]
    assert len(ok) == 3
    for r in ok:
        a, b = float(r["seat.back_angle_deg"]), float(r["seat.backset"])
        assert (r["status"], r["error"]) == ("ok", ""), r
        assert float(r["fake_deg_max"]) == pytest.approx(a * (1 + b), rel=1e-12)
        assert float(r["fake_deg_max_time_s"]) == pytest.approx(0.05, abs=1e-15)


def test_retry_failed_runs_the_failed_cases_again_and_only_they_simulate(tmp_path, fake):
    study = load_study(write_study(tmp_path, "[9.0, 35.0, 70.0]", METRIC))
    with ThreadPoolExecutor(2) as pool:
        run_sweep(study, tmp_path / "out", pool)
    fake.clear()
    with ThreadPoolExecutor(2) as pool:
        retry = run_sweep(study, tmp_path / "out", pool, resume=True, retry_failed=True)
    assert sorted(retry.ran) == [3, 4, 5] and fake == ["t_case_0003"]
    assert [r["case"] for r in rows(tmp_path / "out")] == CASES


def test_plot_sweep_draws_a_heatmap_and_one_line_plot_per_parameter(failing_sweep):
    study, out, _ = failing_sweep
    written = plot_sweep(study, out)
    assert sorted(p.name for p in written) == [
        "fake_deg_max_heatmap.png",
        "fake_deg_max_vs_seat-back_angle_deg.png",
        "fake_deg_max_vs_seat-backset.png",
    ]
    for path in written:
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_resume_after_interrupt_runs_no_case_twice(tmp_path, fake):
    study = load_study(write_study(tmp_path, "[9.0, 22.0]", '[[metrics]]\nchannel = "fake_deg"\n'))
    out = tmp_path / "out"

    seen = []

    def interrupt(case, outcome):
        seen.append(case.id)
        if len(seen) == 2:
            raise KeyboardInterrupt

    with ThreadPoolExecutor(1) as pool, pytest.raises(KeyboardInterrupt):
        run_sweep(study, out, pool, on_case=interrupt)
    done = {r["case"] for r in rows(out)}
    assert done == set(seen)
    with (out / TABLE).open("a") as handle:
        handle.write("case_0003,22.0,0.1,21.")
    assert [r[0] for r in read_table(out / TABLE)[1]] == sorted(done)
    fake.clear()
    with ThreadPoolExecutor(2) as pool:
        summary = run_sweep(study, out, pool, resume=True)
    expected = {c.id for c in study.cases} - done
    assert sorted(fake) == sorted(f"t_{case}" for case in expected)
    assert {study.cases[i].id for i in summary.ran} == expected and summary.skipped == 2
    assert [r["case"] for r in rows(out)] == [c.id for c in study.cases]
    fake.clear()
    with ThreadPoolExecutor(2) as pool:
        again = run_sweep(study, out, pool, resume=True)
    assert fake == [] and again.ran == () and again.skipped == 4


def test_existing_table_needs_resume_and_the_same_study(tmp_path, fake):
    out = tmp_path / "out"
    study = load_study(write_study(tmp_path, "[9.0]", '[[metrics]]\nchannel = "fake_deg"\n'))
    with ThreadPoolExecutor(1) as pool:
        run_sweep(study, out, pool)
        with pytest.raises(ScenarioError, match="results.csv exists; allowed: --resume"):
            run_sweep(study, out, pool)
        other = load_study(write_study(tmp_path, "[10.0]", '[[metrics]]\nchannel = "fake_deg"\n'))
        with pytest.raises(ScenarioError, match="is not a case of"):
            run_sweep(other, out, pool, resume=True)


REAL_METRICS = (
    '[[metrics]]\nchannel = "head_chest_rotation_deg"\n'
    '[[metrics]]\ncriterion = "head-to-torso rotation"\n'
)


@pytest.fixture(scope="module")
def pool_sweep(tmp_path_factory):
    """Four real cases through ``rearimpact sweep --workers 2``: (study, output table rows)."""
    tmp = tmp_path_factory.mktemp("pool")
    path = write_study(tmp, "[9.0, 35.0]", REAL_METRICS)
    assert (
        main(["sweep", str(path), "--out", str(tmp / "out"), "--workers", "2", "--save-results"])
        == 0
    )
    return path, tmp / "out", read_table(tmp / "out" / TABLE)


def without_wall(table):
    columns, body = table
    keep = [i for i, c in enumerate(columns) if c != "wall_s"]
    return [[columns[i] for i in keep]] + [[row[i] for i in keep] for row in body]


def test_pool_equals_cases_run_one_by_one(pool_sweep, tmp_path):
    path, out, table = pool_sweep
    study = load_study(path)
    columns, body = table
    assert len(body) == 4 and all(row[columns.index("status")] == "ok" for row in body)
    for row in body:
        case = study.cases[int(row[0].removeprefix("case_"))]
        alone = run_case(CaseTask(case.index, study.base, study.case_data(case), study.metrics))
        assert alone.ok, alone.error
        for name, value in alone.values.items():
            assert row[columns.index(name)] == repr(value), f"{case.id} {name}"
        peak = float(row[columns.index("head_chest_rotation_deg_max")])
        saved = Result.load(out / "cases" / case.id)
        # the saved result holds the channel as float32 (Result.save): the peak to 2^-24
        assert float(saved.channel("head_chest_rotation_deg").max()) == pytest.approx(
            peak, rel=2.0**-24, abs=0.0
        )


def test_criterion_metric_is_the_named_criterion_of_each_case(tmp_path, monkeypatch):
    """Each case's head feels a constant ``a / 3`` g for seatback angle ``a``: HIC36 is
    then ``0.036 s · (a/3)^2.5`` by hand (a constant passes CFC 1000 unchanged: round-off
    only, 1e-9)."""
    from helpers.results import synthetic

    monkeypatch.setattr(
        rearimpact.engine.simulation,
        "simulate",
        lambda scenario: synthetic(constant_head_g=scenario.seat.back_angle_deg / 3),
    )
    study = load_study(write_study(tmp_path, "[9.0, 30.0]", '[[metrics]]\ncriterion = "HIC36"\n'))
    with ThreadPoolExecutor(1) as pool:
        assert not run_sweep(study, tmp_path / "out", pool).failed
    table = rows(tmp_path / "out")
    assert len(table) == 4
    for r in table:
        g = float(r["seat.back_angle_deg"]) / 3
        assert float(r["HIC36"]) == pytest.approx(0.036 * g**2.5, rel=1e-9)


def test_dask_cluster_equals_local_pool(pool_sweep, tmp_path):
    distributed = pytest.importorskip("distributed")
    path, _, table = pool_sweep
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address=None, processes=True
    ) as cluster:
        status = main(
            [
                "sweep",
                str(path),
                "--out",
                str(tmp_path / "dask"),
                "--scheduler",
                cluster.scheduler_address,
            ]
        )
    assert status == 0
    assert without_wall(read_table(tmp_path / "dask" / TABLE)) == without_wall(table)


def test_a_study_whose_every_case_is_invalid_is_refused_before_any(tmp_path, capsys):
    path = write_study(tmp_path, "[70.0]", '[[metrics]]\nchannel = "head_chest_rotation_deg"\n')
    assert main(["sweep", str(path), "--out", str(tmp_path / "out"), "--workers", "1"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1, err
    assert (
        f"{path}: every one of its 2 cases is refused, so none is run; the first, "
        "case_0000: " in err[0]
    )
    assert "seat.back_angle_deg = 70.0; allowed: a number in [0, 60] [deg]" in err[0]
    assert not (tmp_path / "out").exists()


def test_cli_unknown_key_is_one_error_line(tmp_path, capsys):
    path = tmp_path / "study.toml"
    path.write_text(
        f'base = "{BASE.as_posix()}"\n[design]\ntype = "grid"\n'
        '[design.parameters]\n"seat.recline" = [1.0]\n[[metrics]]\nchannel = "x"\n'
    )
    assert main(["sweep", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "scenario key = 'seat.recline'; allowed: a key of [seat]" in err[0]
    assert not (tmp_path / "out").exists()


ENERGY_MESSAGE = (
    "the energy balance does not close: residual 41.2 J is 3.1 % of the pulse "
    "work 1329 J (allowed 1 %); use a smaller [integrator] step or tolerance"
)


def test_energy_balance_failure_is_a_failed_case_and_the_sweep_goes_on(
    tmp_path, monkeypatch, capsys
):
    def simulate(scenario):
        if scenario.seat.backset == 0.1:
            raise SimulationError(f"{scenario.path}: {ENERGY_MESSAGE}")
        return FakeResult(scenario)

    # the local pool forks after this, so its workers run the patched simulate
    monkeypatch.setattr(rearimpact.engine.simulation, "simulate", simulate)
    path = write_study(tmp_path, "[9.0, 22.0]", '[[metrics]]\nchannel = "fake_deg"\n')
    assert main(["sweep", str(path), "--out", str(tmp_path / "out"), "--workers", "1"]) == 1
    table = {r["case"]: r for r in rows(tmp_path / "out")}
    assert [table[c]["status"] for c in sorted(table)] == ["ok", "failed", "ok", "failed"]
    for case in ("case_0001", "case_0003"):
        assert table[case]["error"].startswith("SimulationError: ")
        assert table[case]["error"].endswith(ENERGY_MESSAGE)
        assert table[case]["fake_deg_max"] == ""
    assert float(table["case_0002"]["fake_deg_max"]) == pytest.approx(22.0, rel=1e-12)
    captured = capsys.readouterr()
    assert "2 of 4 ok, 2 failed" in captured.out
    assert f"failed case_0001, case_0003: SimulationError: {BASE}: {ENERGY_MESSAGE}" in captured.out
    # stderr is not a terminal: one log line per case, no bar
    log = captured.err.splitlines()
    assert len(log) == 4 and sum("failed: SimulationError" in line for line in log) == 2, log
    assert all(" cases, " in line and "\r" not in line for line in log), log


class FakeTTY(io.StringIO):
    def isatty(self):
        return True


def test_progress_is_a_bar_of_cases_on_a_terminal(tmp_path, fake):
    study = load_study(write_study(tmp_path, "[9.0, 35.0]", '[[metrics]]\nchannel = "fake_deg"\n'))
    stream = FakeTTY()
    progress = SweepProgress(len(study.cases), stream)
    with ThreadPoolExecutor(2) as pool:
        run_sweep(study, tmp_path / "out", pool, on_case=progress)
    progress.close()
    last = stream.getvalue().rstrip("\n").split("\r")[-1]
    assert last.startswith("sweep: 100%") and "4/4" in last and "1 failed" in last, last
    assert "case_0000" not in stream.getvalue()
