"""Tests of the joint-resistance element: known moments, energy consistency, data file."""

import dataclasses
import math

import numpy as np
import pinocchio as pin
import pytest
from helpers.kinematics import generalised
from scipy.optimize import brentq

from rearimpact.exceptions import ModelError, ScenarioError
from rearimpact.forces.joint_resistance import JointResistance
from rearimpact.model.joint_laws import DEFAULT_JOINTS_FILE, JOINT_AXES, AxisLaw, load_joint_laws

Y_AXIS = np.array([0.0, 1.0, 0.0])
NO_MEMORY = np.zeros(0)


def build_model(joints: list[tuple[str, str]], seed: int = 0) -> pin.Model:
    """Free flyer plus a chain of ``(name, "spherical" | "revolute")`` joints."""
    rng = np.random.default_rng(seed)
    model = pin.Model()
    parent = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root")
    model.appendBodyToJoint(parent, pin.Inertia.FromSphere(1.0, 0.1), pin.SE3.Identity())
    for name, kind in joints:
        joint_model = (
            pin.JointModelSpherical()
            if kind == "spherical"
            else pin.JointModelRevoluteUnaligned(Y_AXIS)
        )
        placement = pin.SE3(np.eye(3), rng.uniform(-0.2, 0.2, 3))
        parent = model.addJoint(parent, joint_model, placement, name)
        model.appendBodyToJoint(parent, pin.Inertia.FromSphere(1.0, 0.1), pin.SE3.Identity())
    return model


def random_law(rng: np.random.Generator, e_stop: float = 0.0, sided: bool = False) -> AxisLaw:
    if sided:  # every stiffness and stop its own on each side
        k1, k3, k_stop = (tuple(rng.uniform(0.0, hi, 2)) for hi in (50.0, 20.0, 500.0))
        return AxisLaw(
            *k1,
            *k3,
            rng.uniform(0.0, 3.0),
            -rng.uniform(0.2, 1.0),
            rng.uniform(0.2, 1.0),
            *k_stop,
            e_stop,
            e_stop,
        )
    return AxisLaw.symmetric(
        k1=rng.uniform(0.0, 50.0),
        k3=rng.uniform(0.0, 20.0),
        c=rng.uniform(0.0, 3.0),
        lower=-rng.uniform(0.2, 1.0),
        upper=rng.uniform(0.2, 1.0),
        k_stop=rng.uniform(0.0, 500.0),
        e_stop=e_stop,
    )


def random_quaternion(rng: np.random.Generator) -> np.ndarray:
    quat = rng.standard_normal(4)
    return quat / np.linalg.norm(quat)


def set_rotation(q: np.ndarray, iq: int, rotation: np.ndarray) -> None:
    q[iq : iq + 4] = pin.Quaternion(rotation).coeffs()


def rotation_of(q: np.ndarray, iq: int) -> np.ndarray:
    quat = q[iq : iq + 4] / np.linalg.norm(q[iq : iq + 4])
    return pin.Quaternion(quat).toRotationMatrix()


REV_LAW = AxisLaw.symmetric(k1=10.0, k3=5.0, c=2.0, lower=-0.5, upper=0.4, k_stop=100.0, e_stop=0.4)


def revolute_moment(theta: float, rate: float) -> float:
    """Moment of REV_LAW on a single revolute joint with neutral angle 0.3 rad."""
    model = build_model([("knee", "revolute")])
    q0 = pin.neutral(model)
    iq, iv = model.joints[2].idx_q, model.joints[2].idx_v
    q0[iq] = 0.3
    element = JointResistance("joints", model, {"knee": REV_LAW}, q0)
    q, v = q0.copy(), np.zeros(model.nv)
    q[iq] += theta
    v[iv] = rate
    tau = element.evaluate(generalised(q, v), NO_MEMORY).tau
    assert tau.shape == (model.nv,)
    others = np.delete(tau, iv)
    assert np.all(others == 0.0), "a revolute law must load only its own coordinate"
    return float(tau[iv])


