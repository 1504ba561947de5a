"""Study mistakes are refused in one line before the first case runs.

The base is scenarios/headrest_22deg.toml. A metric is checked by a 2 ms run of the first
valid case; ``simulate`` is wrapped to count the runs, so "before the first case" means:
that one short run and nothing else, and no results table.
"""

from __future__ import annotations

from pathlib import Path

import pytest

import rearimpact.engine.simulation
from rearimpact.cli import main
from rearimpact.config.study import MAX_CASES, load_study
from rearimpact.exceptions import ScenarioError
from rearimpact.studies.results_table import TABLE
from rearimpact.studies.study_check import PROBE_SAMPLES, PROBE_STEP

ROOT = Path(__file__).resolve().parents[1]
BASE = ROOT / "scenarios" / "headrest_22deg.toml"
HEAD = f'name = "c"\nbase = "{BASE.as_posix()}"\n'
FIXED = (
    '[fixed]\n"simulation.duration" = 0.005\n"simulation.settle_time" = 0.0\n'
    '"simulation.output_interval" = 1e-3\n'
)
GRID = '[design]\ntype = "grid"\n[design.parameters]\n"seat.backset" = [0.1, 0.14]\n'
METRIC = '[[metrics]]\nchannel = "head_chest_rotation_deg"\n'


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "study.toml"
    path.write_text(text)
    return path


@pytest.fixture
def runs(monkeypatch):
    """Record the duration [s] of every simulated scenario."""
    durations: list[float] = []
    real = rearimpact.engine.simulation.simulate

    def simulate(scenario, *args, **kwargs):
        durations.append(scenario.duration)
        return real(scenario, *args, **kwargs)

    monkeypatch.setattr(rearimpact.engine.simulation, "simulate", simulate)
    return durations


