"""The calibration pipeline, and that the shipped calibrated set is what it claims."""

import contextlib
import dataclasses
import io
import re
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

import rearimpact.paper.calibration as calibration
from rearimpact.cli import main
from rearimpact.config.scenario import load_scenario
from rearimpact.engine.simulation import simulate
from rearimpact.exceptions import RearImpactError, SimulationError
from rearimpact.model.joint_laws import DEFAULT_JOINTS_FILE, load_joint_laws
from rearimpact.outputs import MANIFEST
from rearimpact.paper.huang1998 import PAPER_MAXIMA
from rearimpact.paper.leave_one_out_table import read_table

DATA = Path(calibration.__file__).parents[1] / "data"
SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
PAPER_SCENARIOS = [
    p
    for p in sorted(SCENARIOS.glob("*.toml"))
    if p.stem.startswith(("viano_", "dv_", "headrest_", "no_headrest_"))
]
TRUE = (0.12, 0.8, 35.0, 0.6)


ALL = tuple(p.name for p in calibration.PARAMETERS)


def synthetic_peak(case: Path, values) -> float:
    """A smooth stand-in model whose exact solution is TRUE: each case reads the paper.

    Like the model, a case without headrest does not depend on the backset.
    """
    target = PAPER_MAXIMA[case.stem]
    weights = {"headrest": (60.0, 5.0, 0.2, 10.0), "no_headrest": (0.0, -8.0, 0.6, 30.0)}
    w = weights["no_headrest" if case.stem.startswith("no_") else "headrest"]
    angle = float(case.stem[-5:-3])
    x = [values[name] for name in ALL]
    return target + sum(
        wi * (v - t) * (1 + angle / 50) ** i
        for i, (wi, v, t) in enumerate(zip(w, x, TRUE, strict=True))
    )


def test_least_squares_recovers_known_parameters(monkeypatch):
    # the pool forks, so the workers see the patched stand-in model
    monkeypatch.setattr(calibration, "peak_rotation", synthetic_peak)
    result = calibration.calibrate(SCENARIOS, workers=1, max_evaluations=150, parameters=ALL)
    # a linear stand-in: the Σ r⁴ fit converges linearly (error halves per Gauss-Newton
    # step), so 150 evaluations (~30 steps) land on TRUE well within 1e-3 relative
    for p, true in zip(calibration.PARAMETERS, TRUE, strict=True):
        assert result.values[p.name] == pytest.approx(true, rel=1e-3), p.name
    for case in PAPER_MAXIMA:
        assert result.residual(case) == pytest.approx(0.0, abs=0.05), case
    assert set(result.fitted) == set(calibration.FITTED)


def test_written_files_reload(tmp_path):
    result = calibration.Calibration(
        {
            "backset": 0.1,
            "neck_extension_scale": 0.5,
            "neck_extension_stop_deg": 30.0,
            "head_level": 0.7,
        },
        dict(PAPER_MAXIMA),
        calibration.FITTED[1:],
        7,
    )
    calibration.write_joint_set(result, DEFAULT_JOINTS_FILE, tmp_path / "joints.toml")
    calibration.write_report(result, tmp_path / "calibration.toml")
    laws, literature = load_joint_laws(tmp_path / "joints.toml"), load_joint_laws()
    assert [j for j in laws if laws[j] != literature[j]] == ["lower_neck", "upper_neck"]
    y, y0 = laws["lower_neck"][1], literature["lower_neck"][1]
    assert y.k1_neg == pytest.approx(0.5 * y0.k1_neg, rel=1e-12)  # extension scaled
    assert (y.k1_pos, y.upper) == (y0.k1_pos, y0.upper)  # flexion kept
    assert y.lower == pytest.approx(-np.radians(30.0), rel=1e-12)
    report = tomllib.loads((tmp_path / "calibration.toml").read_text())
    assert report["cases"]["headrest_35deg"]["role"] == "predicted"
    assert report["cases"]["headrest_22deg"]["paper_deg"] == 30.2


def test_shipped_calibrated_set_matches_its_report():
    report = tomllib.loads((DATA / "calibration.toml").read_text())
    values = report["parameters"]
    laws = load_joint_laws(DATA / "joints_calibrated.toml")
    expected = calibration.neck_laws(
        DEFAULT_JOINTS_FILE, values["neck_extension_scale"], values["neck_extension_stop_deg"]
    )
    for joint in calibration.NECK_JOINTS:
        for got, want in zip(laws[joint], expected[joint], strict=True):
            assert got == want
    for path in PAPER_SCENARIOS:
        scenario = load_scenario(path)
        assert scenario.posture.head_level == round(values["head_level"], 3), path.name
        if scenario.seat.headrest:
            assert scenario.seat.backset == round(values["backset"], 3), path.name