# Hand values of REV_LAW: elastic 10θ + 5θ³, stop 100·δ², damping 2·rate.
# Rounding on these O(10) sums is ~1e-14; 1e-12 leaves margin and catches any real error.
@pytest.mark.parametrize(
    ("theta", "rate", "expected"),
    [
        (-0.3, 0.0, 3.0 + 0.135),  # inside the range: spring only
        (0.2, 0.5, -(2.0 + 0.04) - 1.0),  # spring and damper
        (0.6, 1.0, -(6.0 + 1.08 + 4.0) - 2.0),  # upper stop, loading: full stop moment
        (-0.7, -1.0, 7.0 + 1.715 + 4.0 + 2.0),  # lower stop, loading
    ],
)
def test_revolute_spring_damper_stop(theta: float, rate: float, expected: float) -> None:
    assert revolute_moment(theta, rate) == pytest.approx(expected, abs=1e-12)


# Stop excess 0.2 rad -> loading stop moment 4 N·m; e_stop = 0.4, rate band 0.5 rad/s.
@pytest.mark.parametrize(
    ("theta", "rate", "factor"),
    [
        (0.6, 1.0, 1.0),  # excess growing: loading
        (0.6, -1.0, 0.6),  # excess shrinking: unloading, 1 - e_stop
        (0.6, 0.0, 0.8),  # at rest: middle of the blend
        (0.6, 0.25, 0.9),  # a quarter of the way from the loading end
        (-0.7, 1.0, 0.6),  # lower stop, moving back toward neutral: unloading
        (-0.7, -1.0, 1.0),  # lower stop, beyond the band: loading
    ],
)
def test_stop_dissipation_factor(theta: float, rate: float, factor: float) -> None:
    elastic = 10.0 * theta + 5.0 * theta**3
    stop = revolute_moment(theta, rate) + elastic + 2.0 * rate
    assert abs(stop) == pytest.approx(4.0 * factor, abs=1e-12)


def spherical_element(laws, seed=1, n_revolute=0):
    """Element on a chain of len(laws) spherical joints and n_revolute revolute joints.

    Its reference posture ``q0`` (returned) is random, not the model's zero pose.
    """
    names = [f"s{i}" for i in range(len(laws))] + [f"r{i}" for i in range(n_revolute)]
    kinds = ["spherical"] * len(laws) + ["revolute"] * n_revolute
    model = build_model(list(zip(names, kinds, strict=True)), seed)
    rng = np.random.default_rng(seed)
    q0 = pin.neutral(model)
    for j in range(2, 2 + len(laws)):
        q0[model.joints[j].idx_q : model.joints[j].idx_q + 4] = random_quaternion(rng)
    law_map = dict(zip(names[: len(laws)], laws, strict=True))
    for i in range(n_revolute):
        q0[model.joints[2 + len(laws) + i].idx_q] = rng.uniform(-1.0, 1.0)
        law_map[f"r{i}"] = random_law(rng)
    return model, q0, JointResistance("joints", model, law_map, q0)


def test_springs_and_stops_are_measured_from_the_reference() -> None:
    """Revolute REV_LAW, reference 0.3 rad: at q = 0.85 the spring sees θ = 0.55 and the
    stop an excess of 0.55 − 0.4 = 0.15 (loading)."""
    model = build_model([("knee", "revolute")])
    reference = pin.neutral(model)
    iq, iv = model.joints[2].idx_q, model.joints[2].idx_v
    reference[iq] = 0.3
    element = JointResistance("joints", model, {"knee": REV_LAW}, reference)
    q, v = reference.copy(), np.zeros(model.nv)
    q[iq], v[iv] = 0.85, 1.0
    tau = element.evaluate(generalised(q, v), NO_MEMORY).tau[iv]
    expected = -(10.0 * 0.55 + 5.0 * 0.55**3 + 100.0 * 0.15**2 + 2.0 * 1.0)
    # Hand value; rounding on O(10) sums is ~1e-14.
    assert tau == pytest.approx(expected, abs=1e-12)
    assert element.stop_violations(q) == [
        "knee at 31.5° (stops -28.6°..22.9° from the URDF zero pose)"
    ]
    assert element.stop_violations(reference) == []


