"""The ``rearimpact run`` command line, called in-process through ``main(argv)``.

Every user error must exit with status 2 after one ``rearimpact: error:`` line on stderr and
leave no result files; one short real run (20 ms after 50 ms of settling, a few seconds)
checks the summary, the files written and their reload.
"""

from __future__ import annotations

import contextlib
import csv
import io
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from helpers.cli import LAP, RESULT_FILES, SHORT, URDF, assert_clean_failure, write

import rearimpact
import rearimpact.engine.simulation
from rearimpact.cli import main
from rearimpact.outputs import MANIFEST

CHANNELS = (
    "chest_rotation_deg",
    "neck_rotation_deg",
    "head_chest_rotation_deg",
    "head_accel_g",
    "chest_accel_g",
    "lap_force_N",
    "seat_pan_force_N",
    "seatback_force_N",
)


def test_short_run_ran_what_the_edited_file_asks(short_run):
    """The run, not the text: 20 ms after 50 ms of settling, sampled every 1 ms, with the
    checkout's occupant (a replace that missed would leave the 300 ms file running)."""
    result = short_run[4]
    np.testing.assert_allclose(result.time, np.linspace(0.0, 0.02, 21), rtol=0, atol=1e-12)
    assert result.metadata["settle_time_s"] == 0.05
    assert Path(result.metadata["occupant"]) == URDF


def zero_mass_urdf(tmp_path: Path) -> Path:
    text = URDF.read_text()
    first_mass = text.index("<mass value=")
    end = text.index("/>", first_mass)
    return write(tmp_path, text[:first_mass] + '<mass value="0.0" ' + text[end:], "zero.urdf")


BAD_SCENARIOS = {
    "unknown key": (
        SHORT.replace("[occupant]", "colour = 1\n\n[occupant]"),
        "unknown key 'colour'",
    ),
    "bad TOML": (SHORT.replace("[seat]", "[seat"), "not valid TOML"),
    "missing urdf": (
        SHORT.replace(URDF.as_posix(), "nowhere.urdf"),
        "occupant.urdf = 'nowhere.urdf'; allowed: an existing file",
    ),
    "unknown contact link": (
        SHORT.replace(LAP, f'[contact.seat_pan]\nlinks = ["pelvis", "tail"]\n\n{LAP}'),
        "the seat_pan contact needs a link named 'tail'",
    ),
    "divergence": (
        SHORT.replace("step = 4e-4", "step = 1e-2").replace(
            LAP, f"[contact.seatback]\nK0 = 1e9\n\n{LAP}"
        ),
        "integration diverged",
    ),
}


@pytest.mark.parametrize("case", BAD_SCENARIOS)
def test_bad_scenario_exits_2_and_writes_nothing(tmp_path, capsys, case):
    text, expected = BAD_SCENARIOS[case]
    path = write(tmp_path, text)
    out = tmp_path / "out"
    status = main(["run", str(path), "--out", str(out)])
    message = assert_clean_failure(tmp_path, out, status, capsys.readouterr())
    assert expected in message


def test_broken_occupant_exits_2_with_model_error(tmp_path, capsys):
    scenario = write(tmp_path, SHORT)
    urdf = zero_mass_urdf(tmp_path)
    out = tmp_path / "out"
    status = main(["run", str(scenario), "--occupant", str(urdf), "--out", str(out)])
    message = assert_clean_failure(tmp_path, out, status, capsys.readouterr())
    assert message.startswith(f"{urdf}:"), message
    assert "link 'pelvis' mass = 0.0; allowed: a number in (0, 1000] [kg]" in message


def test_unparsable_occupant_exits_2(tmp_path, capsys):
    scenario = write(tmp_path, SHORT)
    urdf = write(tmp_path, "<robot", "broken.urdf")
    out = tmp_path / "out"
    status = main(["run", str(scenario), "--occupant", str(urdf), "--out", str(out)])
    message = assert_clean_failure(tmp_path, out, status, capsys.readouterr())
    assert message.startswith(f"{urdf.resolve()}: cannot parse URDF"), message


