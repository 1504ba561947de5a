"""Planes attached to a body of the multibody model (``PlaneContact(plane_body=...)``).

A two-body Pinocchio model: joint 1 ``recliner`` (revolute about y through the B1 origin,
the pivot) carries the plane, the rectangle x = 0 of normal +x spanning z = 0..1 m in the
recliner's joint frame; joint 2 ``ball`` (free flyer) carries one sphere of radius 0.1 m
at its origin. Hand values use Table 2's K0 = 48 570 N/m at Xp = 0.01 m, 485.7 N, and
``RTOL = 1e-12`` relative is round-off on a few operations.
"""

import dataclasses

import numpy as np
import pinocchio as pin
import pytest
from helpers.models import ConstantPulse

from rearimpact.config.integrator_settings import IntegratorSettings
from rearimpact.engine.dynamics import OccupantDynamics
from rearimpact.engine.integrators import integrate
from rearimpact.exceptions import ScenarioError
from rearimpact.forces.contact_law import SEAT_PAN, ContactLaw
from rearimpact.forces.plane_contact import PlaneContact
from rearimpact.model.plane import Plane

RTOL = 1e-12
BACK = Plane(origin=(0, 0, 0.5), normal=(1, 0, 0), u_axis=(0, 0, 1), half_u=0.5, half_v=0.5)
STATIC = dataclasses.replace(SEAT_PAN, c=0.0, mu=0.0)


def two_bodies():
    """Return the model and its recliner and ball joint ids."""
    model = pin.Model()
    recliner = model.addJoint(0, pin.JointModelRY(), pin.SE3.Identity(), "recliner")
    model.appendBodyToJoint(
        recliner,
        pin.Inertia(5.0, np.array([0.0, 0.0, 0.5]), np.diag([0.4, 0.4, 0.05])),
        pin.SE3.Identity(),
    )
    ball = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "ball")
    model.appendBodyToJoint(ball, pin.Inertia.FromSphere(2.0, 0.1), pin.SE3.Identity())
    return model, recliner, ball


def setup(law=SEAT_PAN):
    """Return the dynamics and its one attached-plane contact (no gravity, no pulse)."""
    model, recliner, ball = two_bodies()
    element = PlaneContact(
        "back", BACK, law, [ball], [[0.0, 0.0, 0.0]], [0.1], ["ball"], plane_body=recliner
    )
    dyn = OccupantDynamics(model, [element], ConstantPulse(), gravity=np.zeros(3))
    return dyn, element


def state(angle, centre, omega=0.0, ball_linear=(0, 0, 0), ball_angular=(0, 0, 0)):
    """Return q, v: recliner at ``angle`` [rad] turning at ``omega`` [rad/s], the ball
    unrotated at ``centre`` [m] with the given B1 velocities."""
    q = np.concatenate([[angle], centre, [0.0, 0.0, 0.0, 1.0]])
    v = np.concatenate([[omega], ball_linear, ball_angular])
    return q, v