def test_spherical_small_angle_is_linear_spring() -> None:
    rng = np.random.default_rng(3)
    laws = (random_law(rng), random_law(rng), random_law(rng))
    model, q0, element = spherical_element([laws])
    iq, iv = model.joints[2].idx_q, model.joints[2].idx_v
    theta = 1e-4 * rng.standard_normal(3)
    q = q0.copy()
    set_rotation(q, iq, rotation_of(q0, iq) @ pin.exp3(theta))
    tau = element.evaluate(generalised(q, np.zeros(model.nv)), NO_MEMORY).tau
    expected = -np.array([law.k1_pos for law in laws]) * theta
    # J_r^-T = I - [θ]x/2 + O(θ²), k3θ³ ~ 1e-12·k3: the deviation is at most about
    # |θ|·|k1θ|/2 (1e-4 relative); allow twice that.
    bound = np.linalg.norm(theta) * np.linalg.norm(expected)
    assert np.max(np.abs(tau[iv : iv + 3] - expected)) <= bound
    assert bound < 0.01 * np.min(np.abs(expected)), "the bound must be tighter than the values"


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_finite_rotation_about_one_axis_gives_axis_moment(axis: int) -> None:
    laws = tuple(
        AxisLaw.symmetric(
            k1=20.0 + 10 * a, k3=3.0 + a, c=1.0, lower=-0.5, upper=0.5, k_stop=300.0, e_stop=0.3
        )
        for a in range(3)
    )
    model, q0, element = spherical_element([laws], seed=5)
    iq, iv = model.joints[2].idx_q, model.joints[2].idx_v
    angle = 0.7 if axis != 1 else -0.8  # past a stop (0.2 and 0.3 rad excess)
    theta = np.zeros(3)
    theta[axis] = angle
    q = q0.copy()
    set_rotation(q, iq, rotation_of(q0, iq) @ pin.exp3(theta))
    tau = element.evaluate(generalised(q, np.zeros(model.nv)), NO_MEMORY).tau
    law = laws[axis]
    excess = angle - math.copysign(0.5, angle)
    stop = law.k_stop_upper * excess * abs(excess) * (1.0 - law.e_stop_upper / 2.0)  # at rest
    expected = np.zeros(3)
    expected[axis] = -(law.k1_pos * angle + law.k3_pos * angle**3 + stop)
    # θ ∥ ∇V, so J_r^-T ∇V = ∇V exactly; only rounding (~1e-14 of ~50 N·m) remains.
    np.testing.assert_allclose(tau[iv : iv + 3], expected, rtol=0, atol=1e-11)


@pytest.mark.parametrize("sided", [False, True])
@pytest.mark.parametrize("seed", range(8))
def test_spherical_moments_are_energy_consistent(seed: int, sided: bool) -> None:
    rng = np.random.default_rng(100 + seed)
    laws = [tuple(random_law(rng, sided=sided) for _ in range(3)) for _ in range(3)]
    model, q0, element = spherical_element(laws, seed=seed, n_revolute=2)
    scales = [1e-7, 0.1, 1.0, 2.0]  # from tiny angles to well past every stop
    q = q0.copy()
    for j in range(2, model.njoints):
        iq = model.joints[j].idx_q
        if model.joints[j].nq == 4:
            theta = scales[(j + seed) % 4] * rng.standard_normal(3)
            theta *= min(1.0, 2.5 / max(np.linalg.norm(theta), 1e-300))
            set_rotation(q, iq, rotation_of(q0, iq) @ pin.exp3(theta))
        else:
            q[iq] = q0[iq] + rng.uniform(-1.5, 1.5)
    zero_v = np.zeros(model.nv)
    kin = generalised(q, zero_v)
    tau = element.evaluate(kin, NO_MEMORY).tau
    eps = 1e-6
    for _ in range(5):
        dv = rng.standard_normal(model.nv)
        v_plus = element.stored_energy(
            generalised(pin.integrate(model, q, eps * dv), zero_v), NO_MEMORY
        )
        v_minus = element.stored_energy(
            generalised(pin.integrate(model, q, -eps * dv), zero_v), NO_MEMORY
        )
        dV = (v_plus - v_minus) / (2 * eps)
        work = float(tau @ dv)
        # Central difference: truncation ~eps²·V''' (< 1e-9 here), rounding ~1e-16·V/eps.
        # A sided law's V is C¹ but its curvature jumps at θ = 0 by |Δk1| < 50 N·m/rad: a
        # difference straddling θ = 0 (the 1e-7 rad joints) errs by up to ½·|Δk1|·eps·|dθ|².
        kink = 25.0 * eps * float(dv @ dv) if sided else 0.0
        assert work == pytest.approx(-dV, rel=1e-6, abs=1e-7 + kink), f"{seed}: {work} vs {-dV}"


