"""The energy account checks physics: elastic contacts book nothing, broken laws are refused.

Every element books what it dissipates from its own state, term by term (a contact's
hysteresis, damping, friction; a joint set's dampers and stops; ...), and the muscle
tone its active work; an element's energy defect ``-work - Δstored - booked + active``
is zero only if its forces are the gradient of its stored energy and it books every
loss. The run's residual ``ΔKE + ΔPE + Σ Δstored + Σ dissipated - pulse work - active
work`` then also catches a load whose work no element reports. Runs are euroncap_medium
cut to 0.12 s (the head meets the headrest at about 50 ms and leaves it by 100 ms), from
the shipped settled state; the broken law is put in after settling, as it would act in
the event. ``ENERGY_TOLERANCE`` is 1e-4 of the pulse work; the shipped scenarios close
to at most 9.3e-5 (docs/energy.md).
"""

from __future__ import annotations

import copy
import dataclasses
from pathlib import Path

import numpy as np
import pytest

from rearimpact.config.scenario import load_scenario
from rearimpact.engine import simulation
from rearimpact.engine.simulation import (
    ENERGY_TOLERANCE,
    EnergyFailure,
    _event,
    _finer,
    _settle,
    build,
    check_energy,
    energy_failure,
)
from rearimpact.exceptions import SimulationError
from rearimpact.forces.base import Contribution, ForceElement, read_only
from rearimpact.forces.belt import DAMPING as BELT_DAMPING
from rearimpact.forces.contact_layout import LAW_C, LAW_MU
from rearimpact.forces.element_type import BodyPoint
from rearimpact.forces.joint_resistance import DAMPING as JOINT_DAMPING
from rearimpact.forces.plane_contact import PlaneContact
from rearimpact.forces.settling_damper import SettlingDamper
from rearimpact.forces.spring import Spring, SpringLaw

ROOT = Path(__file__).resolve().parents[1]
SHORT = dict(duration=0.12, output_interval=5e-4)


def short_run(name: str, law_per: str = "segment", elastic: bool = False, **short):
    """Build ``name`` cut to 0.12 s (or ``short``); return the simulation and its settled state."""
    scenario = load_scenario(ROOT / "scenarios" / f"{name}.toml").replace(
        contact_law_per=law_per, **{**SHORT, **short}
    )
    if elastic:
        scenario = scenario.replace(
            contacts={
                key: dataclasses.replace(
                    spec, law=dataclasses.replace(spec.law, K1=0.0, E=0.0, c=0.0, mu=0.0)
                )
                for key, spec in scenario.contacts.items()
            }
        )
    sim = build(scenario)
    return sim, _settle(sim)


def contact(sim, name: str) -> PlaneContact:
    return next(e for e in sim.elements if e.name == name)


def with_law_flipped(sim, name: str, column: int) -> None:
    """Put in place of contact ``name`` a new element whose law's ``column`` changes sign.

    The law's checks refuse a negative damping or friction, and the element's packed
    plane is read-only, so the broken law goes into a copy of the packed row.
    """
    old = contact(sim, name)
    packed = old.packed_plane.copy()
    packed[column] *= -1.0
    new = copy.copy(old)
    new.packed_plane = read_only(packed)
    sim.elements[sim.elements.index(old)] = new


@pytest.mark.parametrize("law_per", ["segment", "sphere"])
def test_elastic_contacts_book_nothing_and_return_what_they_store(law_per):
    """K1 = E = c = mu = 0: every booked term stays 0, and -work - Δstored (the defect,
    what the earlier per-segment law booked as dissipated: -9.3 ... +8.4 J on the full
    euroncap_medium) stays below 1e-4 of the pulse work."""
    sim, settled = short_run("euroncap_medium", law_per, elastic=True)
    result = _event(sim, sim.scenario.integrator, settled)
    scale = float(np.max(np.abs(result.energy["pulse_work"])))
    for name in ("seat_pan", "seatback", "headrest", "floor"):
        for term in ("hysteresis", "damping", "friction"):
            assert np.all(result.channels[f"{name}_dissipated_{term}_J"] == 0.0), (name, term)
        defect = np.max(np.abs(result.channels[f"{name}_energy_defect_J"]))
        assert defect <= 1e-4 * scale, (name, defect, scale)
    assert np.max(result.channels["headrest_force_N"]) > 500.0  # the head did press
    assert energy_failure(result) is None


