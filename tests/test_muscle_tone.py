"""Muscle tone: the servo that holds the posture while settling, the constant tone after.

Known answers: the generalised force of a moment ``m`` on a spherical joint's rotation
vector is ``J_r(θ)^(−T)·m``, with ``J_r^(−1)`` taken from Pinocchio's ``Jlog3`` (an
independent closed form); the tone's work equals its booked active work ``m·dθ`` less
the settling servo's stored energy (central differences); and on the settled occupant
the tone plus the passive joint moments equal the generalised gravity of Pinocchio's
RNEA at the neck, where nothing else loads the head (static equilibrium, computed
without the simulator's code).
"""

from __future__ import annotations

import functools

import numpy as np
import pinocchio as pin
import pytest
from helpers.kinematics import generalised

from rearimpact.config.scenario import load_scenario
from rearimpact.engine.simulation import _settle, build, simulate
from rearimpact.forces.joint_resistance import JointResistance
from rearimpact.forces.muscle_tone import HOLD_FREQUENCY, MuscleTone


def chain_model() -> pin.Model:
    """Free flyer, a spherical joint and a revolute joint about y, each with a body."""
    model = pin.Model()
    parent = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root")
    model.appendBodyToJoint(parent, pin.Inertia.FromSphere(5.0, 0.1), pin.SE3.Identity())
    for name, joint in (
        ("neck", pin.JointModelSpherical()),
        ("knee", pin.JointModelRevoluteUnaligned(np.array([0.0, 1.0, 0.0]))),
    ):
        placement = pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.2]))
        parent = model.addJoint(parent, joint, placement, name)
        model.appendBodyToJoint(
            parent, pin.Inertia.FromSphere(1.0, 0.05), pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.1]))
        )
    return model


def posed(model: pin.Model, neck: np.ndarray, knee: float) -> np.ndarray:
    """The zero pose with the neck turned by rotation vector ``neck``, the knee by ``knee``."""
    q = pin.neutral(model)
    q[7:11] = pin.Quaternion(pin.exp3(neck)).coeffs()
    q[11] = knee
    return q


PASSIVE = np.r_[np.zeros(6), 3.0, -7.0, 1.5, -4.0]
"""A generalised force [N·m] the joint laws would apply at the posture (arbitrary)."""


@pytest.fixture
def tone_setup():
    model = chain_model()
    held = posed(model, np.array([0.05, 0.3, -0.1]), 0.4)
    return model, held, MuscleTone("tone", model, pin.neutral(model), held, np.zeros(model.nv))


def test_tone_starts_as_the_opposite_of_the_passive_moments() -> None:
    """At the posture the tone cancels the joint laws exactly, settled or not."""
    model = chain_model()
    held = posed(model, np.array([0.05, 0.3, -0.1]), 0.4)
    tone = MuscleTone("tone", model, pin.neutral(model), held, PASSIVE)
    memory = tone.initial_memory()
    tau = tone.evaluate(generalised(held, np.zeros(model.nv)), memory).tau
    np.testing.assert_allclose(tau, -PASSIVE, atol=1e-12)
    # m0 on the angles: τ·ω = m·θ̇ with ω = J_r(θ)·θ̇, J_r from Pinocchio's Jexp3
    theta = np.r_[0.05, 0.3, -0.1]
    np.testing.assert_allclose(memory[1:4], -pin.Jexp3(theta).T @ PASSIVE[6:9], atol=1e-12)
    settled = tone.settled(generalised(held, np.zeros(model.nv)), memory)
    np.testing.assert_allclose(settled[1:], memory[1:], atol=1e-9)