@pytest.mark.parametrize("size", [1e-9, 1e-5, 1e-2, 0.5, 2.5])
def test_spherical_moment_is_inverse_jacobian_transpose_of_gradient(size: float) -> None:
    rng = np.random.default_rng(13)
    laws = tuple(random_law(rng) for _ in range(3))
    model, q0, element = spherical_element([laws], seed=14)
    iq, iv = model.joints[2].idx_q, model.joints[2].idx_v
    direction = rng.standard_normal(3)
    theta = size * direction / np.linalg.norm(direction)
    q = q0.copy()
    set_rotation(q, iq, rotation_of(q0, iq) @ pin.exp3(theta))
    grad = np.empty(3)
    for a, law in enumerate(laws):
        excess = theta[a] - np.clip(theta[a], law.lower, law.upper)
        grad[a] = (
            law.k1_pos * theta[a]
            + law.k3_pos * theta[a] ** 3
            + law.k_stop_upper * excess * abs(excess)
        )
    expected = -pin.Jlog3(pin.exp3(theta)).T @ grad
    tau = element.evaluate(generalised(q, np.zeros(model.nv)), NO_MEMORY).tau
    # Pinocchio's Jlog3 is an independent closed form; the quaternion round trip costs a
    # few ulp of θ, so agreement to 1e-9 relative (plus 1e-14 N·m) is rounding only.
    np.testing.assert_allclose(
        tau[iv : iv + 3], expected, rtol=1e-9, atol=1e-14 + 1e-9 * np.abs(expected).max()
    )


SIDED_LAW = AxisLaw(
    k1_neg=10.0,
    k1_pos=40.0,
    k3_neg=2.0,
    k3_pos=0.0,
    c=0.0,
    lower=-0.5,
    upper=0.4,
    k_stop_lower=100.0,
    k_stop_upper=400.0,
)


# Hand values of SIDED_LAW (neutral = reference = 0): θ < 0 elastic 10θ + 2θ³ and
# 100·δ² past -0.5; θ > 0 elastic 40θ and 400·δ² past 0.4. Swapping the sides changes
# every value. Rounding on these O(10) sums is ~1e-14; 1e-12 leaves margin.
@pytest.mark.parametrize(
    ("theta", "expected"),
    [
        (-0.3, 3.0 + 0.054),  # negative side, inside the range
        (0.3, -12.0),  # positive side, inside the range
        (-0.7, 7.0 + 0.686 + 4.0),  # lower stop: excess 0.2
        (0.6, -(24.0 + 16.0)),  # upper stop: excess 0.2
    ],
)
def test_each_side_has_its_own_stiffness_and_stop(theta: float, expected: float) -> None:
    model = build_model([("knee", "revolute")])
    q = pin.neutral(model)
    element = JointResistance("joints", model, {"knee": SIDED_LAW}, q.copy())
    iq, iv = model.joints[2].idx_q, model.joints[2].idx_v
    q[iq] = theta
    kin = generalised(q, np.zeros(model.nv))
    assert element.evaluate(kin, NO_MEMORY).tau[iv] == pytest.approx(expected, abs=1e-12)
    excess = max(-0.5 - theta, theta - 0.4, 0.0)
    energy = (
        5.0 * theta**2 + 0.5 * theta**4 + 100.0 / 3 * excess**3
        if theta < 0
        else 20.0 * theta**2 + 400.0 / 3 * excess**3
    )
    assert element.stored_energy(kin, NO_MEMORY) == pytest.approx(energy, abs=1e-12)


@pytest.mark.parametrize("flexion", [0.3, -0.3])
def test_a_flexion_only_law_acts_on_positive_y_only(flexion: float) -> None:
    """A neck y law stiff only for θ > 0 (flexion, see data/joints.toml) leaves extension free."""
    free = AxisLaw.symmetric(k1=0.0, k3=0.0, c=0.0, lower=-1.0, upper=1.0, k_stop=0.0)
    flex = dataclasses.replace(free, k1_pos=50.0)
    model, q0, element = spherical_element([(free, flex, free)], seed=3)
    iq, iv = model.joints[2].idx_q, model.joints[2].idx_v
    q = q0.copy()
    set_rotation(q, iq, rotation_of(q0, iq) @ pin.exp3(np.array([0.0, flexion, 0.0])))
    tau = element.evaluate(generalised(q, np.zeros(model.nv)), NO_MEMORY).tau[iv : iv + 3]
    # About the y axis alone J_r is the identity: the moment is -50·θ_y exactly (rounding).
    expected = [0.0, -50.0 * flexion if flexion > 0 else 0.0, 0.0]
    np.testing.assert_allclose(tau, expected, rtol=0, atol=1e-12)


