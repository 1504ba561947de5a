"""End-to-end checks: every model file and scenario runs; energy balances close."""

import dataclasses
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from helpers.models import ConstantPulse

import rearimpact
from rearimpact.config.integrator_settings import IntegratorSettings
from rearimpact.engine.dynamics import OccupantDynamics
from rearimpact.engine.integrators import integrate
from rearimpact.engine.recording import record
from rearimpact.engine.simulation import ENERGY_TOLERANCE
from rearimpact.forces.base import BodyKinematics
from rearimpact.forces.contact_law import SEAT_PAN, ContactLaw
from rearimpact.forces.joint_resistance import JointResistance
from rearimpact.forces.plane_contact import PlaneContact
from rearimpact.forces.settling_damper import SettlingDamper
from rearimpact.model.joint_laws import load_joint_laws
from rearimpact.model.occupant import load_occupant
from rearimpact.model.plane import Plane
from rearimpact.model.seat import SeatSpec

ROOT = Path(__file__).resolve().parent.parent
URDFS = sorted((ROOT / "urdf").glob("*.urdf"))
SCENARIOS = sorted((ROOT / "scenarios").glob("*.toml"))
LOSSLESS = {"c": 0.0, "e_stop_lower": 0.0, "e_stop_upper": 0.0}


@pytest.mark.parametrize("urdf", URDFS, ids=lambda p: p.name)
def test_every_urdf_runs_20_ms_without_nan(urdf):
    occupant = load_occupant(urdf)
    dyn = OccupantDynamics(occupant.model, [], ConstantPulse(value=50.0, length=0.02))
    q = pin.neutral(occupant.model)
    v = np.random.default_rng(0).normal(scale=0.5, size=occupant.model.nv)
    traj = integrate(dyn, IntegratorSettings("rk4", 1e-4), q, v, np.linspace(0, 0.02, 21))
    assert np.all(np.isfinite(traj.q)) and np.all(np.isfinite(traj.v))


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_every_scenario_runs_20_ms(path):
    scenario = rearimpact.load_scenario(path).replace(
        duration=0.02, settle_time=0.05, output_interval=1e-3
    )
    result = rearimpact.simulate(scenario)
    assert len(result.time) == 21
    for name in (
        "chest_rotation_deg",
        "neck_rotation_deg",
        "head_chest_rotation_deg",
        "head_accel_g",
        "chest_accel_g",
        "seat_pan_force_N",
        "seatback_force_N",
        "lap_force_N",
    ):
        assert np.all(np.isfinite(result.channel(name))), name
    assert ("headrest_force_N" in result.channels) == scenario.seat.headrest


@pytest.fixture(scope="module")
def viano_22():
    return rearimpact.simulate(rearimpact.load_scenario(ROOT / "scenarios/viano_22deg.toml"))


def test_viano_22_completes_300_ms_with_closed_energy_balance(viano_22):
    r = viano_22
    assert r.time[-1] == pytest.approx(0.3)
    pulse_work = r.energy["pulse_work"][-1]
    # the residual checks the work-energy theorem of the integration: RK4 at 0.4 ms keeps it
    # below 0.1 % of the work the pulse puts in
    assert np.max(np.abs(r.energy["residual"])) < 1e-3 * pulse_work
    # every element's dissipated energy stays non-negative within the energy check's
    # allowance (simulation.ENERGY_TOLERANCE of the pulse work): the contacts book theirs
    # from their law, whose terms are each non-negative
    for name in r.metadata["elements"]:
        assert r.channel(f"{name}_dissipated_J").min() > -ENERGY_TOLERANCE * pulse_work, name


def test_viano_22_starts_at_rest(viano_22):
    r = viano_22
    # the 400 ms settling leaves the occupant still: before the pulse has built up (2 ms,
    # 0.9 g) no rotation has moved 0.015 deg (0.009 deg measured; 50 ms of settling leaves
    # the neck moving 0.026 deg in that time)
    for name in ("chest_rotation_deg", "neck_rotation_deg", "head_chest_rotation_deg"):
        assert np.abs(r.channel(name)[r.time <= 2e-3]).max() < 0.015, name
    # static equilibrium: head and chest feel < 0.05 g at t = 0 (50 ms of settling leaves
    # 0.16 g on the chest); in the first 1 ms the head stays below 0.5 g, the pulse itself
    # reaching 0.47 g then
    early = r.time <= 1e-3
    assert r.channel("head_accel_g")[early].max() < 0.5
    assert r.channel("chest_accel_g")[0] < 0.05
    assert r.channel("head_accel_g")[0] < 0.05


