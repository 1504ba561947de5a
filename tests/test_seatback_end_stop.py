"""The seatback's end stop: its law against its equation, its energy, and runs that hit it.

Issue 27: a recliner of yield 200 N·m let the seatback open to 94° from vertical, and
values of 1e-300 to 152°, through the floor. The stop holds it at its angle (90° from
vertical by default) and the run summary says the seat left the plausible range.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers.models import ConstantPulse
from helpers.recliner import BACK_ANGLE, RK4, YIELDING, seatback_alone

from rearimpact.config.scenario import load_scenario, read_scenario_data, scenario_from_data
from rearimpact.engine.dynamics import OccupantDynamics
from rearimpact.engine.integrators import integrate
from rearimpact.engine.simulation import build
from rearimpact.exceptions import ScenarioError
from rearimpact.forces.recliner import (
    PLAUSIBLE_ROTATION_DEG,
    STOP_ANGLE_DEG,
    EndStop,
    Recliner,
    ReclinerLaw,
    ReclinerSpec,
)
from rearimpact.report.summary import seatback_lines

STOP = EndStop(angle=0.5, stiffness=1.0e5, damping=2.0e3)


@pytest.mark.parametrize(
    ("angle", "rate", "expected"),
    [
        (0.4, 3.0, 0.0),  # short of the stop: nothing
        (0.5, 3.0, 0.0),  # at the stop: nothing
        (0.51, 0.0, 1.0e5 * 0.01),  # pressed, at rest: k_s·δ = 1000 N·m
        (0.51, 2.0, 1.0e5 * 0.01 + 4.0e3),  # going in: k_s·δ + c_s·δ̇ = 5000 N·m
        (0.51, -0.25, 1.0e5 * 0.01 - 500.0),  # leaving slowly: 500 N·m
        (0.51, -1.0, 0.0),  # leaving fast: k_s·δ + c_s·δ̇ < 0, held at 0
    ],
)
def test_stop_moment_is_its_equation(angle, rate, expected):
    assert STOP.moment(angle, rate) == pytest.approx(expected, rel=1e-12, abs=1e-9)


def test_stop_energy_is_half_k_delta_squared():
    assert STOP.energy(0.45) == 0.0
    assert STOP.energy(0.52) == pytest.approx(0.5 * 1.0e5 * 0.02**2, rel=1e-12)


def test_stop_returns_what_it_stores_and_only_dissipates():
    """Along a swing into the stop and out (δ(t) = A·sin(πt/T), every rate sign), the
    elastic part's work equals the change of ``energy`` and the rest of the stop's work
    is never negative at any instant; over the whole swing it is the work done."""
    times = np.linspace(0.0, 0.05, 200_001)
    angle = STOP.angle + 0.03 * np.sin(np.pi * times / 0.05)
    rate = np.gradient(angle, times)
    moment = np.array([STOP.moment(a, r) for a, r in zip(angle, rate, strict=True)])
    elastic = STOP.stiffness * np.maximum(angle - STOP.angle, 0.0)
    dissipative_power = (moment - elastic) * rate
    assert np.all(dissipative_power >= -1e-9)
    work = np.trapezoid(moment * rate, times)
    stored_change = STOP.energy(angle[-1]) - STOP.energy(angle[0])
    elastic_work = np.trapezoid(elastic * rate, times)
    # trapezoid rule on 2e5 intervals of a smooth swing: relative error ~1e-9
    assert elastic_work == pytest.approx(stored_change, abs=1e-6)
    assert work - stored_change == pytest.approx(np.trapezoid(dissipative_power, times), rel=1e-6)
    assert work - stored_change > 0.0


def test_a_free_seatback_comes_to_rest_on_its_stop(tmp_path):
    """A seatback on a recliner that holds nothing (1e-9 N·m), its stop at 60° from
    vertical, pushed rearward by a constant 20 g field (gravity off), ends at rest on the
    stop, which then carries the field's moment about O, by hand: the force -m·a·x̂ at the
    mass centre (x_c, z_c) has the moment m·a·z_c about -y (rearward positive), z_c the
    mass centre's height at the stop angle; the stop's depth is that over k_s."""
    spec = ReclinerSpec(
        "recliner",
        ReclinerLaw(yield_moment=1e-9, stiffness=1e-9, unloading_stiffness=1e-9),
        stop_angle_deg=60.0,
    )
    model, _ = seatback_alone(tmp_path, spec, elements=False)
    stop = spec.end_stop(BACK_ANGLE)
    assert stop.angle == pytest.approx(math.radians(60.0 - BACK_ANGLE), rel=1e-15)
    recliner = Recliner("recliner", spec.law, model.getJointId("seatback"), stop)
    accel = 20 * 9.81
    dynamics = OccupantDynamics(
        model, [recliner], ConstantPulse(value=accel, length=10.0), gravity=np.zeros(3)
    )
    q0, v0 = np.zeros(1), np.zeros(1)
    dynamics.kinematics(0.0, q0, v0)
    memory = dynamics.settled(dynamics.initial_memory())
    traj = integrate(dynamics, RK4, q0, v0, np.linspace(0.0, 2.0, 201), memory)
    depth = 0.0
    for _ in range(20):  # the depth (2 mrad) lowers the mass centre: solve δ = m·a·z_c/k_s
        theta = math.radians(60.0) + depth
        z_c = spec.com_height * math.cos(theta) - spec.com_behind * math.sin(theta)
        expected = spec.mass * accel * z_c  # [N·m], about 206 N·m
        depth = expected / stop.stiffness
    # at rest after 2 s on a stop damped at ζ ≈ 2.7 (1.4 kg·m² about O): no motion left
    assert traj.q[-1, 0] == pytest.approx(stop.angle + depth, abs=1e-8)
    assert abs(traj.v[-1, 0]) < 1e-6
    kin = dynamics.kinematics(2.0, traj.q[-1], traj.v[-1])
    held = recliner.channels(kin, traj.memory[-1])["recliner_stop_moment_Nm"]
    assert held == pytest.approx(expected, rel=1e-5)


def test_a_stop_short_of_the_design_angle_is_refused_naming_the_key(tmp_path):
    data = read_scenario_data(YIELDING)
    data["seat"]["recliner"]["stop_angle_deg"] = 20.0
    with pytest.raises(
        ScenarioError,
        match=r"seat.recliner.stop_angle_deg = 20(\.0)?; "
        r"allowed: an angle from vertical behind the seatback's design angle "
        r"25 deg",
    ):
        build(scenario_from_data(data, YIELDING))


def test_a_stop_past_horizontal_is_refused_by_the_reader():
    data = read_scenario_data(YIELDING)
    data["seat"]["recliner"]["stop_angle_deg"] = 120.0
    with pytest.raises(ScenarioError, match=r"stop_angle_deg = 120"):
        scenario_from_data(data, YIELDING)


@pytest.fixture(scope="module")
def collapsing_run():
    """Issue 27's nonsense recliner (1e-300) under the Euro NCAP high pulse, 300 ms."""
    from rearimpact.engine.simulation import simulate

    high = YIELDING.parent / "euroncap_high.toml"
    data = read_scenario_data(high)
    data["seat"]["recliner"] = {
        "yield_moment": 1e-300,
        "stiffness": 1e-300,
        "unloading_stiffness": 1e-300,
    }
    # the stop's impact needs it: at 0.1 ms the residual is 1.1e-4 of the pulse work, above
    # the 1e-4 allowed (0.16 J, 0.033 J at 0.05 ms)
    data["integrator"] = {"method": "rk4", "step": 5e-5}
    return simulate(scenario_from_data(data, high))


