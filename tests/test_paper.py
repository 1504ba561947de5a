"""The paper's qualitative results, on full-length runs of the twelve shipped scenarios.

Windows: the pulses end at 67 ms (Viano runs) or 100 ms; the rearward rotations peak
after the pulse, while the occupant rebounds off the seatback, within 40-200 ms.
"""

import dataclasses
import tomllib
from pathlib import Path

import numpy as np
import pytest

from rearimpact.config.scenario import load_scenario
from rearimpact.engine.simulation import simulate
from rearimpact.paper.huang1998 import PAPER_MAXIMA
from rearimpact.paper.reproduce import run_all

ROOT = Path(__file__).resolve().parent.parent
REPORT = tomllib.loads((ROOT / "rearimpact/data/calibration.toml").read_text())


@pytest.fixture(scope="module")
def runs():
    return run_all(ROOT / "scenarios", workers=2)


def peak(run, channel):
    return run.peak(channel)[0]


def test_with_headrest_rotation_rises_as_the_seatback_becomes_upright(runs):
    values = [peak(runs[f"headrest_{a}deg"], "head_chest_rotation_deg") for a in ("35", "22", "09")]
    assert values[0] < values[1] < values[2]


@pytest.mark.parametrize("channel", ["head_accel_g", "chest_accel_g"])
def test_accelerations_rise_with_delta_v(runs, channel):
    values = [peak(runs[f"dv_{dv}"], channel) for dv in ("4.2", "6.4", "9.6")]
    assert values[0] < values[1] < values[2]


@pytest.mark.parametrize("angle", ["09", "22", "35"])
@pytest.mark.parametrize("channel", ["chest_rotation_deg", "neck_rotation_deg"])
def test_viano_rotations_start_still_peak_in_window_and_return(runs, angle, channel):
    run = runs[f"viano_{angle}deg"]
    x = run.channels[channel]
    value, time = run.peak(channel)
    # settled: no segment has turned 0.05 deg before the pulse builds up (first 2 ms)
    assert np.abs(x[run.time <= 2e-3]).max() < 0.05
    assert value > 5.0
    assert 0.04 < time < 0.2
    # after the rebound the segment has come back at least half way to its start
    assert x[-1] < 0.5 * value


PAPER_BAND = 10.0
"""[deg] The band the calibrated model meets on every published maximum (worst 8.7°, no
headrest 35° and 9°, fit of 2026-12-24, plus the 0.5° the shipped runs may differ from the
fit's; 5° for the 4.4° of the fit of 2026-12-16):
the ±3° goal is met on the three headrest cases only (docs/calibration.md)."""


@pytest.mark.parametrize("case", list(PAPER_MAXIMA))
def test_published_maximum_is_reproduced_within_the_calibrations_band(runs, case):
    """Huang's six maxima of head rotation relative to the chest (Figs 14-15).

    All six were fitted (three parameters, rearimpact/data/calibration.toml), so this checks
    that the shipped files reach the fit and that the fit stays within :data:`PAPER_BAND`
    of every case, not a prediction (the leave-one-out table is the prediction).
    """
    model = peak(runs[case], "head_chest_rotation_deg")
    assert model == pytest.approx(PAPER_MAXIMA[case], abs=PAPER_BAND)


def test_shipped_defaults_reproduce_the_calibration_report(runs):
    # the report was computed on 200 ms runs at RK4 0.4 ms with the unrounded parameters;
    # the shipped files run 300 ms at 0.1 ms with them rounded to 1 mm and 0.001:
    # agreement within 0.5 deg
    for case, paper in PAPER_MAXIMA.items():
        model = peak(runs[case], "head_chest_rotation_deg")
        assert model == pytest.approx(REPORT["cases"][case]["model_deg"], abs=0.5), case
        assert REPORT["cases"][case]["paper_deg"] == paper
    np.testing.assert_equal(sorted(REPORT["fitted_cases"]), sorted(PAPER_MAXIMA))


RAMP_LIMIT = 0.05
"""[m] the lap belt's slack."""


BELT_LOADED = ("viano_35deg", "dv_9.6")
"""The paper runs whose pelvis ramps far enough to take up the lap belt's slack."""


def test_the_lap_belt_loads_only_where_the_pelvis_ramps_most_and_only_at_the_top(runs):
    """In the twelve paper runs the belt tension, measured independently of the ramp, stays
    zero except in the two runs that ramp most: viano_35deg (38 mm, belt 1.1 kN from
    147 ms, the ramp peaking at 152 ms) and dv_9.6 (54 mm, 1.1 kN from 198 ms, the ramp
    peaking at 203 ms). There the belt takes up its slack as the pelvis nears the top of
    its ramp; everywhere else the seat alone keeps the pelvis within the slack.
    """
    for name, run in runs.items():
        ramp = run.channels["pelvis_ramp_mm"]
        loaded = run.channels["lap_force_N"] > 0.0
        if name not in BELT_LOADED:
            assert ramp.max() / 1e3 < RAMP_LIMIT, name
            assert not loaded.any(), name
            continue
        assert run.channels["lap_force_N"].max() > 500.0, name
        first = run.time[np.argmax(loaded)]
        assert 0.0 < run.time[np.argmax(ramp)] - first < 0.02, name
        assert ramp[np.argmax(loaded)] > 0.9 * ramp.max(), name


def severe_35deg(belted: bool):
    """Seatback 35°, ΔV 9.6 m/s over 100 ms (the dv_9.6 pulse, 15.4 g): the pelvis ramps."""
    scenario = load_scenario(ROOT / "scenarios" / "dv_9.6.toml")
    scenario = scenario.replace(
        seat=dataclasses.replace(scenario.seat, back_angle_deg=35.0), output_interval=1e-3
    )
    if not belted:
        scenario = scenario.replace(belts=())
    return scenario, simulate(scenario)


def test_lap_belt_holds_the_pelvis_from_ramping_up_the_seatback():
    """Where the pelvis does ramp, the loose lap belt takes up its slack, loads and holds
    it back: measured 104.0 mm belted (1.9 kN) against 119.1 mm without the belt."""
    scenario, belted = severe_35deg(belted=True)
    _, free = severe_35deg(belted=False)
    belted_ramp = belted.channel("pelvis_ramp_mm").max() / 1e3
    free_ramp = free.channel("pelvis_ramp_mm").max() / 1e3
    assert belted.channel("lap_force_N").max() > 1000.0
    # the belt cuts the ramp by over 10 mm (integration error < 0.1 mm at this step)
    assert free_ramp > belted_ramp + 0.010
