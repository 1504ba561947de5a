"""Section loads against hand calculations: a tilted occupant at rest, a rigid spinning one.

The occupant model of urdf/occupant_50m.urdf is used with every joint at its neutral
position, where the root, lumbar, thoracic, lower-neck and upper-neck frames are parallel
(checked), so the hand calculations need only the masses, mass-centre levers, inertias and
joint offsets read from the model. Tolerances are round-off of a few double-precision
operations (values are O(10-1000)).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from rearimpact.engine.section_forces import J211_FROM_MODEL, SectionForces
from rearimpact.exceptions import ModelError
from rearimpact.model.occupant import load_occupant

ROOT = Path(__file__).resolve().parents[1]
G = 9.80665
TOL = dict(rel=1e-9, abs=1e-9)


@pytest.fixture(scope="module")
def model() -> pin.Model:
    m = pin.Model(load_occupant(ROOT / "urdf" / "occupant_50m.urdf").model)
    m.gravity = pin.Motion(np.array([0.0, 0.0, -G]), np.zeros(3))
    chain = [m.getJointId(n) for n in ("lumbar", "thoracic", "lower_neck", "upper_neck")]
    assert all(np.allclose(m.jointPlacements[j].rotation, np.eye(3)) for j in chain)
    return m


def _fext(model: pin.Model) -> pin.StdVec_Force:
    out = pin.StdVec_Force()
    for _ in range(model.njoints):
        out.append(pin.Force.Zero())
    return out


def _pitched(model: pin.Model, theta: float) -> np.ndarray:
    q = pin.neutral(model)
    q[3:7] = pin.Quaternion(pin.utils.rpyToMatrix(0.0, theta, 0.0)).coeffs()
    return q


def _body(model: pin.Model, name: str) -> tuple[float, np.ndarray, np.ndarray]:
    inertia = model.inertias[model.getJointId(name)]
    return inertia.mass, np.array(inertia.lever), np.array(inertia.inertia)


def test_j211_axes_are_a_rotation_flipping_y_and_z():
    assert np.array_equal(J211_FROM_MODEL, np.diag([1.0, -1.0, -1.0]))
    assert np.linalg.det(J211_FROM_MODEL) == 1.0


@pytest.mark.parametrize("theta_deg", [0.0, 20.0, -35.0])
def test_static_tilted_head_and_neck_weight(model, theta_deg):
    """At rest, pitched by theta (top forward for theta > 0) in gravity g.

    Upper neck: the neck carries the head's weight, F = -m g_local with
    g_local = (g sin(theta), 0, -g cos(theta)) in the head axes; in J211 axes
    Fx = -m g sin(theta), Fz = -m g cos(theta) (compression), and the moment that holds
    the head, My(J211) = m g (c_z sin(theta) + c_x cos(theta)) (flexion for a mass centre
    in front of the condyles or a forward tilt). Lower neck: the same for neck plus head
    about the lower-neck centre.
    """
    theta = np.radians(theta_deg)
    data = model.createData()
    q = _pitched(model, theta)
    nv = model.nv
    sections = SectionForces(model, required=True)
    w = sections.evaluate(model, data, q, np.zeros(nv), np.zeros(nv), _fext(model))
    m_h, c_h, _ = _body(model, "upper_neck")
    m_n, c_n, _ = _body(model, "lower_neck")
    t_un = np.array(model.jointPlacements[model.getJointId("upper_neck")].translation)
    s, c = np.sin(theta), np.cos(theta)
    upper = w[sections.joints.index("upper_neck")]
    assert upper[0] == pytest.approx(-m_h * G * s, **TOL)
    assert upper[1] == pytest.approx(0.0, abs=1e-9)
    assert upper[2] == pytest.approx(-m_h * G * c, **TOL)
    assert upper[4] == pytest.approx(m_h * G * (c_h[2] * s + c_h[0] * c), **TOL)
    lower = w[sections.joints.index("lower_neck")]
    m = m_n + m_h
    first = m_n * c_n + m_h * (t_un + c_h)
    assert lower[0] == pytest.approx(-m * G * s, **TOL)
    assert lower[2] == pytest.approx(-m * G * c, **TOL)
    assert lower[4] == pytest.approx(G * (first[2] * s + first[0] * c), **TOL)
    if theta_deg == 0.0:
        # the model's head mass centre is 10 mm in front of the condyles: flexion load
        assert upper[4] > 0.0


def test_rigid_rotation_with_external_force_matches_newton_euler(model):
    """The whole body rigid, root turning about y with rate w and rate change alpha, the
    root origin accelerating by a0, a force Fe on the head at point pe (head axes).

    Head mass centre r (root axes) accelerates a0 + alpha x r + w x (w x r); the neck
    supplies F = m (a - g) - Fe and, about the condyles, M = c x (m (a - g)) +
    I alpha + w x I w - pe x Fe.
    """
    data = model.createData()
    q = pin.neutral(model)
    v = np.zeros(model.nv)
    a = np.zeros(model.nv)
    omega, alpha, a0 = (
        np.array([0.0, 3.0, 0.0]),
        np.array([0.0, -40.0, 0.0]),
        np.array([50.0, 0.0, -5.0]),
    )
    v[3:6], a[0:3], a[3:6] = omega, a0, alpha
    fe, pe = np.array([-300.0, 10.0, 40.0]), np.array([-0.09, 0.0, 0.06])
    fext = _fext(model)
    head = model.getJointId("upper_neck")
    fext[head] = pin.Force(fe, np.cross(pe, fe))
    sections = SectionForces(model, ("upper_neck",), required=True)
    upper = sections.evaluate(model, data, q, v, a, fext)[0]
    m, c, inertia = _body(model, "upper_neck")
    chain = ("lumbar", "thoracic", "lower_neck", "upper_neck")
    origin = sum(np.array(model.jointPlacements[model.getJointId(n)].translation) for n in chain)
    r = origin + c
    acc = a0 + np.cross(alpha, r) + np.cross(omega, np.cross(omega, r))
    gravity = np.array([0.0, 0.0, -G])
    force = m * (acc - gravity) - fe
    moment = (
        np.cross(c, m * (acc - gravity))
        + inertia @ alpha
        + np.cross(omega, inertia @ omega)
        - np.cross(pe, fe)
    )
    assert upper[:3] == pytest.approx(J211_FROM_MODEL @ force, **TOL)
    assert upper[3:] == pytest.approx(J211_FROM_MODEL @ moment, **TOL)


def test_loads_balance_the_joint_torques_of_a_forward_dynamics_step(model):
    """With a from ABA under joint torques tau and external forces, RNEA's section moment
    about a spherical joint's axes is tau itself (the joint carries no other moment)."""
    rng = np.random.default_rng(3)
    data = model.createData()
    q = pin.normalize(model, pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq)))
    v = rng.normal(size=model.nv)
    tau = np.r_[np.zeros(6), rng.normal(scale=5.0, size=model.nv - 6)]
    fext = _fext(model)
    fext[5] = pin.Force(rng.normal(scale=50.0, size=6))
    a = pin.aba(model, data, q, v, tau, fext)
    sections = SectionForces(model, ("upper_neck", "lower_neck"), required=True)
    loads = sections.evaluate(model, data, q, v, a, fext)
    for row, name in zip(loads, sections.joints, strict=True):
        idx = model.joints[model.getJointId(name)].idx_v
        # moment components of a spherical joint are its torques; J211 flips y and z
        assert row[3:] == pytest.approx(J211_FROM_MODEL @ tau[idx : idx + 3], rel=1e-8, abs=1e-8)


