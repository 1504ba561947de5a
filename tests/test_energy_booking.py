"""Each element books its dissipation from its own state: hand values for prescribed motions.

Every force element of the shipped scenarios books the power its law dissipates (or, the
muscle tone, the active power it delivers) from its own state, term by term
(``dissipation_terms``, ``active_terms``); the run's energy account then checks that
against the work its forces do. Here each element is driven through a motion prescribed
by hand (constant rates), its booked power is integrated over time with Simpson's rule
(exact for the polynomials of these motions to rounding) and compared with the energy
worked out by hand: a damper ``c`` at constant rate ``w`` for a time ``T`` dissipates
``c·w²·T``, a loop between a loading and an unloading branch its area, a yield its
plastic moment times its plastic rotation.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import simpson

from rearimpact.forces.base import BodyKinematics
from rearimpact.forces.belt import Belt, BeltLaw
from rearimpact.forces.contact_law import ContactLaw
from rearimpact.forces.element_type import BodyPoint
from rearimpact.forces.joint_resistance import STOP_RATE_BAND, JointResistance
from rearimpact.forces.muscle_tone import MuscleTone
from rearimpact.forces.plane_contact import PlaneContact, PlaneContactGroup
from rearimpact.forces.recliner import EndStop, Recliner, ReclinerLaw
from rearimpact.forces.settling_damper import SettlingDamper
from rearimpact.forces.spring import Spring, SpringLaw
from rearimpact.model.joint_laws import AxisLaw
from rearimpact.model.plane import Plane

SAMPLES = 201
"""Samples of each prescribed motion (odd, for Simpson's rule)."""
RTOL = 1e-9
"""Simpson's rule on these smooth motions and rounding: far below 1e-9 relative."""


def booked_energy(element, kinematics_at, memory, duration: float) -> np.ndarray:
    """Integrate each of ``element``'s booked powers [W] over ``[0, duration]`` [J].

    ``kinematics_at(t)`` gives the prescribed state at time ``t``; the element is applied
    there and then asked for its booked powers, as the simulator does. ``memory`` ``None``:
    the element's initial memory.
    """
    memory = element.initial_memory() if memory is None else memory
    times = np.linspace(0.0, duration, SAMPLES)
    terms = len(element.dissipation_terms) + len(element.active_terms)
    powers = np.empty((SAMPLES, terms))
    for k, t in enumerate(times):
        kin = kinematics_at(t)
        element.apply(kin, memory, np.zeros((len(kin.position), 6)), np.zeros(len(kin.v)))
        element.booked_power(kin, memory, powers[k])
    return simpson(powers, x=times, axis=0)


def revolute_model() -> pin.Model:
    """One body on a revolute joint about y (joint 1)."""
    model = pin.Model()
    inertia = pin.Inertia(1.0, np.zeros(3), np.eye(3) * 0.01)
    joint = model.addJoint(0, pin.JointModelRY(), pin.SE3.Identity(), "knee")
    model.appendBodyToJoint(joint, inertia, pin.SE3.Identity())
    return model


def spherical_model() -> pin.Model:
    """One body on a spherical joint (joint 1)."""
    model = pin.Model()
    inertia = pin.Inertia(1.0, np.zeros(3), np.eye(3) * 0.01)
    joint = model.addJoint(0, pin.JointModelSpherical(), pin.SE3.Identity(), "neck")
    model.appendBodyToJoint(joint, inertia, pin.SE3.Identity())
    return model


def generalised(q: np.ndarray, v: np.ndarray, t: float = 0.0) -> BodyKinematics:
    """Kinematics of an element that reads only ``q`` and ``v``."""
    return BodyKinematics(
        t,
        q,
        v,
        np.zeros(1, dtype=int),
        np.eye(3)[None],
        np.zeros((1, 3)),
        np.zeros((1, 3)),
        np.zeros((1, 3)),
    )


def one_body(
    position=(0.0, 0.0, 0.0),
    linear=(0.0, 0.0, 0.0),
    rotation=None,
    angular=(0.0, 0.0, 0.0),
    t: float = 0.0,
) -> BodyKinematics:
    """Kinematics of one body (slot 0, Pinocchio joint 1) in B1."""
    return BodyKinematics(
        t,
        np.zeros(0),
        np.zeros(0),
        np.array([1]),
        (np.eye(3) if rotation is None else np.asarray(rotation))[None],
        np.array([position], dtype=float),
        np.array([linear], dtype=float),
        np.array([angular], dtype=float),
    )


FREE = dict(k1=0.0, k3=0.0, lower=-1.0, upper=1.0, k_stop=0.0)


def test_a_joint_damper_at_constant_rate_dissipates_c_w2_t():
    """c = 3 N·m·s/rad at w = 2 rad/s for 0.2 s: 3·4·0.2 = 2.4 J; the stop books nothing."""
    model = revolute_model()
    law = AxisLaw.symmetric(c=3.0, k1=10.0, k3=0.0, lower=-1.0, upper=1.0, k_stop=0.0)
    element = JointResistance("joints", model, {"knee": law}, pin.neutral(model))
    element.bind({1: 0})
    lost = booked_energy(
        element, lambda t: generalised(np.array([-0.2 + 2.0 * t]), np.array([2.0]), t), None, 0.2
    )
    assert lost == pytest.approx([2.4, 0.0], rel=RTOL, abs=1e-15)


def test_a_spherical_joint_damper_dissipates_c_times_the_squared_angular_speed():
    """Constant body angular velocity ω = (0.5, -1, 2) rad/s about a spherical joint with
    c = (1, 2, 4) per axis, for 0.1 s: Σ c_a·ω_a²·T = (0.25 + 2 + 16)·0.1 = 1.825 J."""
    model = spherical_model()
    laws = tuple(AxisLaw.symmetric(c=c, **FREE) for c in (1.0, 2.0, 4.0))
    element = JointResistance("joints", model, {"neck": laws}, pin.neutral(model))
    element.bind({1: 0})
    omega = np.array([0.5, -1.0, 2.0])
    lost = booked_energy(
        element,
        lambda t: generalised(pin.integrate(model, pin.neutral(model), omega * t), omega, t),
        None,
        0.1,
    )
    assert lost == pytest.approx([1.825, 0.0], rel=RTOL, abs=1e-15)


K_STOP, E_STOP = 400.0, 0.6


def stop_law() -> AxisLaw:
    return AxisLaw.symmetric(
        k1=0.0, k3=0.0, c=0.0, lower=-0.5, upper=0.4, k_stop=K_STOP, e_stop=E_STOP
    )


def stop_element() -> JointResistance:
    model = revolute_model()
    element = JointResistance("joints", model, {"knee": stop_law()}, pin.neutral(model))
    element.bind({1: 0})
    return element


def test_a_fast_stop_loop_dissipates_the_area_between_its_branches():
    """Into the upper stop and back at 2 rad/s (four times the rate band): excess δ from
    0 to 0.2 rad on the loading branch k·δ², back on k·(1 - e)·δ². The loop's area is
    k·e·δ³/3 = 400·0.6·0.008/3 = 0.64 J, half booked going in (the loading branch above
    the rest branch k·(1 - e/2)·δ²), half coming out."""
    element, rate, depth = stop_element(), 2.0, 0.2
    assert rate > 2 * STOP_RATE_BAND  # premise: both passes outside the band
    going = depth / rate
    loading = booked_energy(
        element, lambda t: generalised(np.array([0.4 + rate * t]), np.array([rate]), t), None, going
    )
    unloading = booked_energy(
        element,
        lambda t: generalised(np.array([0.4 + depth - rate * t]), np.array([-rate]), t),
        None,
        going,
    )
    half = K_STOP * E_STOP / 2 * depth**3 / 3
    assert loading == pytest.approx([0.0, half], rel=RTOL)
    assert unloading == pytest.approx([0.0, half], rel=RTOL)


def test_a_slow_stop_books_the_blend_as_a_rate_proportional_loss():
    """At a rate r inside the band the gain is k_rest + k·e/(2·band)·r, so loading into the
    stop by δ1 at constant r dissipates k·e/(2·band)·r·δ1³/3 (0.3 rad/s, 0.1 rad:
    400·0.6/1·0.3·0.001/3 = 0.024 J)."""
    element, rate, depth = stop_element(), 0.3, 0.1
    lost = booked_energy(
        element,
        lambda t: generalised(np.array([0.4 + rate * t]), np.array([rate]), t),
        None,
        depth / rate,
    )
    slope = K_STOP * E_STOP / (2 * STOP_RATE_BAND)
    assert lost == pytest.approx([0.0, slope * rate * depth**3 / 3], rel=RTOL)


def test_a_stop_at_rest_stores_its_rest_branch():
    """The stop stores ⅓·k·(1 - e/2)·δ³, what it pushes with at rest, integrated."""
    element = stop_element()
    kin = generalised(np.array([-0.7]), np.array([0.0]))
    expected = K_STOP * (1 - E_STOP / 2) * 0.2**3 / 3
    assert element.stored_energy(kin, element.initial_memory()) == pytest.approx(
        expected, rel=1e-12
    )


def test_muscle_tone_books_its_work_as_active_work_m_times_the_rotation():
    """A frozen tone m = 7 N·m on a knee turning at 1.5 rad/s for 0.2 s delivers
    m·Δθ = 7·0.3 = 2.1 J as active work and stores nothing."""
    model = revolute_model()
    q = pin.neutral(model)
    tone = MuscleTone("muscle_tone", model, q, q, np.zeros(model.nv))
    tone.bind({1: 0})
    memory = np.array([0.0, 7.0])
    active = booked_energy(
        tone, lambda t: generalised(np.array([0.1 + 1.5 * t]), np.array([1.5]), t), memory, 0.2
    )
    assert tone.dissipation_terms == () and tone.active_terms == ("work",)
    assert active == pytest.approx([2.1], rel=RTOL)
    assert tone.stored_energy(generalised(np.array([0.4]), np.array([0.0])), memory) == 0.0


def test_spherical_muscle_tone_active_work_is_the_tone_on_the_rotation_vector():
    """Turning about the joint's y axis at constant ω keeps θ = (0, ω·t, 0), so a tone
    m = (2, -3, 5) N·m delivers m_y·ω·T = -3·0.8·0.25 = -0.6 J."""
    model = spherical_model()
    q = pin.neutral(model)
    tone = MuscleTone("muscle_tone", model, q, q, np.zeros(model.nv))
    tone.bind({1: 0})
    memory = np.array([0.0, 2.0, -3.0, 5.0])
    omega = np.array([0.0, 0.8, 0.0])
    active = booked_energy(
        tone, lambda t: generalised(pin.integrate(model, q, omega * t), omega, t), memory, 0.25
    )
    assert active == pytest.approx([-0.6], rel=RTOL)


def belt(law: BeltLaw) -> Belt:
    """An anchor at the origin and a body point on joint 1's origin, 1 m long at rest."""
    element = Belt(
        "lap", law, [BodyPoint((0, 0, 0)), BodyPoint((0, 0, 0), body=1)], initial_length=1.0
    )
    element.bind({1: 0})
    return element


def test_a_belt_stretched_fast_books_its_loading_excess_and_its_damper():
    """k = 1e5 N, unloading 0.4, c = 300 N·s/m, stretched from e = 0.01 to 0.03 at 0.5 m/s
    (ten times v_switch): hysteresis k·(1 - u)·(e1² - e0²)·L0/2 = 1e5·0.6·8e-4/2 = 24 J,
    damping c·V²·T = 300·0.25·0.04 = 3 J."""
    element = belt(BeltLaw(k_strain=1e5, unloading=0.4, damping=300.0))
    speed = 0.5
    lost = booked_energy(
        element, lambda t: one_body((1.01 + speed * t, 0, 0), (speed, 0, 0), t=t), None, 0.04
    )
    assert lost == pytest.approx([24.0, 3.0], rel=RTOL)


def test_a_belt_shortening_books_no_hysteresis_and_its_clamped_damper():
    """Shortening at 1 m/s from e = 0.02 with c = 5e4 N·s/m: the damper would push, so the
    tension is clamped at 0 and the belt loses what its unloading branch held,
    u·k·L0·e²/2 = 0.4·1e5·4e-4/2 = 8 J, all booked as damping (the first 20 ms)."""
    element = belt(BeltLaw(k_strain=1e5, unloading=0.4, damping=5e4))
    lost = booked_energy(
        element, lambda t: one_body((1.02 - t, 0, 0), (-1.0, 0, 0), t=t), None, 0.02
    )
    assert lost == pytest.approx([0.0, 8.0], rel=1e-6)


RECLINER = ReclinerLaw(
    yield_moment=800.0, stiffness=8000.0, unloading_stiffness=20000.0, hardening=500.0, damping=20.0
)


def seatback(angle: float, rate: float, t: float = 0.0) -> BodyKinematics:
    """The seatback turned rearward by ``angle`` [rad] at ``rate`` [rad/s] (about -y)."""
    rotation = pin.utils.rotate("y", -angle)
    return one_body(rotation=rotation, angular=(0.0, -rate, 0.0), t=t)


def test_a_yielding_recliner_books_plastic_moment_times_plastic_rate_and_damping():
    """Loading at 2 rad/s from 0 to 0.3 rad: the plastic work is the loading work
    M_y²/k0·ln cosh(k0·φ/M_y) + k_h·φ²/2 less what unloading gives back,
    mL(φ)²/(2·k_u); the damping c·φ̇²·T = 20·4·0.15 = 12 J."""
    element = Recliner("recliner", RECLINER, 1)
    element.bind({1: 0})
    rate, end = 2.0, 0.3
    memory = np.array([0.0, 0.0, 0.0, 0.0])
    lost = booked_energy(element, lambda t: seatback(rate * t, rate, t), memory, end / rate)
    law = RECLINER
    work = (
        law.yield_moment**2
        / law.stiffness
        * math.log(math.cosh(law.stiffness * end / law.yield_moment))
        + law.hardening * end**2 / 2
    )
    plastic = work - law.loading(end) ** 2 / (2 * law.unloading_stiffness)
    # Simpson's rule on the tanh of 201 samples: ~1e-8 relative.
    assert lost == pytest.approx([plastic, 12.0, 0.0], rel=1e-6)


def test_a_recliner_on_its_elastic_line_and_in_its_end_stop_books_damping_only():
    """Unloading at 1 rad/s from 0.3 to 0.2 rad after a largest rotation of 0.35 rad: no
    plastic work; in an end stop at 0.1 rad, its damper c_s·δ̇²·T = 2000·1·0.1 = 200 J
    while the stop force stays positive (k_s·δ ≥ c_s·|δ̇|)."""
    element = Recliner("recliner", RECLINER, 1, EndStop(angle=0.1, stiffness=1e5, damping=2000.0))
    element.bind({1: 0})
    memory = np.array([0.0, 0.0, 0.0, 0.35])
    lost = booked_energy(element, lambda t: seatback(0.3 - t, -1.0, t), memory, 0.1)
    assert lost == pytest.approx([0.0, 20.0 * 0.1, 200.0], rel=1e-8)


def test_a_spring_damper_at_constant_rate_dissipates_c_v2_t():
    """c = 40 N·s/m stretched at 0.3 m/s for 0.5 s: 40·0.09·0.5 = 1.8 J."""
    ends = (BodyPoint((0.0, 0.0, 0.0)), BodyPoint((0.0, 0.0, 0.0), body=1))
    element = Spring("tether", SpringLaw(stiffness=1e3, damping=40.0), ends, rest_length=0.5)
    element.bind({1: 0})
    lost = booked_energy(
        element, lambda t: one_body((0.5 + 0.3 * t, 0, 0), (0.3, 0, 0), t=t), None, 0.5
    )
    assert lost == pytest.approx([1.8], rel=RTOL)


def test_a_tension_only_spring_clamped_at_zero_loses_its_elastic_energy():
    """A tether k = 1e3 N/m, c = 1e4 N·s/m shortening at 0.5 m/s from 0.1 m stretch: its
    damper would push, so it goes slack and loses ½·k·x² = 5 J over the 0.2 s to L0."""
    ends = (BodyPoint((0.0, 0.0, 0.0)), BodyPoint((0.0, 0.0, 0.0), body=1))
    law = SpringLaw(stiffness=1e3, damping=1e4, tension_only=True)
    element = Spring("tether", law, ends, rest_length=0.5)
    element.bind({1: 0})
    lost = booked_energy(
        element, lambda t: one_body((0.6 - 0.5 * t, 0, 0), (-0.5, 0, 0), t=t), None, 0.2
    )
    assert lost == pytest.approx([5.0], rel=1e-6)


def test_the_settling_damper_dissipates_c_v2_t_per_coordinate():
    """Coefficients c_i = M_ii/τ; at constant v for T it dissipates Σ c_i·v_i²·T."""
    model = spherical_model()
    q = pin.neutral(model)
    damper = SettlingDamper(model, q, time_constant=0.05)
    damper.bind({1: 0})
    omega = np.array([1.0, -2.0, 0.5])
    lost = booked_energy(
        damper, lambda t: generalised(pin.integrate(model, q, omega * t), omega, t), None, 0.3
    )
    diagonal = np.diag(pin.crba(model, model.createData(), q))
    assert lost == pytest.approx([float(np.sum(diagonal / 0.05 * omega**2)) * 0.3], rel=RTOL)


def test_a_plane_contact_loading_fast_books_its_hysteresis_and_damping():
    """A sphere pressing into a floor at 0.5 m/s (ten times v_switch) from 10 to 15 mm,
    below S and past the damping depth: the loading line K0·Y above the unloading one
    H·K0·Y dissipates (1 - H)·K0·(Y1² - Y0²)/2 = 0.56·48 570·1.25e-4/2 = 1.7 J, the
    damper c·V²·T = 200·0.25·0.01 = 0.5 J, and nothing rubs."""
    law = ContactLaw(K0=48_570.0, K1=0.0, S=0.02, E=0.56, mu=0.0, c=200.0)
    floor = Plane(
        origin=(0, 0, 0), normal=(0, 0, 1), u_axis=(1, 0, 0), half_u=np.inf, half_v=np.inf
    )
    element = PlaneContact("floor", floor, law, [1], [(0.0, 0.0, 0.0)], [0.1], ["foot"])
    element.bind({1: 0})
    group = PlaneContactGroup([element])
    speed = 0.5
    times = np.linspace(0.0, 0.01, SAMPLES)
    powers = np.empty((SAMPLES, 3))
    for k, t in enumerate(times):
        kin = one_body((0.0, 0.0, 0.09 - speed * t), (0.0, 0.0, -speed), t=t)
        group.apply(
            kin,
            np.zeros(1),
            group.initial_state(),
            np.zeros((1, 6)),
            None,
            np.zeros(1),
            np.zeros(4),
        )
        group.booked_power(kin, np.zeros(1), powers[k : k + 1])
    lost = simpson(powers, x=times, axis=0)
    hysteresis = 0.56 * 48_570.0 * (0.015**2 - 0.01**2) / 2
    assert lost == pytest.approx([hysteresis, 0.5, 0.0], rel=RTOL)