def test_spherical_spring_and_stop_share_the_rotation_vector_from_the_reference() -> None:
    rng = np.random.default_rng(21)
    laws = tuple(random_law(rng) for _ in range(3))
    model, q0, element = spherical_element([laws], seed=22)
    iq, iv = model.joints[2].idx_q, model.joints[2].idx_v
    q = q0.copy()
    set_rotation(q, iq, rotation_of(q0, iq) @ pin.exp3(np.array([0.4, -0.9, 0.3])))
    theta = pin.log3(rotation_of(q0, iq).T @ rotation_of(q, iq))
    elastic = np.array(
        [
            (law.k1_pos if t > 0 else law.k1_neg) * t + (law.k3_pos if t > 0 else law.k3_neg) * t**3
            for law, t in zip(laws, theta, strict=True)
        ]
    )
    excess = theta - np.clip(theta, [x.lower for x in laws], [x.upper for x in laws])
    gain = np.array(
        [
            (law.k_stop_upper * (1.0 - law.e_stop_upper / 2))
            if d > 0
            else (law.k_stop_lower * (1.0 - law.e_stop_lower / 2))
            for law, d in zip(laws, excess, strict=True)
        ]
    )
    stop = gain * excess * abs(excess)
    assert np.any(excess != 0.0), "test premise: some axis is past its stop"
    expected = -(pin.Jlog3(pin.exp3(theta)).T @ (elastic + stop))
    tau = element.evaluate(generalised(q, np.zeros(model.nv)), NO_MEMORY).tau
    # Pinocchio's Jlog3/log3 are independent closed forms: rounding only.
    np.testing.assert_allclose(
        tau[iv : iv + 3], expected, rtol=1e-9, atol=1e-9 * np.abs(expected).max()
    )


def test_spherical_stop_unloads_on_the_rotation_vector_rate() -> None:
    """The excess rate is θ̇ = J_r^-1·ω, whose y part here has the opposite sign of ω_y."""
    side = AxisLaw.symmetric(k1=5.0, k3=0.0, c=0.0, lower=-1.0, upper=1.0, k_stop=0.0)
    flex = AxisLaw.symmetric(
        k1=10.0, k3=0.0, c=0.0, lower=-0.5, upper=0.5, k_stop=200.0, e_stop=0.5
    )
    model, q0, element = spherical_element([(side, flex, side)], seed=12)
    iq, iv = model.joints[2].idx_q, model.joints[2].idx_v
    theta = np.array([0.6, 0.8, 0.6])
    theta_rate = np.array([-20.0, -1.0, 0.0])  # y excess 0.3 rad, shrinking: unloading
    q, v = q0.copy(), np.zeros(model.nv)
    set_rotation(q, iq, rotation_of(q0, iq) @ pin.exp3(theta))
    v[iv : iv + 3] = pin.Jexp3(theta) @ theta_rate
    assert v[iv + 1] > 0.0, "test premise: ω_y alone would say loading"
    grad = np.array([5.0 * 0.6, 10.0 * 0.8 + 200.0 * 0.3**2 * (1.0 - 0.5), 5.0 * 0.6])
    expected = -pin.Jlog3(pin.exp3(theta)).T @ grad
    tau = element.evaluate(generalised(q, v), NO_MEMORY).tau
    # Closed forms on both sides; rounding only (~1e-15 of ~20 N·m).
    np.testing.assert_allclose(tau[iv : iv + 3], expected, rtol=0, atol=1e-12)