def refused(tmp_path: Path, capsys, text: str, *options: str) -> str:
    out = tmp_path / "out"
    status = main(
        ["sweep", str(write(tmp_path, text)), "--out", str(out), "--workers", "1", *options]
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and len(err) == 1, err
    assert not (out / TABLE).exists() and not (out / "cases").exists()
    return err[0]


@pytest.mark.parametrize(
    "metric, expected",
    [
        (
            'channel = "head_chest_rotaton_deg"',
            "channel = 'head_chest_rotaton_deg' is not a channel of headrest_22deg.toml's results "
            "(did you mean 'head_chest_rotation_deg'",
        ),
        (
            'criterion = "NICC"',
            "criterion = 'NICC' is not a criterion of headrest_22deg.toml's "
            "results (did you mean 'NIC'",
        ),
    ],
)
def test_unknown_metric_is_refused_after_one_short_run(tmp_path, capsys, runs, metric, expected):
    line = refused(
        tmp_path, capsys, f"{HEAD}{FIXED}{GRID}[[metrics]]\n{metric}\n", "--save-results"
    )
    assert expected in line and "; allowed: " in line, line
    # the one short run names the channels: PROBE_SAMPLES steps of PROBE_STEP, 1e-12 s
    # for the float product
    assert runs == [pytest.approx(PROBE_SAMPLES * PROBE_STEP, abs=1e-12)]


def test_known_metrics_pass_the_check_and_the_sweep_runs(tmp_path, capsys, runs):
    metrics = f'{METRIC}[[metrics]]\ncriterion = "NIC"\n'
    path = write(tmp_path, f"{HEAD}{FIXED}{GRID}{metrics}")
    assert main(["sweep", str(path), "--out", str(tmp_path / "out"), "--workers", "1"]) == 0
    assert "2 of 2 ok" in capsys.readouterr().out
    # 1e-12 s: float products of the durations
    assert runs[0] == pytest.approx(PROBE_SAMPLES * PROBE_STEP, abs=1e-12)


def test_key_naming_a_table_is_refused(tmp_path):
    for key in ("seat", "belts.lap", "integrator"):
        with pytest.raises(ScenarioError) as info:
            load_study(
                write(
                    tmp_path,
                    f'{HEAD}[design]\ntype = "grid"\n[design.parameters]\n'
                    f'"{key}" = [1, 2]\n{METRIC}',
                )
            )
        message = str(info.value)
        assert f"scenario key {key} names the table [{key}]" in message, message
        assert "allowed: a key inside it: " in message and "\n" not in message


HUGE = "1" + "0" * 400


@pytest.mark.parametrize(
    "design, expected",
    [
        (
            f'type = "grid"\n[design.parameters]\n"seat.backset" = [0.1, {HUGE}]\n',
            "design.parameters.seat.backset = [0.1, 1000",
        ),
        (
            'type = "grid"\n[design.parameters]\n"seat.backset" = [0.1, nan]\n',
            "design.parameters.seat.backset = [0.1, nan]",
        ),
        (
            f'type = "lhs"\nsamples = 2\nseed = 1\n'
            f'[design.parameters]\n"seat.backset" = [0, {HUGE}]\n',
            "design.parameters.seat.backset = [0, 1000",
        ),
        (
            'type = "lhs"\nsamples = 2\nseed = 1\n[design.parameters]\n"seat.backset" = [0, inf]\n',
            "design.parameters.seat.backset = [0, inf]",
        ),
        (
            f'type = "lhs"\nsamples = {HUGE}\nseed = 1\n[design.parameters]\n'
            '"seat.backset" = [0, 0.1]\n',
            "design.samples = 1000",
        ),
        (
            f'type = "lhs"\nsamples = 2\nseed = {HUGE}\n[design.parameters]\n'
            '"seat.backset" = [0, 0.1]\n',
            "design.seed = 1000",
        ),
        (
            f'type = "list"\n[[design.cases]]\n"seat.backset" = {HUGE}\n',
            "design.cases[0].seat.backset = 1000",
        ),
    ],
)
def test_huge_or_non_finite_design_numbers_are_one_line(tmp_path, design, expected):
    with pytest.raises(ScenarioError) as info:
        load_study(write(tmp_path, f"{HEAD}[design]\n{design}{METRIC}"))
    message = str(info.value)
    assert expected in message and "allowed: " in message and "\n" not in message, message


def test_huge_or_non_finite_fixed_number_is_one_line(tmp_path):
    for value in (HUGE, "-inf", f"[0.1, {HUGE}]"):
        with pytest.raises(ScenarioError) as info:
            load_study(write(tmp_path, f'{HEAD}[fixed]\n"pulse.delta_v" = {value}\n{GRID}{METRIC}'))
        message = str(info.value)
        assert "fixed.pulse.delta_v = " in message and "allowed: finite numbers" in message
        assert "\n" not in message


def test_design_with_too_many_cases_is_refused(tmp_path):
    values = ", ".join(str(i / 1e4) for i in range(320))
    with pytest.raises(ScenarioError, match=f"at most {MAX_CASES} cases"):
        load_study(
            write(
                tmp_path,
                f'{HEAD}[design]\ntype = "grid"\n[design.parameters]\n'
                f'"seat.backset" = [{values}]\n'
                f'"pulse.delta_v" = [{values}]\n{METRIC}',
            )
        )


def test_non_utf8_study_or_base_is_one_line(tmp_path):
    path = tmp_path / "study.toml"
    path.write_bytes(f"{HEAD}{GRID}{METRIC}".encode() + b"# caf\xe9\n")
    with pytest.raises(ScenarioError, match=r"study.toml: line 9: byte 0xe9 is not UTF-8 text"):
        load_study(path)
    base = tmp_path / "base.toml"
    base.write_bytes(BASE.read_bytes() + b"# \xff\n")
    path.write_text(f'base = "base.toml"\n{GRID}{METRIC}')
    with pytest.raises(ScenarioError, match=r"base.toml: line \d+: byte 0xff is not UTF-8 text"):
        load_study(path)


def test_resuming_a_non_utf8_table_is_one_line(tmp_path, capsys):
    path = write(tmp_path, f"{HEAD}{FIXED}{GRID}{METRIC}")
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out), "--workers", "1"]) == 0
    capsys.readouterr()
    table = out / TABLE
    table.write_bytes(table.read_bytes()[:-3] + b"\xff\xfe\n")
    before = table.read_bytes()
    assert main(["sweep", str(path), "--out", str(out), "--resume"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"{table}: not a results table (" in err[0], err
    assert table.read_bytes() == before