def test_a_recliner_that_holds_nothing_stops_at_the_stop(collapsing_run):
    """The seatback ends within 3° of the stop (k_s = 1e5 N·m/rad holds the occupant's
    ~1.3 kN·m with 0.7°), never through it, and the run's energy check (simulate's) passed."""
    design = load_scenario(YIELDING.parent / "euroncap_high.toml").seat.back_angle_deg
    absolute = design + collapsing_run.channels["recliner_rotation_deg"]
    assert STOP_ANGLE_DEG - 3.0 < absolute[-1] < STOP_ANGLE_DEG + 3.0
    assert np.max(absolute) < STOP_ANGLE_DEG + 3.0
    assert np.max(collapsing_run.channels["recliner_stop_moment_Nm"]) > 0.0


def test_its_summary_says_the_seat_left_the_plausible_range(collapsing_run):
    lines = seatback_lines(collapsing_run)
    assert len(lines) == 2
    assert lines[0].startswith("warning: the seatback turned ")
    assert f"beyond the {PLAUSIBLE_ROTATION_DEG:g} deg at which Euro NCAP caps" in lines[0]
    assert lines[1].startswith("warning: the seatback reached its end stop")


def test_a_seat_within_range_has_no_warning():
    from rearimpact.engine.simulation import simulate

    quick = load_scenario(YIELDING).replace(duration=0.05, output_interval=1e-3)
    assert seatback_lines(simulate(quick)) == []
