"""Belt element against hand-computed values.

Tolerances of 1e-12 relative are floating-point round-off on a few operations.
"""

import dataclasses
import functools

import numpy as np
import pytest
from helpers.kinematics import kin_for as kinematics

from rearimpact.exceptions import NotAppliedError, ScenarioError
from rearimpact.forces.belt import Belt, BeltLaw
from rearimpact.forces.element_type import BodyPoint

RTOL = 1e-12
kin_for = functools.partial(kinematics, joint_ids=(4,))
"""Kinematics of slot joint 4 (the body these elements hang on) unless told otherwise."""
K = 1.4e5  # [N], the default k_strain


def straight(law=None):
    """Anchor at the origin, body point at the origin of joint 4, measured at x = 1 m."""
    law = BeltLaw(slack=0.1) if law is None else law
    path = [BodyPoint((0, 0, 0)), BodyPoint((0, 0, 0), body=4)]
    belt = Belt.measured("lap", law, path, kin_for([1.0, 0, 0]))
    belt.bind({4: 0})
    assert belt.rest_length == pytest.approx(1.0 + law.slack, rel=RTOL)
    return belt


def between_anchors():
    """Body point between anchors at x = ±1 m, initial length 2 m given."""
    path = [BodyPoint((-1, 0, 0)), BodyPoint((0, 0, 0), body=4), BodyPoint((1, 0, 0))]
    belt = Belt("lap", BeltLaw(), path, initial_length=2.0)
    belt.bind({4: 0})
    return belt


def tension(belt, x, vx=0.0):
    return belt.channels(kin_for([x, 0, 0], linear=[vx, 0, 0]), np.zeros(0))["lap_force_N"]


def test_slack_belt_gives_no_force():
    belt = straight()
    out = belt.evaluate(kin_for([1.05, 0, 0], linear=[2.0, 0, 0]), np.zeros(0))
    assert np.all(out.forces == 0.0)
    assert belt.stored_energy(kin_for([1.05, 0, 0]), np.zeros(0)) == 0.0


def test_taut_belt_tension_is_k_times_strain_toward_anchor():
    # L0 = 1 + 0.1 slack; L = 1.21 -> e = 0.1 -> T = 14 000 N, pulling the point to -x
    belt = straight()
    out = belt.evaluate(kin_for([1.21, 0, 0]), np.zeros(0))
    assert out.forces[0] == pytest.approx([-14_000.0, 0.0, 0.0], rel=RTOL)
    assert out.points[0] == pytest.approx([1.21, 0, 0], rel=RTOL)
    assert out.slots.tolist() == [0]


def test_point_between_anchors_gets_vector_sum():
    # z = -0.1: L = 2·sqrt(1.01), e = 0.0049875621, T = 698.2586957 N,
    # F = T·((-1, 0, 0.1) + (1, 0, 0.1))/sqrt(1.01) = (0, 0, 138.9586741) N
    belt = between_anchors()
    kin = kin_for([0, 0, -0.1])
    out = belt.evaluate(kin, np.zeros(0))
    assert out.forces[0] == pytest.approx([0.0, 0.0, 138.95867412030], rel=1e-12, abs=1e-12)
    channels = belt.channels(kin, np.zeros(0))
    assert channels == pytest.approx(
        {
            "lap_force_N": 698.258695692453,
            "lap_length_m": 2.009975124224178,
            "lap_strain": 0.00498756211208895,
        },
        rel=1e-12,
    )


def test_damping_only_while_taut_and_tension_never_negative():
    belt = straight(BeltLaw(slack=0.1, damping=1000.0))
    assert tension(belt, 1.21, vx=0.5) == pytest.approx(14_500.0, rel=RTOL)
    assert tension(belt, 1.21, vx=-0.5) == pytest.approx(13_500.0, rel=RTOL)
    # e = 0.001: elastic 140 N, damping -500 N -> clipped at 0
    assert tension(belt, 1.1011, vx=-0.5) == 0.0
    assert tension(belt, 1.05, vx=0.5) == 0.0


def test_unloading_factor_blends_on_elongation_rate():
    belt = straight(BeltLaw(slack=0.1, unloading=0.5))
    assert tension(belt, 1.21, vx=-0.1) == pytest.approx(7_000.0, rel=RTOL)
    assert tension(belt, 1.21, vx=0.0) == pytest.approx(7_000.0, rel=RTOL)
    assert tension(belt, 1.21, vx=0.025) == pytest.approx(10_500.0, rel=RTOL)
    assert tension(belt, 1.21, vx=0.05) == pytest.approx(14_000.0, rel=RTOL)
    # 0.5 · ½ · 1.4e5 · 1.1 · 0.1²
    assert belt.stored_energy(kin_for([1.21, 0, 0]), np.zeros(0)) == pytest.approx(385.0, rel=RTOL)