def plane_point(angle, z):
    """B1 point of the plane at height ``z`` in the recliner frame, and the plane normal."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([z * s, 0.0, z * c]), np.array([c, 0.0, -s])


def group_apply(dyn, q, v, bristles):
    """Evaluate the contact as the simulator does; return wrench, power, out row, rate.

    ``bristles``: the friction state, bristle load ``q`` [N] (3) and lagged load ``N_f`` [N].
    """
    kin = dyn.kinematics(0.0, q, v)
    group = dyn.groups[0]
    wrench, power, rate = np.zeros((len(kin.position), 6)), np.zeros(1), np.zeros(4)
    group.apply(kin, np.zeros(1), np.asarray(bristles, float), wrench, None, power, rate)
    return wrench, power[0], group.out[0].copy(), rate, kin


def test_wrenches_on_both_bodies_sum_to_zero_about_any_point():
    # a sliding, rotating ball pressed 10 mm into a tilted, turning plane, with friction
    dyn, _ = setup()
    p0, n = plane_point(0.3, 0.6)
    q, v = state(
        0.3, p0 + 0.09 * n, omega=-0.7, ball_linear=(0.2, 0.1, -0.3), ball_angular=(0.5, -1.0, 0.2)
    )
    wrench, _, row, _, kin = group_apply(dyn, q, v, [20.0, 40.0, 60.0, 200.0])
    assert np.linalg.norm(row[4:7]) > 100.0
    for point in (np.zeros(3), np.array([0.3, -1.2, 2.0])):
        # moment about ``point`` of a wrench taken about the slot origin o: M + (o - P) × F
        total = sum(
            np.concatenate([w[:3], w[3:] + np.cross(o - point, w[:3])])
            for w, o in zip(wrench, kin.position, strict=True)
        )
        assert total == pytest.approx(np.zeros(6), abs=1e-10)
    assert np.any(wrench[1] != 0.0) and np.any(wrench[2] != 0.0)


def test_common_rigid_motion_gives_the_force_at_rest():
    """Ball and plane turning together about the pivot: no damping, no bristle rate.

    The ball moves as a point of the recliner (v = ω × c, angular ω), so both bodies'
    material points coincide in velocity; the force and bristle rates equal those at
    rest, and the bristle load (static friction, along the plane) turns with them:
    its rate is ``ω × q`` more than at rest. The
    tolerance 1e-9 absorbs the round-off of cancelling velocities (1e-16 m/s, times
    c = 200 N·s/m or 1/δ = 500 1/m).
    """
    dyn, _ = setup()
    angle, omega = 0.3, 2.0
    p0, n = plane_point(angle, 0.6)
    centre = p0 + 0.09 * n
    q = 0.4 * 213.708 * np.array([np.sin(angle), 0.0, np.cos(angle)])  # up the plane
    static = [*q, 213.708]
    at_rest = group_apply(dyn, *state(angle, centre), static)
    moving = group_apply(
        dyn,
        *state(
            angle,
            centre,
            omega=omega,
            ball_linear=np.cross([0, omega, 0], centre),
            ball_angular=(0, omega, 0),
        ),
        static,
    )
    assert np.linalg.norm(moving[2][14:17]) > 1.0  # the plane point really moves
    assert moving[2][4:7] == pytest.approx(at_rest[2][4:7], abs=1e-9)
    turned = at_rest[3] + np.concatenate([np.cross([0, omega, 0], q), [0.0]])
    assert moving[3] == pytest.approx(turned, abs=1e-9)
    assert at_rest[2][2] == pytest.approx(0.44 * 485.7, rel=1e-9)  # unloading curve


def test_rotating_plane_damps_with_omega_cross_r():
    # Recliner at 0 turning at 0.2 rad/s, ball at rest at (0.09, 0, 0.5): Xp = 0.01,
    # contact point p = (-0.005, 0, 0.5); plane point velocity ω × p = (0.1, 0, 0.001).
    # Δv = -(0.1, 0, 0.001): Δvn = 0.1 m/s (loading, w = 1), damping 200·0.1 (Xp beyond
    # the 5 mm depth): Fn = 485.7 + 20 = 505.7 N. Sliding Δvt = (0, 0, -0.001): Coulomb
    # friction +0.65·505.7 along z (the bristles in steady sliding, q = N·Δvt/|Δvt|,
    # N_f = N). Power F·Δv = -(50.57 + 0.328705) W. Rows: the normal force at the centre,
    # the friction at p, then both reactions on the recliner.
    dyn, element = setup()
    kin = dyn.kinematics(0.0, *state(0.0, [0.09, 0.0, 0.5], omega=0.2))
    out = element.evaluate(kin, element.initial_memory(), [0.0, 0.0, -505.7, 505.7])
    normal, friction = np.array([505.7, 0.0, 0.0]), np.array([0.0, 0.0, 0.65 * 505.7])
    assert out.slots.tolist() == [2, 2, 1, 1]
    assert out.forces == pytest.approx(
        np.array([normal, friction, -normal, -friction]), rel=RTOL, abs=1e-12
    )
    assert out.points == pytest.approx(np.array([[0.09, 0, 0.5], [-0.005, 0, 0.5]] * 2), abs=1e-15)
    assert out.point_velocities[3] == pytest.approx([0.1, 0.0, 0.001], rel=RTOL)
    assert out.power(kin.v) == pytest.approx(-(50.57 + 0.328705), rel=RTOL)


def test_reaction_moment_about_pivot_is_r_cross_f():
    # Recliner at 0.3 rad, ball at rest 10 mm into the plane at its height 0.6 m: on the
    # unloading curve (at rest) Fn = 0.44·485.7 = 213.708 N along n on the ball; on the
    # recliner -Fn·n at p = p0 - 0.005·n, so its moment about the pivot is
    # -Fn·(p0 × n) = -213.708·(0, 0.6, 0) N·m (lever arm 0.6 m whatever the angle).
    dyn, _ = setup(STATIC)
    p0, n = plane_point(0.3, 0.6)
    wrench, _, row, _, kin = group_apply(dyn, *state(0.3, p0 + 0.09 * n), np.zeros(4))
    assert kin.position[1] == pytest.approx(np.zeros(3), abs=1e-15)  # the pivot
    assert row[7:10] == pytest.approx(p0 - 0.005 * n, abs=1e-15)
    assert wrench[1, :3] == pytest.approx(-213.708 * n, rel=RTOL)
    assert wrench[1, 3:] == pytest.approx([0.0, -213.708 * 0.6, 0.0], rel=RTOL, abs=1e-12)
    # the generalised force on the recliner is the moment about its axis y
    dyn.evaluate(0.0, *state(0.3, p0 + 0.09 * n), np.zeros(1))
    assert dyn.fext[1].angular == pytest.approx([0.0, -213.708 * 0.6, 0.0], rel=RTOL, abs=1e-12)


def test_energy_balance_closes_with_a_moving_plane():
    """The swinging plane hits a free ball: kinetic plus elastic energy is conserved.

    Conservative law (E = 0, no damping, no friction, linear): the element's integrated
    work equals the kinetic energy gained and minus the change of its stored energy. RK4
    at 25 µs: both close to 1e-6 of the initial 3.3 J (the second, a quadrature of the
    power across the force's kink at first touch, is 7e-7 J here, 2.7e-5 J at 0.1 ms and
    1.6e-6 J at 50 µs; a missing reaction power would leave the whole exchange, ~0.8 J,
    unaccounted).
    """
    law = ContactLaw(K0=48_570.0, K1=0.0, S=0.5, E=0.0, mu=0.0, c=0.0)
    dyn, element = setup(law)
    q0, v0 = state(0.0, [0.15, 0.0, 0.5], omega=2.0)
    times = np.linspace(0.0, 0.12, 121)
    traj = integrate(dyn, IntegratorSettings("rk4", 2.5e-5), q0, v0, times)
    kinetic = np.array(
        [
            pin.computeKineticEnergy(dyn.model, dyn.data, q, v)
            for q, v in zip(traj.q, traj.v, strict=True)
        ]
    )
    stored = np.array(
        [
            element.stored_energy(dyn.kinematics(t, q, v), m)
            for t, q, v, m in zip(times, traj.q, traj.v, traj.memory, strict=True)
        ]
    )
    work = traj.work[:, 0]
    assert stored.max() > 0.5 and traj.v[-1, 1] > 0.5  # contact, and the ball was pushed
    assert kinetic - kinetic[0] == pytest.approx(work, abs=1e-6 * kinetic[0])
    assert work == pytest.approx(-(stored - stored[0]), abs=1e-6 * kinetic[0])


@pytest.mark.parametrize("body", [0, -1, 1.5, "recliner", True])
def test_plane_body_must_be_a_joint_id(body):
    with pytest.raises(ScenarioError, match="plane_body"):
        PlaneContact("back", BACK, SEAT_PAN, [2], [[0, 0, 0]], [0.1], ["ball"], plane_body=body)