def test_nonexistent_scenario_is_an_argparse_error(tmp_path, capsys):
    missing = tmp_path / "absent.toml"
    with pytest.raises(SystemExit) as info:
        main(["run", str(missing), "--out", str(tmp_path / "out")])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert f"no such file: {missing}" in err
    assert "Traceback" not in err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("cases", ["headrest_22deg,bogus", "", "headrest_22deg,headrest_22deg"])
def test_calibrate_with_bad_fit_cases_exits_2_naming_the_allowed(tmp_path, capsys, cases):
    with pytest.raises(SystemExit) as info:
        main(["calibrate", "--fit", cases, "--out", str(tmp_path / "out")])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert f"--fit: {cases!r}: expected distinct cases from headrest_35deg" in err
    assert "Traceback" not in err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    ("argv", "line"),
    [
        (
            [],
            "rearimpact: error: the following arguments are required: command; see "
            "'rearimpact --help'",
        ),
        (
            ["run"],
            "rearimpact: error: run: the following arguments are required: scenario; see "
            "'rearimpact run --help'",
        ),
        (
            ["run", "viano_22deg", "--bogus"],
            "rearimpact: error: unrecognized arguments: --bogus; see 'rearimpact --help'",
        ),
        (
            ["sweep", "paper_unknowns", "--workers", "two"],
            "rearimpact: error: sweep: argument --workers: expected a positive integer, got 'two'; "
            "see 'rearimpact sweep --help'",
        ),
    ],
)
def test_a_usage_error_is_one_line_and_exit_2(capsys, argv, line):
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 2
    assert capsys.readouterr().err == line + "\n"


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    """Run the short scenario once; return (status, stdout, stderr, out dir, Result)."""
    tmp = tmp_path_factory.mktemp("run")
    scenario = write(tmp, SHORT)
    out = tmp / "out"
    captured = []

    def recording_simulate(*args, **kwargs):
        captured.append(real_simulate(*args, **kwargs))
        return captured[-1]

    real_simulate = rearimpact.engine.simulation.simulate
    stdout, stderr = io.StringIO(), io.StringIO()
    with (
        pytest.MonkeyPatch.context() as mp,
        contextlib.redirect_stdout(stdout),
        contextlib.redirect_stderr(stderr),
    ):
        mp.setattr(rearimpact.engine.simulation, "simulate", recording_simulate)
        status = main(["run", str(scenario), "--out", str(out)])
    assert len(captured) == 1, "the CLI did not go through rearimpact.engine.simulation.simulate"
    return status, stdout.getvalue(), stderr.getvalue(), out, captured[0]


def test_run_succeeds_and_prints_summary(short_run):
    status, stdout, stderr, out, _ = short_run
    assert status == 0, stderr
    assert "Traceback" not in stderr
    lines = stdout.splitlines()
    pulse = [line for line in lines if line.startswith("pulse:")]
    assert len(pulse) == 1, stdout
    assert "delta-V 4.20 m/s" in pulse[0]
    assert "peak 10.00 g" in pulse[0]
    assert any(line.startswith("energy residual") for line in lines), stdout
    assert any(line.startswith("viano_22deg: simulated 20 ms") for line in lines), stdout
    assert str(out / "result.npz") in lines[-1]


def test_run_writes_channels_csv(short_run):
    _, _, _, out, result = short_run
    assert sorted(p.name for p in out.iterdir()) == sorted([*RESULT_FILES, MANIFEST])
    assert not list(out.parent.glob(".rearimpact-*")), "staging directory left behind"
    with (out / "channels.csv").open(newline="") as handle:
        rows = list(csv.reader(handle))
    header = rows[0]
    assert header[0] == "time_s"
    missing = [name for name in CHANNELS if name not in header]
    assert not missing, f"channels.csv lacks {missing}"
    data = np.array(rows[1:], dtype=float)
    # 20 ms at 1 ms intervals: 21 samples; times are exact multiples up to rounding
    assert data.shape[0] == 21
    np.testing.assert_allclose(data[:, 0], np.linspace(0.0, 0.02, 21), rtol=0, atol=1e-12)
    # floats are written with repr, so the CSV holds the channels exactly
    for name in CHANNELS:
        np.testing.assert_array_equal(
            data[:, header.index(name)], result.channels[name], err_msg=name
        )