def test_rotation_vector_matches_log3() -> None:
    rng = np.random.default_rng(7)
    laws = [tuple(random_law(rng) for _ in range(3)) for _ in range(4)]
    model, q0, element = spherical_element(laws, seed=8)
    q = q0.copy()
    for k, j in enumerate(range(2, model.njoints)):
        iq = model.joints[j].idx_q
        quat = random_quaternion(rng)
        if k == 1:
            quat = -quat if quat[3] > 0 else quat  # w < 0: same rotation
        if k == 2:
            quat = 1.3 * quat  # not normalised
        q[iq : iq + 4] = quat
    channels = element.channels(generalised(q, np.zeros(model.nv)), NO_MEMORY)
    for j in range(2, model.njoints):
        iq, name = model.joints[j].idx_q, model.names[j]
        expected = np.degrees(pin.log3(rotation_of(q0, iq).T @ rotation_of(q, iq)))
        got = [channels[f"{name}_{a}_deg"] for a in ("lateral", "flexion", "axial")]
        # log3 and atan formulas agree to rounding, ~1e-13 deg for angles up to 180 deg.
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-9, err_msg=name)


def test_neutral_posture_gives_zero_moment_and_energy() -> None:
    rng = np.random.default_rng(9)
    laws = [tuple(random_law(rng, e_stop=0.5) for _ in range(3)) for _ in range(3)]
    model, q0, element = spherical_element(laws, seed=10, n_revolute=2)
    kin = generalised(q0, np.zeros(model.nv))
    assert np.all(element.evaluate(kin, NO_MEMORY).tau == 0.0)
    assert element.stored_energy(kin, NO_MEMORY) == 0.0


def test_flexion_channels_report_angle_and_moment() -> None:
    law = AxisLaw.symmetric(k1=10.0, k3=0.0, c=0.0, lower=-1.0, upper=1.0, k_stop=0.0)
    model = build_model([("neck", "spherical"), ("knee", "revolute")])
    q0 = pin.neutral(model)
    element = JointResistance("joints", model, {"neck": (law, law, law), "knee": law}, q0)
    q = q0.copy()
    set_rotation(q, model.joints[2].idx_q, pin.exp3(np.array([0.0, 0.2, 0.0])))
    q[model.joints[3].idx_q] = -0.1
    channels = element.channels(generalised(q, np.zeros(model.nv)), NO_MEMORY)
    assert set(channels) == {
        "neck_lateral_deg",
        "neck_flexion_deg",
        "neck_axial_deg",
        "neck_flexion_moment_Nm",
        "knee_flexion_deg",
        "knee_flexion_moment_Nm",
    }
    # Pure single-axis rotations: exact up to rounding.
    assert channels["neck_flexion_deg"] == pytest.approx(math.degrees(0.2), abs=1e-12)
    assert channels["neck_flexion_moment_Nm"] == pytest.approx(-2.0, abs=1e-12)
    assert channels["knee_flexion_deg"] == pytest.approx(math.degrees(-0.1), abs=1e-12)
    assert channels["knee_flexion_moment_Nm"] == pytest.approx(1.0, abs=1e-12)


def test_law_for_missing_joint_and_joint_without_law_raise() -> None:
    law = AxisLaw.symmetric(k1=1.0, k3=0.0, c=0.0, lower=-1.0, upper=1.0, k_stop=0.0)
    model = build_model([("neck", "spherical"), ("knee", "revolute")])
    q0 = pin.neutral(model)
    with pytest.raises(ScenarioError, match="'elbow'.*model does not have"):
        JointResistance("joints", model, {"neck": (law,) * 3, "knee": law, "elbow": law}, q0)
    with pytest.raises(ScenarioError, match=r"no joint law for model joint\(s\) \['knee'\]"):
        JointResistance("joints", model, {"neck": (law,) * 3}, q0)
    with pytest.raises(
        ScenarioError, match=r"law of spherical joint 'neck' = .*; allowed: 3 AxisLaw \(x, y, z\)"
    ):
        JointResistance("joints", model, {"neck": law, "knee": law}, q0)
    with pytest.raises(
        ScenarioError, match=r"law of revolute joint 'knee' = .*; allowed: one AxisLaw"
    ):
        JointResistance("joints", model, {"neck": (law,) * 3, "knee": (law,) * 3}, q0)
    with pytest.raises(ScenarioError, match="q_reference"):
        JointResistance("joints", model, {"neck": (law,) * 3, "knee": law}, q0[:-1])
    wide = AxisLaw.symmetric(k1=1.0, k3=0.0, c=0.0, lower=-3.2, upper=1.0, k_stop=0.0)
    with pytest.raises(ScenarioError, match=r"neck.x stops .* inside \(-pi, pi\)"):
        JointResistance("joints", model, {"neck": (wide, law, law), "knee": law}, q0)