def test_fit_starts_from_the_literature_set_whatever_the_scenario_names(tmp_path):
    """Scaling the calibrated set again would compound the fit on every recalibration."""
    base = f'base = "{SCENARIOS / "headrest_22deg.toml"}"\n[occupant]\n'
    peaks = []
    for joints in ("literature", "calibrated"):
        path = tmp_path / f"{joints}.toml"
        path.write_text(f'{base}joints = "{joints}"\n')
        peaks.append(
            calibration.peak_rotation(path, dict(zip(ALL, (0.13, 0.7, 35.0, 0.8), strict=True)))
        )
    assert peaks[0] == peaks[1]


def test_progress_reports_each_evaluation_of_the_budget_and_the_worst_residual(monkeypatch):
    monkeypatch.setattr(calibration, "peak_rotation", synthetic_peak)
    calls, lines = [], []
    result = calibration.calibrate(
        SCENARIOS,
        workers=1,
        max_evaluations=10,
        log=lines.append,
        progress=lambda *args: calls.append(args),
    )
    budget = calibration.evaluation_budget(10)
    assert budget == 2 * 5 * (1 + len(calibration.DEFAULT_PARAMETERS))
    assert [c[:2] for c in calls] == [(k, budget) for k in range(1, result.evaluations + 1)]
    assert 1 < result.evaluations <= budget
    assert len(lines) == len(calls)
    for line, (_, _, worst) in zip(lines, calls, strict=True):
        residuals = [float(r) for r in line.split("residuals [")[1].split("]")[0].split(",")]
        expected = max(residuals, key=abs)
        # 0.005 deg: the log rounds the residuals to 0.01 deg (so a tie may flip the sign)
        assert abs(worst) == pytest.approx(abs(expected), abs=0.005), line
    assert abs(calls[-1][2]) < abs(calls[0][2])


class PeakResult:
    def channel(self, name):
        assert name == "head_chest_rotation_deg"
        return np.array([0.0, 20.0, 10.0])


ENERGY_MESSAGE = (
    "the energy balance does not close: residual 41.2 J is 3.1 % of the pulse "
    "work 1329 J (allowed 1 %); use a smaller [integrator] step or tolerance"
)


@pytest.fixture
def energy_failure(monkeypatch):
    """headrest_22deg fails its energy balance; the other cases peak at 20 deg at once.

    ``simulate`` is replaced where peak_rotation looks it up; the pool forks after this.
    """

    def simulate(sim, kinematics_only):
        assert kinematics_only  # a calibration reads the peak rotation only
        if sim.scenario.name == "headrest_22deg":
            raise SimulationError(f"{sim.scenario.path}: {ENERGY_MESSAGE}")
        return PeakResult()

    monkeypatch.setattr(calibration, "simulate", simulate)


def test_energy_balance_failure_fails_naming_the_case(energy_failure):
    with pytest.raises(RearImpactError) as info:
        calibration.calibrate(SCENARIOS, workers=1, max_evaluations=2)
    message = str(info.value)
    path = SCENARIOS / "headrest_22deg.toml"
    held = calibration.shipped_values()
    assert message.startswith(f"calibrate: case headrest_22deg ({path}) failed with ")
    for p in calibration.PARAMETERS:  # the fitted ones at their start, the others as held
        value = p.start if p.name in calibration.DEFAULT_PARAMETERS else held[p.name]
        assert f"{p.name} = {value:.4g}" in message.split(": SimulationError")[0], message
    assert message.endswith(f": SimulationError: {path}: {ENERGY_MESSAGE}")
    assert "\n" not in message


def test_cli_energy_balance_failure_is_one_error_line(tmp_path, capsys, energy_failure):
    status = main(
        [
            "calibrate",
            "--scenarios",
            str(SCENARIOS),
            "--workers",
            "1",
            "--max-evaluations",
            "2",
            "--out",
            str(tmp_path / "out"),
        ]
    )
    assert status == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith(
        "rearimpact: error: calibrate: case headrest_22deg ("
    ), err
    assert not (tmp_path / "out").exists()


class FakeTTY(io.StringIO):
    def isatty(self):
        return True