def test_servo_holds_the_posed_angles_with_its_stiffness(tone_setup) -> None:
    model, held, tone = tone_setup
    theta_held = np.r_[0.05, 0.3, -0.1, 0.4]
    theta = np.r_[0.2, -0.5, 0.3, 0.1]
    q = posed(model, theta[:3], theta[3])
    tau = tone.evaluate(generalised(q, np.zeros(model.nv)), tone.initial_memory()).tau
    mass = pin.crba(model, model.createData(), held)
    stiffness = HOLD_FREQUENCY**2 / np.diag(np.linalg.inv(mass))[6:]
    moment = -stiffness * (theta - theta_held)
    expected = np.r_[pin.Jlog3(pin.exp3(theta[:3])).T @ moment[:3], moment[3]]
    np.testing.assert_allclose(tau[6:], expected, rtol=1e-9)
    assert np.all(tau[:6] == 0.0)


def test_settled_freezes_the_servo_moment_as_a_constant_tone(tone_setup) -> None:
    """After settling the tone is the servo's elastic moment where it settled, and stays."""
    model, held, tone = tone_setup
    theta_settled = np.r_[0.04, 0.31, -0.1, 0.38]
    settled_q = posed(model, theta_settled[:3], theta_settled[3])
    memory = tone.settled(generalised(settled_q, np.zeros(model.nv)), tone.initial_memory())
    mass = pin.crba(model, model.createData(), held)
    stiffness = HOLD_FREQUENCY**2 / np.diag(np.linalg.inv(mass))[6:]
    m = -stiffness * (theta_settled - np.r_[0.05, 0.3, -0.1, 0.4])
    assert memory[0] == 0.0
    # θ from the quaternion (atan) against exact angles: rounding, ~1e-15 rad × K ~1e4.
    np.testing.assert_allclose(memory[1:], m, rtol=1e-9, atol=1e-9)
    theta = np.r_[-0.6, 0.9, 0.2, -0.7]  # far from the posture: the moment does not follow
    q = posed(model, theta[:3], theta[3])
    tau = tone.evaluate(generalised(q, np.zeros(model.nv)), memory).tau
    expected = np.r_[pin.Jlog3(pin.exp3(theta[:3])).T @ m[:3], m[3]]
    np.testing.assert_allclose(tau[6:], expected, rtol=1e-9)
    channels = tone.channels(generalised(q, np.zeros(model.nv)), memory)
    assert channels["knee_tone_Nm"] == pytest.approx(m[3], rel=1e-12)
    assert channels["neck_tone_Nm"] == pytest.approx(m[1], rel=1e-12)
    assert channels["neck_tone_moment_Nm"] == pytest.approx(expected[1], rel=1e-12)


@pytest.mark.parametrize("holding", [True, False])
def test_the_work_of_the_tone_is_its_active_work_less_the_servos_stored_energy(
    tone_setup, holding: bool
) -> None:
    """Along any motion ``dv``: τ·dv = m·dθ − dV_servo, and the booked active power is
    m·dθ; dθ and dV_servo by central differences of the angles and the servo's energy."""
    model, held, tone = tone_setup
    rng = np.random.default_rng(3)
    memory = tone.initial_memory()
    if not holding:
        memory = tone.settled(
            generalised(posed(model, np.r_[0.0, 0.25, 0.0], 0.3), np.zeros(model.nv)), memory
        )
    q = posed(model, np.r_[0.3, -0.8, 0.4], -0.5)
    zero = np.zeros(model.nv)
    tau = tone.evaluate(generalised(q, zero), memory).tau
    active = np.empty(1)
    for _ in range(4):
        dv, eps = rng.standard_normal(model.nv), 1e-6
        ahead, behind = pin.integrate(model, q, eps * dv), pin.integrate(model, q, -eps * dv)
        rotation = (tone.angles(ahead) - tone.angles(behind)) / (2 * eps)
        servo = (
            tone.stored_energy(generalised(ahead, zero), memory)
            - tone.stored_energy(generalised(behind, zero), memory)
        ) / (2 * eps)
        moving = generalised(q, dv)
        tone.apply(moving, memory, None, np.zeros(model.nv))
        tone.booked_power(moving, memory, active)
        # Central differences of smooth functions of size ~10: error ~eps² and rounding
        # ~1e-16·10/eps = 1e-9.
        tone_work = float(memory[1:] @ rotation)
        assert active[0] == pytest.approx(tone_work, rel=1e-6, abs=1e-7)
        assert float(tau @ dv) == pytest.approx(tone_work - servo, rel=1e-6, abs=1e-7)
    assert holding or tone.stored_energy(generalised(q, zero), memory) == 0.0