@pytest.mark.slow
@pytest.mark.parametrize("law_per", ["segment", "sphere"])
@pytest.mark.parametrize("name", ["euroncap_medium", "dv_9.6"])
def test_elastic_contacts_over_the_whole_run(name, law_per):
    """The issue's experiment on the full runs: |booked| = 0, defect below 0.1 %."""
    sim, settled = short_run(name, law_per, elastic=True, duration=0.3, output_interval=1e-4)
    result = _event(sim, sim.scenario.integrator, settled)
    scale = float(np.max(np.abs(result.energy["pulse_work"])))
    for element in ("seat_pan", "seatback", "headrest", "floor"):
        assert result.channels[f"{element}_dissipated_J"][-1] == 0.0
        assert np.max(np.abs(result.channels[f"{element}_energy_defect_J"])) < 1e-3 * scale


def refusal(sim, settled) -> str:
    """The message :func:`check_energy` refuses the run with (a finer rerun included)."""
    result = _event(sim, sim.scenario.integrator, settled)
    with pytest.raises(SimulationError) as info:
        check_energy(result, lambda: _event(sim, _finer(sim.scenario.integrator), settled))
    return str(info.value)


def test_a_flipped_damping_sign_is_refused_naming_the_element_not_the_step():
    sim, settled = short_run("euroncap_medium")
    with_law_flipped(sim, "seatback", LAW_C)
    message = refusal(sim, settled)
    assert "element 'seatback' gave back energy its damping had dissipated" in message
    assert "the cause is not the step" in message and "creates energy in its damping" in message


def test_a_flipped_friction_sign_is_refused_naming_the_element_not_the_step():
    sim, settled = short_run("euroncap_medium")
    with_law_flipped(sim, "seat_pan", LAW_MU)
    message = refusal(sim, settled)
    assert "element 'seat_pan' gave back energy its friction had dissipated" in message
    assert "the cause is not the step" in message


class UnbookedTorque(ForceElement):
    """A constant torque [N·m] on one joint's y axis whose work is reported as zero."""

    def __init__(self, name: str, index: int, torque: float, nv: int) -> None:
        self.name, self.index, self.torque, self.nv = name, index, torque, nv

    def evaluate(self, kin, memory) -> Contribution:
        tau = np.zeros(self.nv)
        tau[self.index] = self.torque
        return Contribution(tau=tau)

    def apply(self, kin, memory, wrench, tau) -> float:
        tau[self.index] += self.torque
        return 0.0

    def stored_energy(self, kin, memory) -> float:
        return 0.0

    def channels(self, kin, memory) -> dict[str, float]:
        return {}

    @property
    def channel_names(self) -> tuple[str, ...]:
        return ()


def test_an_unbooked_5_nm_torque_at_lower_neck_is_refused_not_blaming_the_step():
    sim, settled = short_run("euroncap_medium")
    model = sim.occupant.model
    index = model.joints[model.getJointId("lower_neck")].idx_v + 1  # the y (flexion) axis
    sim = dataclasses.replace(
        sim, elements=[*sim.elements, UnbookedTorque("injector", index, 5.0, model.nv)]
    )
    result = _event(sim, sim.scenario.integrator, settled)
    residual = float(np.max(np.abs(result.energy["residual"])))
    scale = float(np.max(np.abs(result.energy["pulse_work"])))
    assert residual > 3 * ENERGY_TOLERANCE * scale
    message = refusal(sim, settled)
    assert "the energy balance does not close: residual" in message
    assert "the cause is not the step" in message
    assert "a load does work that no element reports" in message


def test_the_shipped_run_passes_and_a_coarse_step_is_blamed_on_the_integration():
    """At 1.3 ms (3.25 times the shipped step) the headrest's defect is 0.11 J, 3.8e-4 of
    the pulse work, and 0.020 J at half that step: the integration's (1.6 ms diverges)."""
    sim, settled = short_run("euroncap_medium")
    assert energy_failure(_event(sim, sim.scenario.integrator, settled)) is None
    coarse = dataclasses.replace(sim.scenario.integrator, step=1.3e-3)
    result = _event(sim, coarse, settled)
    failure = energy_failure(result)
    assert failure is not None
    with pytest.raises(SimulationError, match="the cause is the integration: at half the step"):
        check_energy(result, lambda: _event(sim, _finer(coarse), settled))


def element_named(sim, name: str):
    return next(e for e in sim.elements if e.name == name)


def flip_joint_damping(sim):
    """Every joint damper at minus a tenth of its c (the whole c unstabilises the neck)."""
    element_named(sim, "joints")._laws[JOINT_DAMPING] *= -0.1
    return sim, "joints"


def flip_belt_damping(sim):
    """The lap belt (undamped as shipped) damped by -2000 N·s/m while taut."""
    element_named(sim, "lap")._law[BELT_DAMPING] = -2000.0
    return sim, "lap"