def test_unsupported_joint_type_raises_model_error() -> None:
    model = build_model([("neck", "spherical")])
    j = model.addJoint(2, pin.JointModelPrismaticUnaligned(Y_AXIS), pin.SE3.Identity(), "slide")
    model.appendBodyToJoint(j, pin.Inertia.FromSphere(1.0, 0.1), pin.SE3.Identity())
    law = AxisLaw.symmetric(k1=1.0, k3=0.0, c=0.0, lower=-1.0, upper=1.0, k_stop=0.0)
    with pytest.raises(ModelError, match="'slide' is a JointModelPrismaticUnaligned"):
        JointResistance("joints", model, {"neck": (law,) * 3, "slide": law}, pin.neutral(model))


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"lower": 0.1}, r"lower = 0.1; allowed: a number in \(-inf, 0\) \[rad\]"),
        ({"upper": -0.1}, r"upper = -0.1; allowed: a number in \(0, inf\) \[rad\]"),
        ({"e_stop_lower": 1.0}, r"e_stop_lower = 1.0; allowed: a number in \[0, 1\)"),
        ({"k1_neg": -1.0}, r"k1_neg = -1.0; allowed: a number in \[0, inf\) \[N·m/rad\]"),
        ({"k_stop_upper": float("nan")}, r"k_stop_upper = nan; allowed: a number in \[0, inf\)"),
    ],
)
def test_axis_law_validation(change: dict, message: str) -> None:
    values = {
        "k1_neg": 1.0,
        "k1_pos": 1.0,
        "k3_neg": 0.0,
        "k3_pos": 0.0,
        "c": 0.0,
        "lower": -1.0,
        "upper": 1.0,
        "k_stop_lower": 0.0,
        "k_stop_upper": 0.0,
    }
    with pytest.raises(ScenarioError, match=message):
        AxisLaw(**(values | change))


def test_shipped_joint_laws_load_and_drive_a_full_model() -> None:
    laws = load_joint_laws()
    assert set(laws) == set(JOINT_AXES)
    for name, n_axes in JOINT_AXES.items():
        law = laws[name]
        if n_axes == 3:
            assert isinstance(law, tuple) and len(law) == 3, name
        else:
            assert isinstance(law, AxisLaw), name
    model = pin.Model()
    root = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root")
    model.appendBodyToJoint(root, pin.Inertia.FromSphere(1.0, 0.1), pin.SE3.Identity())
    for name, n_axes in JOINT_AXES.items():
        joint_model = (
            pin.JointModelSpherical() if n_axes == 3 else pin.JointModelRevoluteUnaligned(Y_AXIS)
        )
        j = model.addJoint(root, joint_model, pin.SE3.Identity(), name)
        model.appendBodyToJoint(j, pin.Inertia.FromSphere(1.0, 0.1), pin.SE3.Identity())
    element = JointResistance("joints", model, laws, pin.neutral(model))
    rng = np.random.default_rng(11)
    q = pin.integrate(model, pin.neutral(model), 0.3 * rng.standard_normal(model.nv))
    kin = generalised(q, rng.standard_normal(model.nv))
    assert np.all(np.isfinite(element.evaluate(kin, NO_MEMORY).tau))
    assert len(element.channels(kin, NO_MEMORY)) == 8 * 4 + 6 * 2


