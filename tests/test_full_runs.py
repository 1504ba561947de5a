"""Short runs of the full occupant: a 3-point belt, DOPRI5 against fine RK4, progress calls.

Each run starts from the posed configuration with no settling (as the seat tests do), so
it takes a fraction of a second once compiled.
"""

import itertools
from pathlib import Path

import numpy as np
import pytest
from helpers.models import ConstantPulse

import rearimpact
from rearimpact.config.integrator_settings import IntegratorSettings
from rearimpact.forces.belt import BeltLaw, BeltSpec
from rearimpact.forces.element_type import PointSpec

SCENARIO = Path(__file__).resolve().parent.parent / "scenarios" / "viano_22deg.toml"

SHOULDER = BeltSpec(
    "shoulder",
    BeltLaw(),
    (
        PointSpec((-0.25, 0.25, 0.75)),  # D-ring above and behind the left shoulder
        PointSpec((0.10, 0.10, 0.12), "chest"),  # over the left collarbone
        PointSpec((0.10, -0.10, -0.05), "chest"),  # across to the lower right ribs
        PointSpec((-0.05, -0.25, -0.10)),  # buckle by the right hip
    ),
)
"""A shoulder belt with no slack, completing the scenario's lap belt to a 3-point belt."""


def _short(**changes):
    return rearimpact.load_scenario(SCENARIO).replace(
        **{"duration": 0.03, "settle_time": 0.0, "output_interval": 1e-3, **changes}
    )


@pytest.fixture(scope="module")
def braking():
    """A 10 g deceleration (the occupant lurches forward into the belts), with and without
    the shoulder belt."""
    scenario = _short(pulse=ConstantPulse(value=-98.1, length=1.0))
    return (
        rearimpact.simulate(scenario),
        rearimpact.simulate(scenario.replace(belts=(*scenario.belts, SHOULDER))),
    )


def _chest_forward(result):
    x = result.com_kinematics("B1")[0][:, result.body_index("chest"), 0]
    return x - x[0]


def test_shoulder_belt_loads_and_holds_the_chest_back(braking):
    lap_only, three_point = braking
    tension = three_point.channel("shoulder_force_N")
    assert tension[0] == 0.0 and tension[-1] > 1000.0
    # unbelted the chest moves 44 mm forward in 30 ms; the belt takes about a sixth of that
    free, held = _chest_forward(lap_only)[-1], _chest_forward(three_point)[-1]
    assert free > 0.03
    assert held < free - 0.004


def test_shoulder_belt_tension_follows_the_webbing_law_while_it_stretches(braking):
    """``T = k_strain·(L - L0)/L0`` while the webbing lengthens faster than ``v_switch``
    (the loading branch; no damping); ``L0`` is the length at t = 0 (no slack, no
    settling). Only the recorded length enters, so the check is the law itself."""
    result = braking[1]
    length = result.channel("shoulder_length_m")
    rate = np.gradient(length, result.time)
    loading = rate > 2 * SHOULDER.law.v_switch
    assert loading.sum() > 10
    expected = SHOULDER.law.k_strain * (length / length[0] - 1.0)
    np.testing.assert_allclose(
        result.channel("shoulder_force_N")[loading], expected[loading], rtol=1e-9
    )


def test_dopri5_on_the_full_occupant_agrees_with_fine_rk4():
    """30 ms of the rear pulse with DOPRI5 at its shipped tolerances (rtol 1e-5) and with
    RK4 at 25 µs (a quarter of the shipped step; RK4's error there is below 1e-5 deg).

    Tolerances are 30x (rotations), 8x (accelerations) and 60x (forces, 0.5 % of the
    6 kN seatback peak) the differences measured when this test was written.
    """
    reference = rearimpact.simulate(_short(integrator=IntegratorSettings("rk4", 2.5e-5)))
    adaptive = rearimpact.simulate(_short(integrator=IntegratorSettings("dopri5", 1e-4)))
    assert adaptive.metadata["integrator"] == "dopri5"
    assert adaptive.metadata["steps"] < reference.metadata["steps"] / 10
    for name, tolerance in (
        ("chest_rotation_deg", 1e-3),
        ("neck_rotation_deg", 1e-3),
        ("head_accel_g", 0.01),
        ("chest_accel_g", 0.01),
        ("seatback_force_N", 30.0),
        ("seat_pan_force_N", 30.0),
    ):
        np.testing.assert_allclose(
            adaptive.channel(name), reference.channel(name), atol=tolerance, rtol=0, err_msg=name
        )
    assert reference.channel("chest_rotation_deg")[-1] > 1.0  # the chest did move


PHASES = ("settling", "event", "recording")


@pytest.fixture(scope="module")
def progress_calls():
    calls = []
    scenario = _short(duration=0.005, output_interval=1e-4, settle_time=0.0123)
    rearimpact.simulate(scenario, progress=lambda phase, fraction: calls.append((phase, fraction)))
    return calls


def test_progress_reports_each_phase_once_in_order_with_rising_fractions(progress_calls):
    groups = [
        (phase, [f for _, f in calls])
        for phase, calls in itertools.groupby(progress_calls, key=lambda c: c[0])
    ]
    assert [phase for phase, _ in groups] == list(PHASES)
    for phase, fractions in groups:
        assert len(fractions) > 5, phase
        assert all(0.0 <= f <= 1.0 for f in fractions), phase
        assert all(b >= a for a, b in itertools.pairwise(fractions)), phase
    ends = {phase: fractions[-1] for phase, fractions in groups}
    # settling and the event report the time reached over their length: 1 at the end
    assert ends["settling"] == pytest.approx(1.0, abs=1e-12)
    assert ends["event"] == pytest.approx(1.0, abs=1e-12)


def test_progress_recording_reports_done(progress_calls):
    assert progress_calls[-1] == ("recording", 1.0)
