"""Settling must end settled: the fastest body's speed at t = 0, reported and checked.

``rest_speed`` is checked against closed forms on small Pinocchio models written here;
``check_rest`` against its limits; a real run's reported speed against the mass-centre
velocities the recorder computes on its own path (``Result.com_velocity`` at t = 0); and
the backset range ends where the occupant still comes to rest (issue 27: -0.05 m did
not).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from helpers.cli import SHORT, write

from rearimpact.config.scenario import load_scenario
from rearimpact.engine.rest_check import (
    MOVING_LIMIT,
    SETTLED_SPEED,
    Rest,
    check_rest,
    rest_speed,
)
from rearimpact.engine.simulation import simulate
from rearimpact.exceptions import RearImpactError, SimulationError

LEVER = np.array([0.0, 0.0, -0.4])  # [m] mass centre below the hinge
SHIPPED = Path(__file__).resolve().parents[1] / "scenarios"


def pendulum() -> pin.Model:
    """A body on a hinge about y, its mass centre 0.4 m below the hinge, 1 m above ground."""
    model = pin.Model()
    joint = model.addJoint(
        0, pin.JointModelRY(), pin.SE3(np.eye(3), np.array([0, 0, 1.0])), "hinge"
    )
    model.appendBodyToJoint(joint, pin.Inertia(2.0, LEVER, np.eye(3) * 0.01), pin.SE3.Identity())
    return model


def test_a_turning_pendulum_moves_at_omega_times_its_lever():
    model = pendulum()
    speed, body = rest_speed(model, np.array([0.3]), np.array([0.5]))
    assert body == "hinge"
    assert speed == pytest.approx(0.5 * 0.4, rel=1e-12)


def test_a_free_body_moves_at_its_velocity_plus_the_turning_of_its_lever():
    model = pin.Model()
    joint = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root")
    model.appendBodyToJoint(
        joint, pin.Inertia(5.0, np.array([0.1, 0.0, 0.0]), np.eye(3) * 0.1), pin.SE3.Identity()
    )
    q = pin.neutral(model)
    v = np.array([0.3, 0.0, 0.0, 0.0, 0.0, 2.0])  # [m/s] along x, [rad/s] about z
    speed, _ = rest_speed(model, q, v)
    # mass centre at +0.1 m x turning about z at 2 rad/s: +0.2 m/s along y
    assert speed == pytest.approx(np.hypot(0.3, 0.2), rel=1e-12)


def test_a_start_at_rest_passes_and_counts_as_settled():
    rest = check_rest(pendulum(), np.zeros(1), np.zeros(1), 0.4, "s.toml")
    assert rest.speed == 0.0 and rest.settled
    assert "(settled: at most 30 mm/s)" in rest.summary_line()


def test_a_slow_drift_runs_with_a_warning_in_the_summary():
    omega = (SETTLED_SPEED + MOVING_LIMIT) / 2 / 0.4
    rest = check_rest(pendulum(), np.zeros(1), np.array([omega]), 0.4, "s.toml")
    assert not rest.settled
    assert rest.summary_line().startswith(
        "warning: not settled: settling: 0.4 s; at t = 0 the fastest body (hinge) moves at 265 mm/s"
    )


def test_a_body_plainly_still_moving_is_refused_naming_settle_time():
    omega = 1.01 * MOVING_LIMIT / 0.4
    with pytest.raises(
        SimulationError,
        match=r"s.toml: \[simulation\] settle_time = 0.4: the "
        r"occupant is not settled at its end \(hinge moves at 0.505 m/s; "
        r"allowed at most 0.5 m/s\); allowed: ",
    ):
        check_rest(pendulum(), np.zeros(1), np.array([omega]), 0.4, "s.toml")


def test_no_settling_is_said_and_never_counts_as_settled():
    rest = check_rest(pendulum(), np.zeros(1), np.array([10.0]), 0.0, "s.toml")
    assert not rest.settled
    assert rest.summary_line().startswith("settling: off ([simulation] settle_time = 0)")


def test_metadata_reads_back():
    rest = Rest(0.0123, "upper_neck", 0.4)
    assert Rest.from_json(rest.to_json()) == rest


def test_a_run_reports_the_speed_the_recorder_sees_at_t0(tmp_path):
    result = simulate(load_scenario(write(tmp_path, SHORT)))
    entry = result.metadata["settling"]
    speeds = np.linalg.norm(result.com_velocity[0], axis=1)
    assert entry["speed_m_s"] == pytest.approx(float(speeds.max()), rel=1e-9, abs=1e-12)
    assert entry["body"] == str(result.joint_names[int(np.argmax(speeds))])
    assert entry["settle_time_s"] == 0.05


def test_the_most_negative_allowed_backset_starts_settled():
    """-0.03 m: the headrest face in front of the head pushes it forward while settling;
    the occupant comes to rest all the same."""
    scenario = load_scenario("scenarios/headrest_22deg.toml")
    edge = scenario.replace(
        seat=dataclasses.replace(scenario.seat, backset=-0.03),
        duration=0.001,
        output_interval=0.001,
    )
    rest = Rest.from_json(simulate(edge).metadata["settling"])
    assert rest.settled, rest.summary_line()


def test_a_backset_the_occupant_does_not_settle_from_is_refused_naming_the_key(tmp_path):
    text = SHORT.replace("[seat]\n", "[seat]\nbackset = -0.05\n", 1)
    assert "backset = -0.05" in text
    with pytest.raises(RearImpactError, match=r"seat.backset.*-0.05.*allowed.*-0.03"):
        load_scenario(write(tmp_path, text))


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(p.stem for p in SHIPPED.glob("*.toml")))
def test_every_shipped_scenario_starts_settled(name):
    """The settling check's own bound (30 mm/s) on every shipped scenario's start (with the
    tone at the neck alone the three 9° seatbacks started at 90 mm/s, docs/neck.md)."""
    scenario = load_scenario(SHIPPED / f"{name}.toml").replace(
        duration=0.001, output_interval=0.001
    )
    rest = Rest.from_json(simulate(scenario).metadata["settling"])
    assert rest.settled, rest.summary_line()