TOML_AXIS = "k1 = 1.0\nk3 = 0.0\nc = 0.1\nlower = -0.5\nupper = 0.5\nk_stop = 10.0\ne_stop = 0.2\n"


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[pinky]\n" + TOML_AXIS, r"unknown joint 'pinky'; allowed: ankle_left, "),
        ("[lumbar.x]\n" + TOML_AXIS + "[lumbar.y]\n" + TOML_AXIS, r"missing key 'lumbar\.z'"),
        (
            "[knee_left]\n" + TOML_AXIS.replace("c = 0.1", 'c = "soft"'),
            r"toml: knee_left\.c = 'soft'; allowed: a number in \[0, inf\)",
        ),
        (
            "[knee_left]\n" + TOML_AXIS.replace("e_stop = 0.2", "e_stop = 1.5"),
            r"toml: knee_left\.e_stop = 1\.5; allowed: a number in \[0, 1\)",
        ),
        (
            "[knee_left]\n" + TOML_AXIS.replace("k3 = 0.0\n", ""),
            r"toml: missing key 'knee_left\.k3'",
        ),
        (
            "[knee_left]\n" + TOML_AXIS + "k5 = 1.0\n",
            r"toml: unknown key 'knee_left\.k5'; allowed here: k1, k1_neg, k1_pos, k3, k3_neg",
        ),
        ("[knee_left\n", "cannot read joint laws"),
        (
            "[knee_left]\n" + TOML_AXIS + "k1_neg = 2.0\n",
            r"toml: knee_left\.k1 and knee_left\.k1_neg both given; allowed: either k1 "
            r"\(both sides\) or k1_neg and k1_pos$",
        ),
        (
            "[lumbar.x]\n" + TOML_AXIS + "[lumbar.y]\n" + TOML_AXIS + "k_stop_upper = 1.0\n"
            "[lumbar.z]\n" + TOML_AXIS,
            r"toml: lumbar\.y\.k_stop and lumbar\.y\.k_stop_upper both given",
        ),
        (
            "[knee_left]\n" + TOML_AXIS.replace("k1 = 1.0\n", "k1_neg = 1.0\n"),
            r"toml: missing key 'knee_left\.k1' \(or both k1_neg and k1_pos\)",
        ),
        (
            "[knee_left]\n" + TOML_AXIS.replace("k1 = 1.0", "k1 = -1.0"),
            r"toml: knee_left\.k1 = -1\.0; allowed: a number in \[0, inf\)",
        ),
    ],
)
def test_load_joint_laws_errors_name_file_and_key(tmp_path, text: str, message: str) -> None:
    path = tmp_path / "bad_joints.toml"
    path.write_text(text)
    with pytest.raises(ScenarioError, match="bad_joints.toml") as info:
        load_joint_laws(path)
    assert info.match(message)


def double_exponential(k, limits, angle):
    return k[0] * np.exp(k[1] * (angle - limits[1])) + k[2] * np.exp(k[3] * (angle - limits[0]))


# Source curves of data-sources.md (OpenSim coordinate q) mapped to our +y axis as
# y = sign·(q - seated), with the number of equal joints in series and the fit rms the
# TOML states for the whole curve.
FITTED = [
    ("hip_left", (-2.44, 5.05, 1.51, -21.88), (-0.6981, 1.81), math.pi / 2, -1, 1, 2.31),
    ("knee_left", (-6.09, 33.94, 11.03, -11.33), (-2.4, 0.13), -math.pi / 2, -1, 1, 1.70),
    ("ankle_left", (-2.03, 38.11, 0.18, -12.12), (-0.74, 0.52), 0.0, -1, 1, 1.70),
    ("lumbar", (-0.35, 30.72, 0.25, -20.36), (-0.5235987755982988, 0.17), 0.0, -1, 2, 1.05),
]


@pytest.mark.parametrize(("joint", "k", "limits", "seated", "sign", "n_series", "rms"), FITTED)
def test_shipped_laws_reproduce_passive_moment_curves(
    joint, k, limits, seated, sign, n_series, rms
):
    law = load_joint_laws(DEFAULT_JOINTS_FILE)[joint]
    law = law[1] if isinstance(law, tuple) else law

    def target(x):
        return sign * (
            double_exponential(k, limits, seated + sign * x) - double_exponential(k, limits, seated)
        )

    x = np.linspace(
        brentq(lambda t: target(t) - 50.0, -4, 0), brentq(lambda t: target(t) + 50.0, 0, 4), 801
    )
    per_joint = x / n_series
    excess = per_joint - np.clip(per_joint, law.lower, law.upper)
    model = -(
        law.k1_pos * per_joint
        + law.k3_pos * per_joint**3
        + law.k_stop_upper * excess * np.abs(excess)
    )
    # The TOML rounds the fitted values to 4 digits: that moves the rms by < 0.01 N·m.
    assert np.sqrt(np.mean((model - target(x)) ** 2)) < rms + 0.01