def test_the_servo_acts_only_on_the_servoed_joints() -> None:
    """With the neck servoed, the knee's tone stays m0 however far it settles."""
    model = chain_model()
    held = posed(model, np.array([0.05, 0.3, -0.1]), 0.4)
    tone = MuscleTone("tone", model, pin.neutral(model), held, PASSIVE, servoed=frozenset({"neck"}))
    start = tone.initial_memory()
    theta = np.r_[0.1, 0.2, 0.0, 0.9]
    q = posed(model, theta[:3], theta[3])
    memory = tone.settled(generalised(q, np.zeros(model.nv)), start)
    assert memory[4] == start[4] == -PASSIVE[9]
    mass = pin.crba(model, model.createData(), held)
    stiffness = HOLD_FREQUENCY**2 / np.diag(np.linalg.inv(mass))[6:9]
    # the neck's servo moment is added to its m0, exactly as with every joint servoed
    np.testing.assert_allclose(
        memory[1:4], start[1:4] - stiffness * (theta[:3] - np.r_[0.05, 0.3, -0.1]), rtol=1e-9
    )


SEATED = ("scenarios/dv_9.6.toml", "scenarios/euroncap_medium.toml")


@functools.cache
def settled(path: str):
    """The scenario's simulation, its settled state and each element's memory by name."""
    sim = build(load_scenario(path))
    q, v, memory, _ = _settle(sim)
    memories, at = {}, 0
    for element in sim.elements:
        size = len(element.initial_memory())
        memories[element.name], at = memory[at : at + size], at + size
    return sim, q, v, memories


@pytest.mark.parametrize("path", SEATED)
def test_tone_holds_the_posed_neck_after_settling(path: str) -> None:
    sim, q, _, memories = settled(path)
    tone = next(e for e in sim.elements if isinstance(e, MuscleTone))
    assert memories[tone.name][0] == 0.0
    posed_angles, settled_angles = tone.angles(sim.q_initial), tone.angles(q)
    neck = [3 * tone.joint_names.index(n) + 1 for n in ("lower_neck", "upper_neck")]
    # The servo deflects by the load it adds to m0 (gravity, about 1 N·m at the neck) over
    # its stiffness (about 7e3 N·m/rad at the upper neck): below 0.01°. Without the tone
    # the head would sag by degrees.
    np.testing.assert_allclose(
        np.degrees(settled_angles[neck]), np.degrees(posed_angles[neck]), atol=0.05
    )


def test_premise_the_euroncap_seat_flexes_the_neck() -> None:
    """The tone holds a neck posed away from its springs' zero: euroncap_medium flexes each
    neck joint by more than 9° (dv_9.6 no longer does: its fitted head_level is 0)."""
    sim, _, _, _ = settled("scenarios/euroncap_medium.toml")
    tone = next(e for e in sim.elements if isinstance(e, MuscleTone))
    neck = [3 * tone.joint_names.index(n) + 1 for n in ("lower_neck", "upper_neck")]
    assert np.degrees(tone.angles(sim.q_initial)[neck]).min() > 9.0