def test_viano_22_occupant_extends_into_the_seatback(viano_22):
    r = viano_22
    # the pulse pushes the seat forward: chest and neck rotate rearward (positive), the
    # seatback carries the load, then the occupant rebounds
    assert r.channel("chest_rotation_deg").max() > 5.0
    assert r.channel("neck_rotation_deg").max() > 10.0
    peak = r.time[np.argmax(r.channel("seatback_force_N"))]
    assert 0.02 < peak < 0.12
    result_in_r = r.com_kinematics("R")[1][-1, r.body_index("pelvis"), 0]
    # after the pulse the pelvis moves with the vehicle: ΔV 4.2 m/s within 0.5 m/s
    assert result_in_r == pytest.approx(4.2, abs=0.5)


def test_conservative_elements_close_the_energy_balance():
    """With E = 0, c = 0, mu = 0 below S, no joint damping and no stop loss, nothing dissipates.

    The joint springs are neutral in a random posture away from the start, the stops are
    measured from the URDF zero pose, so both rotation vectors do work and stops engage.
    """
    occupant = load_occupant(ROOT / "urdf/occupant_50m.urdf")
    model = occupant.model
    q0 = pin.neutral(model)
    q0[2] = 0.065
    offset = np.random.default_rng(4).normal(scale=0.6, size=model.nv)
    offset[:6] = 0.0
    q_spring = pin.integrate(model, q0, offset)
    laws = {
        name: (
            tuple(dataclasses.replace(a, **LOSSLESS) for a in law)
            if isinstance(law, tuple)
            else dataclasses.replace(law, **LOSSLESS)
        )
        for name, law in load_joint_laws().items()
    }
    spheres = occupant.spheres_on(("pelvis", "thigh_left", "thigh_right"))
    law = ContactLaw(K0=48_570.0, K1=0.0, S=0.5, E=0.0, mu=0.0, c=0.0)
    pan = Plane(np.zeros(3), np.array([0.0, 0, 1]), np.array([1.0, 0, 0]), 1.0, 1.0)
    elements = [
        JointResistance("joints", model, laws, q_spring, pin.neutral(model)),
        PlaneContact(
            "pan",
            pan,
            law,
            [s.joint_id for s in spheres],
            [s.center for s in spheres],
            [s.radius for s in spheres],
            [s.name for s in spheres],
        ),
    ]
    dyn = OccupantDynamics(model, elements, ConstantPulse(value=30.0, length=0.05))
    v0 = np.zeros(model.nv)
    traj = integrate(dyn, IntegratorSettings("rk4", 2.5e-5), q0, v0, np.linspace(0, 0.15, 151))
    r = record(dyn, traj, {j: n for n, j in occupant.link_joint.items()}, {}, SeatSpec())
    scale = np.max(np.abs(r.energy["kinetic"])) + np.max(np.abs(r.energy["pulse_work"]))
    assert r.channel("pan_force_N").max() > 100.0  # the contact was really loaded
    assert any(elements[0].stop_violations(q, tolerance=0.0) for q in traj.q)  # stops too
    # RK4 at 0.025 ms: the balance closes to 1e-6 of the energy exchanged. The neck's
    # flexion and extension stiffnesses differ, so its moment has a kink at θ = 0 where
    # RK4 is second order: the work error falls 1.0e-3, 1.9e-4, 4.5e-5 J at 0.1, 0.05,
    # 0.025 ms (limit 3.9e-4 J), converging to no dissipation as a conservative law must.
    assert np.max(np.abs(r.energy["residual"])) < 1e-6 * scale
    assert np.max(np.abs(r.energy["dissipated"])) < 1e-6 * scale


def _short(name="viano_22deg", **changes):
    return rearimpact.load_scenario(ROOT / f"scenarios/{name}.toml").replace(
        duration=0.1, settle_time=0.0, **changes
    )


