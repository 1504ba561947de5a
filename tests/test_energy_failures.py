"""A run whose energy account does not hold is a failure in run, sweep, calibrate, reproduce.

Provoked for real, not by a stand-in: RK4 at 2.5 ms over a 40 ms run without settling
leaves an element's energy defect above the allowed 1e-4 of the pulse work in every
shipped scenario (the floor's 0.02 J, 3.5e-4, in headrest_22deg; larger steps diverge
first, the contact friction's 1 ms load lag being stiff for RK4 beyond about 2.8 ms).
headrest_22deg at 2 ms closes the account, so the sweep has one case of each. The
refusal reruns at half the step, where the defect falls more than fourfold, so it names
the integration as the cause.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from rearimpact.cli import main
from rearimpact.config.integrator_settings import IntegratorSettings
from rearimpact.exceptions import RearImpactError
from rearimpact.paper import calibration
from rearimpact.paper.reproduce import run_all
from rearimpact.studies.results_table import TABLE, read_table

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"
BASE = SCENARIOS / "headrest_22deg.toml"
COARSE = dict(
    duration=0.04,
    output_interval=0.01,
    settle_time=0.0,
    integrator=IntegratorSettings("rk4", 2.5e-3),
)
ENERGY = "% of the pulse work"
CAUSE = "the cause is the integration: at half the step"


def test_cli_run_exits_2_in_one_line_and_writes_nothing(tmp_path, capsys):
    text = (
        f'base = "{BASE.as_posix()}"\n[simulation]\nduration = 0.04\n'
        "output_interval = 0.01\nsettle_time = 0.0\n[integrator]\nstep = 0.0025\n"
    )
    scenario = tmp_path / "coarse.toml"
    scenario.write_text(text)
    out = tmp_path / "out"
    assert main(["run", str(scenario), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"rearimpact: error: {scenario}: " in err[0], err
    assert ENERGY in err[0] and CAUSE in err[0], err
    assert not out.exists()


def test_sweep_records_the_case_as_failed_and_goes_on(tmp_path, capsys):
    study = tmp_path / "study.toml"
    study.write_text(
        f'name = "e"\nbase = "{BASE.as_posix()}"\n[fixed]\n'
        '"simulation.duration" = 0.04\n"simulation.output_interval" = 0.01\n'
        '"simulation.settle_time" = 0.0\n[design]\ntype = "grid"\n'
        '[design.parameters]\n"integrator.step" = [0.0025, 0.002]\n'
        '[[metrics]]\nchannel = "head_chest_rotation_deg"\n'
    )
    out = tmp_path / "out"
    assert main(["sweep", str(study), "--out", str(out), "--workers", "1"]) == 1
    assert "1 of 2 ok, 1 failed" in capsys.readouterr().out
    columns, rows = read_table(out / TABLE)
    row = {r[0]: dict(zip(columns, r, strict=True)) for r in rows}
    assert row["case_0000"]["status"] == "failed"
    assert row["case_0000"]["error"].startswith(f"SimulationError: {BASE}: ")
    assert ENERGY in row["case_0000"]["error"]
    assert row["case_0000"]["head_chest_rotation_deg_max"] == ""
    assert row["case_0001"]["status"] == "ok" and row["case_0001"]["error"] == ""
    assert row["case_0001"]["head_chest_rotation_deg_max"] != ""


def test_reproduce_fails_in_one_line_naming_the_scenario():
    with pytest.raises(RearImpactError) as info:
        run_all(SCENARIOS, workers=2, overrides=COARSE)
    message = str(info.value)
    assert message.startswith("reproduce: scenario ") and ENERGY in message, message
    assert "\n" not in message


def test_calibrate_fails_in_one_line_naming_the_case(monkeypatch):
    # peak_rotation applies FAST_RUN to every case; the pool forks after this
    monkeypatch.setattr(calibration, "FAST_RUN", COARSE)
    with pytest.raises(RearImpactError) as info:
        calibration.calibrate(SCENARIOS, workers=1, max_evaluations=2)
    message = str(info.value)
    assert message.startswith("calibrate: case ") and ENERGY in message, message
    assert "\n" not in message