def test_stored_energy_closed_form_and_derivative():
    belt = straight()
    # ½ · 1.4e5 · 1.1 · 0.1²
    assert belt.stored_energy(kin_for([1.21, 0, 0]), np.zeros(0)) == pytest.approx(770.0, rel=RTOL)
    # V = ½kL0e² with L(z) smooth: central difference error ~h²·V'''/6, ~1e-9 relative at
    # h = 1e-6 m, so dV/dz = T·dL/dz = -F_z to 1e-6.
    belt = between_anchors()
    h = 1e-6
    force = belt.evaluate(kin_for([0, 0, -0.1]), np.zeros(0)).forces[0, 2]
    slope = (
        belt.stored_energy(kin_for([0, 0, -0.1 + h]), np.zeros(0))
        - belt.stored_energy(kin_for([0, 0, -0.1 - h]), np.zeros(0))
    ) / (2 * h)
    assert slope == pytest.approx(-force, rel=1e-6)


def test_shoulder_belt_on_two_bodies_power_and_balance():
    path = [
        BodyPoint((0.0, 0.2, 0.6)),
        BodyPoint((0.1, 0.0, 0.0), body=5),
        BodyPoint((0.1, -0.15, 0.0), body=2),
        BodyPoint((0.0, -0.25, 0.0)),
    ]
    start = [[0.0, 0.0, 0.3], [0.0, 0.0, 0.0]]
    belt = Belt.measured("shoulder", BeltLaw(), path, kin_for(start, joint_ids=(5, 2)))
    assert belt.bodies == (2, 5)
    belt.bind({5: 0, 2: 1})
    pos = np.array([[0.05, 0.0, 0.3], [0.02, 0.0, 0.0]])
    vel = np.array([[1.0, 0.0, 0.2], [0.5, 0.1, 0.0]])
    out = belt.evaluate(kin_for(pos, vel, joint_ids=(5, 2)), np.zeros(0))
    assert out.slots.tolist() == [0, 1]
    assert out.points == pytest.approx(pos + [[0.1, 0, 0], [0.1, -0.15, 0]], rel=RTOL)
    tens = belt.channels(kin_for(pos, joint_ids=(5, 2)), np.zeros(0))["shoulder_force_N"]
    assert tens > 0.0
    # Power on the bodies is -T·dL/dt; dL/dt by central difference (error ~h², 1e-8 rel).
    h = 1e-6

    def length(p):
        return belt.channels(kin_for(p, joint_ids=(5, 2)), np.zeros(0))["shoulder_length_m"]

    rate = (length(pos + h * vel) - length(pos - h * vel)) / (2 * h)
    assert out.power(np.zeros(0)) == pytest.approx(-tens * rate, rel=1e-7)


def test_initial_length_is_given_or_measured_in_the_constructor():
    path = [BodyPoint((0, 0, 0)), BodyPoint((0, 0, 0), body=4)]
    given = Belt("lap", BeltLaw(slack=0.05), path, initial_length=0.8)
    assert given.rest_length == pytest.approx(0.85, rel=RTOL)
    # measured in a state whose slot 0 is joint 4, 1.2 m from the anchor
    measured = Belt.measured("lap", BeltLaw(slack=0.05), path, kin_for([0, 1.2, 0]))
    assert measured.rest_length == pytest.approx(1.25, rel=RTOL)
    with pytest.raises(ScenarioError, match="initial_length"):
        Belt("lap", BeltLaw(), path, initial_length=0.0)


@pytest.mark.parametrize(
    "changes",
    [
        {"k_strain": 0.0},
        {"slack": -0.01},
        {"damping": -1.0},
        {"unloading": 0.0},
        {"unloading": 1.5},
        {"v_switch": 0.0},
        {"k_strain": float("inf")},
    ],
)
def test_belt_law_rejects_bad_values(changes):
    with pytest.raises(ScenarioError, match=next(iter(changes))):
        dataclasses.replace(BeltLaw(), **changes)


def test_belt_rejects_bad_paths():
    anchor = BodyPoint((0, 0, 0))
    with pytest.raises(ScenarioError, match="at least 2"):
        Belt("lap", BeltLaw(), [BodyPoint((0, 0, 0), body=4)], 1.0)
    with pytest.raises(ScenarioError, match=r"path bodies = \[None, None\]; allowed: at least one"):
        Belt("lap", BeltLaw(), [anchor, BodyPoint((1, 0, 0))], 1.0)
    with pytest.raises(ScenarioError, match="body"):
        BodyPoint((0, 0, 0), body=0)
    with pytest.raises(ScenarioError, match="position"):
        BodyPoint((0, 0))
    with pytest.raises(ScenarioError, match="coincide"):
        Belt.measured("lap", BeltLaw(), [anchor, BodyPoint((0, 0, 0), body=4)], kin_for([0, 0, 0]))


def test_recording_before_any_apply_is_a_named_error():
    """record() writes what the last apply() computed; before the first there is nothing to
    write: a named error, not an AttributeError from the missing scratch."""
    belt = straight()
    with pytest.raises(NotAppliedError, match=r"Belt 'lap': record\(\) without apply\(\)"):
        belt.record(kin_for([1.0, 0, 0]), np.zeros(0), np.zeros(3))