class _AntiDamper(SettlingDamper):
    """A damper with the wrong sign: it pushes every coordinate along its velocity, and
    books that (negative) loss from its state as its law says."""

    def apply(self, kin, memory, wrench, tau) -> float:
        tau += self.coefficients * kin.v
        return float(self.coefficients @ (kin.v * kin.v))

    def booked_power(self, kin, memory, out) -> None:
        out[0] = -float(self.coefficients @ (kin.v * kin.v))


def test_energy_generating_element_is_refused():
    """An element whose dissipated energy falls (it creates energy) ends the run.

    At 0.2 ms: without settling the occupant drops onto the seat, and at the shipped 0.4 ms
    the seatback's energy defect (0.063 J, 1.6e-4 of the pulse work, the integration's)
    would be refused before the anti-damper is looked at.
    """
    sim = rearimpact.build(_short(integrator=IntegratorSettings("rk4", 2e-4)))
    sim.elements.append(_AntiDamper(sim.occupant.model, sim.q_initial, time_constant=1.0))
    sim.elements[-1].name = "anti_damper"
    with pytest.raises(rearimpact.SimulationError, match="element 'anti_damper' gave back"):
        rearimpact.simulate(sim)


def _cycle_dissipation(law):
    """Dissipated energy [J] of one sphere pressed 30 mm into a plane and released.

    The sphere's height follows a prescribed cosine; the element's work is integrated by
    the trapezoidal rule on 4 001 points, so the dissipated energy -W - ΔV is exact to
    ~1e-6 of the loop energy.
    """
    element = PlaneContact(
        "pan", Plane((0, 0, 0), (0, 0, 1), (1, 0, 0), 1.0, 1.0), law, [1], [[0, 0, 0]], [0.1], ["s"]
    )
    element.bind({1: 0})
    t = np.linspace(0.0, 0.1, 4001)
    z = 0.1 - 0.015 * (1 - np.cos(2 * np.pi * t / 0.1))
    vz = -0.015 * 2 * np.pi / 0.1 * np.sin(2 * np.pi * t / 0.1)
    memory, power, stored = element.initial_memory(), [], []
    for zk, vk in zip(z, vz, strict=True):
        kin = BodyKinematics(
            0.0,
            np.zeros(0),
            np.zeros(0),
            np.array([1]),
            np.eye(3)[None],
            np.array([[0.0, 0.0, zk]]),
            np.array([[0.0, 0.0, vk]]),
            np.zeros((1, 3)),
        )
        power.append(element.evaluate(kin, memory).forces[0, 2] * vk)
        stored.append(element.stored_energy(kin, memory))
        memory = element.advance_memory(kin, memory)
    work = np.concatenate([[0.0], np.cumsum(0.5 * (np.array(power[1:]) + power[:-1]) * np.diff(t))])
    return -work - (np.array(stored) - stored[0])


def test_contact_cycle_dissipates_and_an_h_above_one_would_be_caught():
    """The shipped law only dissipates over a load-unload cycle; H = 1.5 creates energy.

    ``ContactLaw`` refuses E < 0 (H > 1), so the bad law is made by bypassing the check,
    as a programming error in a law would.
    """
    good = _cycle_dissipation(dataclasses.replace(SEAT_PAN, mu=0.0))
    assert np.all(np.diff(good) > -1e-6) and good[-1] > 1.0
    bad_law = dataclasses.replace(SEAT_PAN, mu=0.0)
    object.__setattr__(bad_law, "E", -0.5)
    bad = _cycle_dissipation(bad_law)
    assert np.min(np.diff(bad)) < -1e-3


def test_coarse_step_is_refused_naming_the_residual():
    """RK4 at 5 ms cannot follow the contacts: the balance does not close."""
    scenario = _short(integrator=IntegratorSettings("rk4", 5e-3), output_interval=5e-3)
    with pytest.raises(rearimpact.SimulationError) as info:
        rearimpact.simulate(scenario)
    message = str(info.value)
    assert "smaller" in message and ("residual" in message or "diverged" in message)


def test_shipped_step_closes_the_balance_with_teeth_to_spare():
    result = rearimpact.simulate(_short())
    residual = np.max(np.abs(result.energy["residual"]))
    assert residual < 0.1 * 0.01 * np.max(np.abs(result.energy["pulse_work"]))