def test_saved_result_reloads_equal(short_run):
    _, _, _, out, result = short_run
    loaded = rearimpact.Result.load(out)
    np.testing.assert_array_equal(loaded.time, result.time)
    # result.npz stores the other arrays as float32: each value within 2^-24 of the run's
    for name in ("q", "v", "a", "joint_position", "com_acceleration", "body_rotation", "sled"):
        np.testing.assert_allclose(
            getattr(loaded, name), getattr(result, name), rtol=2.0**-24, atol=0.0, err_msg=name
        )
    assert list(loaded.body_names) == list(result.body_names)
    assert loaded.channels.keys() == result.channels.keys()
    for name, values in result.channels.items():
        np.testing.assert_allclose(
            loaded.channels[name], values, rtol=2.0**-24, atol=0.0, err_msg=name
        )
    for name, values in result.energy.items():
        np.testing.assert_allclose(
            loaded.energy[name], values, rtol=2.0**-24, atol=0.0, err_msg=name
        )
    assert loaded.metadata == result.metadata


@pytest.mark.skipif(shutil.which("rearimpact") is None, reason="console script not installed")
def test_console_script_exits_2_on_bad_scenario(tmp_path):
    path = write(tmp_path, SHORT.replace('method = "rk4"', 'method = "euler"'))
    proc = subprocess.run(
        ["rearimpact", "run", str(path), "--out", str(tmp_path / "out")],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.splitlines() == [
        f"rearimpact: error: {path.resolve()}: integrator.method = 'euler'; "
        "allowed: one of rk4, dopri5"
    ]
    assert not (tmp_path / "out").exists()


ENERGY_MESSAGE = (
    "the energy balance does not close: residual 41.2 J is 3.1 % of the pulse "
    "work 1329 J (allowed 1 %); use a smaller [integrator] step or tolerance"
)


class FakeTTY(io.StringIO):
    def isatty(self):
        return True


def test_energy_balance_failure_exits_2_and_writes_nothing(tmp_path, capsys, monkeypatch):
    def simulate(sim, progress=None):
        raise rearimpact.SimulationError(f"{sim.scenario.path}: {ENERGY_MESSAGE}")

    monkeypatch.setattr(rearimpact.engine.simulation, "simulate", simulate)
    path = write(tmp_path, SHORT)
    out = tmp_path / "out"
    status = main(["run", str(path), "--out", str(out)])
    message = assert_clean_failure(tmp_path, out, status, capsys.readouterr())
    assert message == f"{path.resolve()}: {ENERGY_MESSAGE}"


def test_run_draws_a_bar_per_phase_on_a_terminal(tmp_path, monkeypatch):
    def simulate(sim, progress=None):
        for phase in ("settling", "event", "recording"):
            for fraction in (0.0, 0.5, 1.0):
                progress(phase, fraction)
        raise rearimpact.SimulationError(ENERGY_MESSAGE)

    monkeypatch.setattr(rearimpact.engine.simulation, "simulate", simulate)
    monkeypatch.setattr(sys, "stderr", FakeTTY())
    status = main(["run", str(write(tmp_path, SHORT)), "--out", str(tmp_path / "out")])
    text = sys.stderr.getvalue()
    assert status == 2
    lines = [line.split("\r")[-1] for line in text.rstrip("\n").split("\n")]
    assert [line.split("|")[0] for line in lines[:3]] == [
        f"viano_22deg {phase}: 100%" for phase in ("settling", "event", "recording")
    ]
    assert lines[3:] == [f"rearimpact: error: {ENERGY_MESSAGE}"]