@pytest.mark.parametrize("path", SEATED)
def test_tone_is_what_holds_the_settled_neck_against_gravity(path: str) -> None:
    """RNEA at rest: τ_tone + τ_joints = g(q) on the neck's coordinates (the head is free).

    The settled state keeps small residual velocities (< 3e-3 rad/s): their inertial and
    damping moments (c = 2 N·m·s/rad per neck axis) are below 0.01 N·m, and the settling
    damper that brought the occupant to rest is gone, so 0.05 N·m bounds the imbalance,
    against tones of about 25 N·m (dv_9.6, the Hybrid III law) and 0.85 N·m at the lower
    neck (euroncap_medium, the human law), where gravity is most of it.
    """
    sim, q, _, memories = settled(path)
    model = sim.occupant.model
    zero = np.zeros(model.nv)
    headrest = next(e for e in sim.elements if e.name == "headrest")
    dynamics = sim.dynamics(sim.scenario.pulse)
    contact = headrest.evaluate(dynamics.kinematics(0.0, q, zero), memories["headrest"])
    assert not np.any(contact.forces), "premise: the head does not touch the headrest"
    joints = next(e for e in sim.elements if isinstance(e, JointResistance))
    tone = next(e for e in sim.elements if isinstance(e, MuscleTone))
    kin = generalised(q, zero)
    passive = joints.evaluate(kin, np.zeros(0)).tau
    held = tone.evaluate(kin, memories[tone.name]).tau
    gravity_model = model.copy()
    gravity_model.gravity.linear = np.array([0.0, 0.0, -9.81])
    gravity = pin.rnea(gravity_model, gravity_model.createData(), q, zero, zero)
    neck = np.concatenate(
        [
            model.joints[model.getJointId(n)].idx_v + np.arange(3)
            for n in ("lower_neck", "upper_neck")
        ]
    )
    np.testing.assert_allclose(held[neck] + passive[neck], gravity[neck], atol=0.05)
    assert np.abs(held[neck]).max() > 0.5, "premise: the tone carries the flexed neck"


@pytest.mark.parametrize("path", SEATED)
def test_the_seat_not_the_tone_carries_the_legs(path: str) -> None:
    """After settling, every axis of the hips, knees and ankles keeps its starting tone m0
    (what cancels its own joint law at the posed angle), so no tone frozen against the seat
    pan pushes the pelvis once the seat unloads; the upper body's tone (trunk, neck) has
    taken up gravity and the seatback. Were the legs servoed, the seat pan's reaction would
    change the hip and knee tones by N·m."""
    sim, _, _, memories = settled(path)
    tone = next(e for e in sim.elements if isinstance(e, MuscleTone))
    n_spherical = 3 * sum(
        1 for n in tone.joint_names if not n.startswith(("knee", "elbow", "ankle"))
    )
    axis_joint = [n for n in tone.joint_names[: n_spherical // 3] for _ in range(3)]
    axis_joint += list(tone.joint_names[n_spherical // 3 :])
    legs = np.array([n.startswith(("hip", "knee", "ankle")) for n in axis_joint])
    trunk = np.array([n in ("lumbar", "thoracic", "lower_neck", "upper_neck") for n in axis_joint])
    start, frozen = tone.initial_memory()[1:], memories[tone.name][1:]
    assert legs.sum() == 3 + 3 + 1 + 1 + 1 + 1  # two hips (3 axes each), knees, ankles
    np.testing.assert_array_equal(frozen[legs], start[legs])
    assert np.abs(frozen[trunk] - start[trunk]).max() > 0.1, "premise: the servo acted"


@pytest.mark.slow
def test_tone_books_its_work_as_active_work_in_a_run() -> None:
    """The energy account books the tone's work as active work, which its forces' work
    matches (defect below 1e-4 of the pulse work); it dissipates nothing."""
    result = simulate(load_scenario("scenarios/euroncap_medium.toml"))
    scale = float(np.max(np.abs(result.energy["pulse_work"])))
    assert np.all(result.channels["muscle_tone_dissipated_J"] == 0.0)
    assert np.max(np.abs(result.channels["muscle_tone_energy_defect_J"])) < 1e-4 * scale
    active = result.channels["muscle_tone_active_work_J"]
    assert np.array_equal(active, result.energy["active_work"])
    assert np.max(np.abs(active)) > 1.0  # premise: the tone does work in the event
