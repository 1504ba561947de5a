"""A Simulation changed in place never starts from the settled state of what it was.

Issue 28, item 1: the settled-state cache was keyed on the ids of the parts, so after
``sim.q_initial[16] += 0.3`` a second ``simulate(sim)`` started from the unmodified posture
(the same head x at t = 0 to the last digit). Each part is changed in place here; the key
must change (or be None: settle afresh), and for the posture the start itself must be
the one the changed posture settles to.
"""

from __future__ import annotations

import copy
import dataclasses

import numpy as np
import pinocchio as pin
import pytest

import rearimpact
from rearimpact.forces.joint_resistance import JointResistance
from rearimpact.forces.muscle_tone import MuscleTone

SCENARIO = "scenarios/viano_22deg.toml"
SHORT = dict(duration=0.002, output_interval=1e-3)  # the shipped 0.4 s of settling


@pytest.fixture
def sim(cache):
    return rearimpact.build(rearimpact.load_scenario(SCENARIO).replace(**SHORT))


def head_x(result) -> float:
    return float(result.joint_position[0, list(result.body_names).index("head"), 0])


def test_a_posture_changed_in_place_settles_from_the_change(sim):
    first = rearimpact.simulate(sim)
    sim.q_initial[16] += 0.3
    again = rearimpact.simulate(sim)
    fresh = rearimpact.build(rearimpact.load_scenario(SCENARIO).replace(**SHORT))
    fresh.q_initial[16] += 0.3
    expected = rearimpact.simulate(fresh)
    assert head_x(again) != head_x(first)
    assert head_x(again) == head_x(expected)  # deterministic settling: bit-identical


def change_plane(sim):
    plane = sim.planes["seatback"]
    sim.planes["seatback"] = dataclasses.replace(plane, origin=plane.origin + [0.0, 0.0, 0.01])


def change_plane_array(sim):
    with pytest.raises(ValueError, match="read-only"):  # a plane's arrays refuse the change
        sim.planes["seatback"].origin[2] += 0.01
    change_plane(sim)


def change_model(sim):
    joint = (
        sim.occupant.model.getJointId("lower_neck")
        if sim.occupant.model.existJointName("lower_neck")
        else 5
    )
    inertia = sim.occupant.model.inertias[joint]
    sim.occupant.model.inertias[joint] = pin.Inertia(
        inertia.mass * 1.1, inertia.lever, inertia.inertia
    )


def change_laws(sim):
    first, second = list(sim.joint_laws)[:2]
    sim.joint_laws[first] = sim.joint_laws[second]


def change_elements(sim):
    sim.elements.append(sim.elements.pop(0))


def change_contact_array(sim):
    """A contact's packed plane and law, spheres and radii refuse the change in place (the
    key counts elements by identity); a new element in its place changes the key."""
    seatback = next(e for e in sim.elements if e.name == "seatback")
    for array in (seatback.packed_plane, seatback.centers, seatback.radii):
        with pytest.raises(ValueError, match="read-only"):
            array[0] += 0.01
    sim.elements[sim.elements.index(seatback)] = copy.copy(seatback)


def change_element_attribute(sim):
    """An attribute of a built element rebound in place counts by content."""
    seatback = next(e for e in sim.elements if e.name == "seatback")
    seatback.law = dataclasses.replace(seatback.law, mu=seatback.law.mu / 2)


def change_scenario(sim):
    with pytest.raises(dataclasses.FrozenInstanceError):
        sim.scenario.settle_time = 0.3
    sim.scenario = sim.scenario.replace(settle_time=0.3)


@pytest.mark.parametrize(
    "change",
    [
        change_plane,
        change_plane_array,
        change_model,
        change_laws,
        change_elements,
        change_contact_array,
        change_element_attribute,
        change_scenario,
    ],
)
def test_each_part_changed_in_place_changes_the_key(sim, change):
    before = sim.settling_key()
    change(sim)
    assert sim.settling_key() != before


def test_an_unchanged_simulation_keeps_its_key_across_runs(sim):
    before = sim.settling_key()
    rearimpact.simulate(sim)
    assert before is not None and sim.settling_key() == before


def test_every_array_an_element_is_built_or_bound_with_refuses_a_change_in_place(sim):
    """Each public array of each built element, after the simulator has bound it."""
    sim.dynamics(sim.scenario.pulse)
    writeable = [
        f"{element.name}.{name}"
        for element in sim.elements
        for name, value in vars(element).items()
        if isinstance(value, np.ndarray) and not name.startswith("_") and value.flags.writeable
    ]
    assert writeable == []


def test_binding_the_elements_leaves_the_key_as_it_was():
    """What bind sets (slots) is not in the key, for every shipped element type (the
    typical modern seat adds a belt and a recliner to the contacts and joints)."""
    sim = rearimpact.build(rearimpact.load_scenario("scenarios/typical_modern.toml"))
    before = sim.settling_key()
    sim.dynamics(sim.scenario.pulse)
    assert before is not None and sim.settling_key() == before


def test_new_joint_laws_leave_the_mounted_seatback_free():
    """with_joint_laws rebuilds the joints and the tone without the recliner's seatback
    joint (a body mounted on the vehicle), as build did."""
    sim = rearimpact.build(rearimpact.load_scenario("scenarios/typical_modern.toml"))
    again = sim.with_joint_laws(sim.joint_laws)
    for kind in (JointResistance, MuscleTone):
        built, rebuilt = (next(e for e in s.elements if isinstance(e, kind)) for s in (sim, again))
        assert rebuilt is not built and rebuilt.joint_names == built.joint_names
        assert not set(built.joint_names) & sim.mounted_joints
    assert sim.mounted_joints  # the seatback's joint