def test_cli_draws_evaluations_of_the_budget_on_a_terminal(tmp_path, monkeypatch):
    monkeypatch.setattr(calibration, "peak_rotation", synthetic_peak)
    monkeypatch.setattr(sys, "stderr", FakeTTY())
    with contextlib.redirect_stdout(io.StringIO()):
        status = main(
            [
                "calibrate",
                "--scenarios",
                str(SCENARIOS),
                "--workers",
                "1",
                "--max-evaluations",
                "4",
                "--out",
                str(tmp_path / "out"),
            ]
        )
    assert status == 0
    text = sys.stderr.getvalue()
    bars = [part for part in text.split("\r") if part.startswith("calibrate:")]
    evaluations = len(re.findall(r"evaluation \d+: ", text))
    assert bars and f"{evaluations}/{calibration.evaluation_budget(4)}" in bars[-1], bars[-1:]
    assert "worst residual " in bars[-1] and bars[-1].endswith(" deg]\n"), bars[-1]


OFF_CASE, OFFSET = "no_headrest_22deg", 3.0


def offset_peak(case: Path, values) -> float:
    """The stand-in model with one case off the paper by OFFSET [deg] at TRUE."""
    return synthetic_peak(case, values) + (OFFSET if case.stem == OFF_CASE else 0.0)


def test_leave_one_out_predicts_the_inconsistent_case_in_closed_form(monkeypatch):
    """Leaving out the one case TRUE misses, the five others are met exactly at TRUE.

    The stand-in is linear, so that fit lands on TRUE (Gauss-Newton, exact Jacobian) and
    the left-out prediction is the stand-in at TRUE: the paper value plus OFFSET.
    """
    monkeypatch.setattr(calibration, "peak_rotation", offset_peak)
    held = dict(zip(ALL, TRUE, strict=True))
    free = ("backset", "neck_extension_scale", "neck_extension_stop_deg")
    loo = calibration.leave_one_out(
        SCENARIOS, workers=1, max_evaluations=60, parameters=free, held=held
    )
    fit = loo.left_out[OFF_CASE]
    assert fit.fitted == tuple(c for c in PAPER_MAXIMA if c != OFF_CASE)
    for name, true in zip(ALL, TRUE, strict=True):
        # 1e-6 relative: a linear model, converged to rounding
        assert fit.values[name] == pytest.approx(true, rel=1e-6), name
    assert loo.error(OFF_CASE) == pytest.approx(OFFSET, abs=1e-5)
    # the all-case fit spreads the offset over the cases: no case is then exactly met
    assert abs(loo.all_cases.residual(OFF_CASE)) < OFFSET - 0.1
    for case, case_fit in loo.left_out.items():
        assert case not in case_fit.fitted and len(case_fit.fitted) == 5
        expected = offset_peak(SCENARIOS / f"{case}.toml", case_fit.values)
        assert loo.prediction(case) == pytest.approx(expected, abs=1e-9), case
    table = loo.table(SCENARIOS)
    assert [r.case for r in table.rows] == list(PAPER_MAXIMA)
    assert table.rows[4].error == pytest.approx(OFFSET, abs=1e-5)


def test_batched_jacobian_points_give_scipys_own_fit(monkeypatch):
    """Handing scipy's finite-difference points to the pool together changes no iterate."""
    monkeypatch.setattr(calibration, "peak_rotation", offset_peak)
    batched = calibration.calibrate(SCENARIOS, workers=1, max_evaluations=20)
    plain = calibration.least_squares

    def sequential(*args, workers=None, **kwargs):
        return plain(*args, **kwargs)

    monkeypatch.setattr(calibration, "least_squares", sequential)
    one_by_one = calibration.calibrate(SCENARIOS, workers=1, max_evaluations=20)
    assert batched.values == one_by_one.values
    assert batched.evaluations == one_by_one.evaluations


def test_a_case_without_headrest_runs_once_per_value_of_the_other_parameters(monkeypatch, tmp_path):
    record = tmp_path / "calls.txt"

    def counting(case, values):
        """The stand-in, noting each run (in the worker: a file, not a list)."""
        with record.open("a") as stream:
            stream.write(
                f"{case.stem} {values['neck_extension_scale']!r} "
                f"{values['head_level']!r} {values['backset']!r}\n"
            )
        return offset_peak(case, values)

    monkeypatch.setattr(calibration, "peak_rotation", counting)
    result = calibration.calibrate(SCENARIOS, workers=1, max_evaluations=6)
    calls = [line.split() for line in record.read_text().splitlines()]
    headrest = [c for c in calls if c[0].startswith("headrest_")]
    without = [c for c in calls if c[0].startswith("no_headrest_")]
    assert len(headrest) == len({tuple(c) for c in headrest}) == 3 * result.evaluations
    # without headrest, one run per case and value of the other parameters, whatever
    # the backset: the backset column of each Jacobian skips them
    assert len(without) == len({tuple(c[:3]) for c in without}) < len(headrest)
    assert len(calls) == result.runs