def test_channels_are_named_by_joint_and_component(model):
    sections = SectionForces(model)
    assert sections.joints == ("upper_neck", "lower_neck", "lumbar")
    loads = np.arange(2 * 3 * 6, dtype=float).reshape(2, 3, 6)
    channels = sections.channels(loads)
    assert list(channels)[:6] == [
        "upper_neck_fx_N",
        "upper_neck_fy_N",
        "upper_neck_fz_N",
        "upper_neck_mx_Nm",
        "upper_neck_my_Nm",
        "upper_neck_mz_Nm",
    ]
    assert channels["lumbar_my_Nm"].tolist() == [16.0, 34.0]


def test_missing_joint_is_named(model):
    with pytest.raises(ModelError, match=r"\['atlas'\].*lower_neck"):
        SectionForces(model, ("upper_neck", "atlas"), required=True)
    assert SectionForces(model, ("upper_neck", "atlas")).joints == ("upper_neck",)


def test_recorded_upper_neck_load_is_newton_on_the_head():
    """In a short run before head-restraint contact, the recorded upper-neck force is
    m_head (a_cg - g) with a_cg the recorded inertial head acceleration; the recorded
    kinematics come from forward kinematics, a path separate from RNEA. Tolerance: the
    two paths agree to round-off."""
    from rearimpact.config.scenario import load_scenario
    from rearimpact.engine.simulation import simulate

    scenario = load_scenario(ROOT / "scenarios" / "headrest_22deg.toml").replace(
        duration=0.02, settle_time=0.02, output_interval=1e-3
    )
    result = simulate(scenario)
    assert np.max(result.channels["headrest_force_N"]) == 0.0
    b = result.body_index("head")
    _, _, com_a = result.com_kinematics("R")
    force_b1 = (com_a[:, b] - np.array([0.0, 0.0, -G])) * _body_mass(result)
    head_axes = np.einsum("tji,tj->ti", result.body_rotation[:, b], force_b1) @ J211_FROM_MODEL
    recorded = np.column_stack([result.channels[f"upper_neck_f{a}_N"] for a in "xyz"])
    assert recorded == pytest.approx(head_axes, rel=1e-7, abs=1e-7)


def _body_mass(result) -> float:
    occupant = load_occupant(ROOT / "urdf" / "occupant_50m.urdf")
    return occupant.model.inertias[occupant.model.getJointId("upper_neck")].mass