def flip_recliner_damping(sim):
    recliner = element_named(sim, "recliner")
    law = copy.copy(recliner.law)
    object.__setattr__(law, "damping", -law.damping)
    recliner.law = law
    return sim, "recliner"


def add_negative_tether(sim):
    """A pure damper (k = 0, c = -200 N·s/m) from the head to an anchor 1 m ahead of it."""
    model = sim.occupant.model
    head = model.getJointId("upper_neck")
    law = SpringLaw(stiffness=0.0, damping=200.0)
    object.__setattr__(law, "damping", -200.0)
    ends = (BodyPoint((0.0, 0.0, 0.0), body=head), BodyPoint((1.5, 0.0, 1.0)))
    return dataclasses.replace(
        sim, elements=[*sim.elements, Spring("tether", law, ends, rest_length=1.0)]
    ), "tether"


def add_negative_settling_damper(sim):
    """The settling damper, flipped to minus a hundredth, acting in the event."""
    damper = SettlingDamper(sim.occupant.model, sim.q_initial)
    damper.coefficients *= -0.01
    return dataclasses.replace(sim, elements=[*sim.elements, damper]), "settling_damper"


@pytest.mark.parametrize(
    ("flip", "scenario", "duration"),
    [
        (flip_joint_damping, "euroncap_medium", 0.12),
        (flip_belt_damping, "viano_35deg", 0.17),
        (flip_recliner_damping, "euroncap_medium", 0.12),
        (add_negative_tether, "euroncap_medium", 0.12),
        (add_negative_settling_damper, "euroncap_medium", 0.12),
    ],
)
def test_a_flipped_damping_sign_of_each_element_family_is_refused_naming_it(
    flip, scenario, duration
):
    """Each family books its damper from its own state, so a damper that pushes energy in
    makes its booked damping fall: refused, naming the element, not blaming the step. The
    lap belt stays slack in euroncap_medium; in viano_35deg it is taut from 148 ms on (the
    pelvis at the top of its ramp), so that run goes to 0.17 s."""
    sim, settled = short_run(scenario, duration=duration)
    sim, name = flip(sim)
    message = refusal(sim, settled)
    assert f"element '{name}' gave back energy its damping had dissipated" in message, message
    assert "the cause is not the step" in message, message


def test_muscle_tone_booking_its_active_work_with_the_wrong_sign_is_refused():
    """The tone's active work is booked from its own state and checked against the work of
    its forces: booked with the wrong sign, its defect names it, not the step."""
    sim, settled = short_run("euroncap_medium")
    tone = element_named(sim, "muscle_tone")
    booked = tone.booked_power

    def flipped(kin, memory, out):
        booked(kin, memory, out)
        out *= -1.0

    tone.booked_power = flipped
    message = refusal(sim, settled)
    assert "element 'muscle_tone' does not account for its work: defect" in message, message
    assert "the cause is not the step" in message, message


class _Stored:
    """A stand-in run: only its scenario's name is read once the failure is known."""

    metadata = {"scenario": "scenarios/x.toml"}


SEATBACK_DEFECT = EnergyFailure(
    "element 'seatback' does not account for its work: defect",
    "seatback_energy_defect_J",
    0.04506,
    0.04032,
    403.2,
    "its forces are not the gradient of the energy it stores",
)
"""A Morris case of paper_unknowns at the shipped step (2026-12-24): 0.04506 J, 0.0187 J at
half the step."""


@pytest.mark.parametrize(
    ("at_half_step", "cause"),
    [
        (0.0187, "the integration: at half the step it is 0.0187 J"),  # 2.4-fold, within
        (0.0282, "the integration: at half the step it is 0.0282 J"),  # 1.6-fold, within
        (0.0400, "the integration: at half the step it is 0.04 J"),  # within, 1.13-fold
        (0.0440, "not the step: at half the step it is 0.044 J"),  # neither
    ],
)
def test_the_step_is_blamed_when_half_of_it_cures_or_lowers_the_defect(
    monkeypatch, at_half_step, cause
):
    """A first-order integration error (a booked power that jumps) halves with the step; a
    defect of the physics stays: blamed on the step when the finer run falls within the
    tolerance or at least 1.5-fold."""
    monkeypatch.setattr(simulation, "energy_failure", lambda result: SEATBACK_DEFECT)
    monkeypatch.setattr(simulation, "energy_measure", lambda result, channel: at_half_step)
    with pytest.raises(SimulationError) as info:
        check_energy(_Stored(), lambda: _Stored())
    assert f"the cause is {cause}" in str(info.value)