def test_backset_changes_nothing_without_headrest():
    """What lets a case without headrest skip the backset: its runs are bit-identical."""
    scenario = load_scenario(SCENARIOS / "no_headrest_22deg.toml").replace(
        duration=0.005, settle_time=0.0, output_interval=1e-3
    )
    results = [
        simulate(scenario.replace(seat=dataclasses.replace(scenario.seat, backset=b)))
        for b in (0.02, 0.18)
    ]
    assert results[0].channels.keys() == results[1].channels.keys()
    for name, channel in results[0].channels.items():
        assert np.array_equal(channel, results[1].channels[name]), name


@pytest.mark.parametrize("names", ["backset,foo", "backset,backset", ""])
def test_cli_bad_parameter_names_are_one_line_before_any_run(names, tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(calibration, "peak_rotation", None)
    status = main(
        [
            "calibrate",
            "--scenarios",
            str(SCENARIOS),
            "--parameters",
            names,
            "--out",
            str(tmp_path / "out"),
        ]
    )
    err = capsys.readouterr().err.splitlines()
    assert status == 2 and len(err) == 1, err
    assert err[0].startswith("rearimpact: error: calibrate --parameters ")
    assert "allowed: distinct names from backset, neck_extension_scale" in err[0]
    assert not (tmp_path / "out").exists()


def test_cli_refuses_the_shipped_folder_unless_asked(capsys, monkeypatch):
    monkeypatch.setattr(calibration, "peak_rotation", None)
    status = main(["calibrate", "--scenarios", str(SCENARIOS), "--out", str(DATA)])
    err = capsys.readouterr().err.splitlines()
    assert status == 2 and len(err) == 1 and "--replace-shipped" in err[0], err


def test_cli_leave_one_out_writes_a_table_that_reads_back(tmp_path, monkeypatch):
    monkeypatch.setattr(calibration, "peak_rotation", offset_peak)
    out = tmp_path / "out"
    with contextlib.redirect_stdout(io.StringIO()):
        status = main(
            [
                "calibrate",
                "--scenarios",
                str(SCENARIOS),
                "--workers",
                "1",
                "--max-evaluations",
                "4",
                "--leave-one-out",
                "--out",
                str(out),
            ]
        )
    assert status == 0
    table = read_table(out / "leave_one_out.csv")
    assert set(table.about) >= {"date", "model", "held", "fitted on all six"}
    assert list(table.rows[0].values) == list(calibration.DEFAULT_PARAMETERS)
    assert sorted(p.name for p in out.iterdir()) == [
        MANIFEST,
        "calibration.toml",
        "joints_calibrated.toml",
        "leave_one_out.csv",
    ]
    report = tomllib.loads((out / "calibration.toml").read_text())
    assert report["fitted_parameters"] == list(calibration.DEFAULT_PARAMETERS)
    held = [p for p in calibration.PARAMETERS if p.name not in calibration.DEFAULT_PARAMETERS]
    assert held
    for p in held:
        assert report["parameters"][p.name] == calibration.shipped_values()[p.name]


def test_cli_leave_one_out_with_fit_is_one_line_before_any_run(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(calibration, "peak_rotation", None)
    status = main(
        [
            "calibrate",
            "--scenarios",
            str(SCENARIOS),
            "--leave-one-out",
            "--fit",
            "headrest_22deg",
            "--out",
            str(tmp_path / "out"),
        ]
    )
    err = capsys.readouterr().err.splitlines()
    assert status == 2 and len(err) == 1 and "--fit or --leave-one-out" in err[0], err


def test_a_parameter_neither_fitted_nor_held_is_refused_before_any_run(monkeypatch):
    monkeypatch.setattr(calibration, "peak_rotation", None)
    with pytest.raises(calibration.CalibrationError, match=r"no value for neck_extension_stop_deg"):
        calibration.calibrate(SCENARIOS, workers=1, held={"backset": 0.1})


def test_calibrate_help_names_the_default_parameters(capsys):
    """The help text (kept free of the simulation imports) says what is fitted by default."""
    with pytest.raises(SystemExit):
        main(["calibrate", "--help"])
    help_text = " ".join(capsys.readouterr().out.split())
    assert f"(default: {','.join(calibration.DEFAULT_PARAMETERS)})" in help_text
