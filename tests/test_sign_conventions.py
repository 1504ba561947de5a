"""Sign conventions of today's force elements on the real occupant, checked independently.

The built yielding scenario (``euroncap_medium_yielding``, literature joint set, no
integration) is posed by hand and each element's output is compared with Pinocchio's own
kinematics and Jacobians, not with the element's code:

* the neck's ``θ < 0`` about y moves the head rearward (extension) and takes the
  extension branch ``k1_neg``;
* ``+q`` of the recliner joint turns the seatback rearward; the recliner moment ``M > 0``
  is a generalised force ``-M`` on it (resisting), and the occupant pressed into the
  seatback turns it rearward through the plane's reaction.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from helpers.models import ConstantPulse

from rearimpact.config.scenario import load_scenario
from rearimpact.engine.dynamics import OccupantDynamics
from rearimpact.engine.simulation import build
from rearimpact.forces.joint_resistance import JointResistance
from rearimpact.forces.plane_contact import PlaneContact
from rearimpact.forces.recliner import SEATBACK, Recliner

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def built():
    scenario = load_scenario(ROOT / "scenarios" / "euroncap_medium_yielding.toml")
    sim = build(
        scenario.replace(settle_time=0.0, joints=ROOT / "rearimpact" / "data" / "joints.toml")
    )
    dynamics = OccupantDynamics(sim.occupant.model, sim.elements, ConstantPulse())
    return sim, dynamics


def element(sim, kind, name=None):
    return next(e for e in sim.elements if isinstance(e, kind) and name in (None, e.name))


def com(model, q, joint):
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    return data.oMi[joint].act(model.inertias[joint].lever)


def generalised_force(model, q, joint, points, forces):
    """``Σ J(p)ᵀ F`` of point forces on ``joint``'s body, from Pinocchio's Jacobian [N·m]."""
    data = model.createData()
    pin.computeJointJacobians(model, data, q)
    jacobian = pin.getJointJacobian(model, data, joint, pin.LOCAL_WORLD_ALIGNED)
    tau = np.zeros(model.nv)
    for p, f in zip(points, forces, strict=True):
        lever = p - data.oMi[joint].translation
        tau += (jacobian[:3] - pin.skew(lever) @ jacobian[3:]).T @ f
    return tau


@pytest.mark.parametrize("joint", ["lower_neck", "upper_neck"])
@pytest.mark.parametrize("theta", [-0.1, 0.1])
def test_negative_neck_y_is_extension_on_the_extension_branch(built, joint, theta):
    """The joint laws' angle is measured from the URDF zero pose (the anatomical reference)."""
    sim, dynamics = built
    model, q = sim.occupant.model, sim.q_initial.copy()
    j = model.getJointId(joint)
    i = model.joints[j].idx_q
    q[i : i + 4] = [0.0, 0.0, 0.0, 1.0]
    reference = q.copy()
    turned = pin.Quaternion(pin.exp3(np.array([0.0, theta, 0.0])))
    q[i : i + 4] = [turned.x, turned.y, turned.z, turned.w]
    head = model.getJointId("upper_neck")
    moved = com(model, q, head)[0] - com(model, reference, head)[0]
    # 0.1 rad about a pivot 4-14 cm below the head's mass centre: 4-14 mm
    assert np.sign(moved) == np.sign(theta) and abs(moved) > 1e-3, moved
    law = sim.joint_laws[joint][1]
    assert law.k1_neg != law.k1_pos, "the literature neck law has sides"
    stiffness = law.k1_neg if theta < 0 else law.k1_pos
    channels = element(sim, JointResistance).channels(
        dynamics.kinematics(0.0, q, np.zeros(model.nv)), np.zeros(0)
    )
    # inside the stops and without k3: the linear spring; 1e-9 for the rotation round trip
    assert channels[f"{joint}_flexion_moment_Nm"] == pytest.approx(-stiffness * theta, rel=1e-9)


def test_recliner_turns_rearward_and_its_moment_resists(built):
    sim, dynamics = built
    model, q = sim.occupant.model, sim.q_initial.copy()
    joint = model.getJointId(SEATBACK)
    q[model.joints[joint].idx_q] += 0.05
    moved = com(model, q, joint)[0] - com(model, sim.q_initial, joint)[0]
    assert moved < -1e-3, "the seatback's mass centre did not move rearward (-x)"
    recliner = element(sim, Recliner)
    memory = np.array([0.0, 0.0, 100.0, 0.0])  # not holding, φ0 = 0, P = 100 N·m, φm = 0
    kin = dynamics.kinematics(0.0, q, np.zeros(model.nv))
    moment = recliner.moment(kin, memory)[0]
    assert moment == pytest.approx(100.0 + recliner.law.loading(0.05), rel=1e-12)
    couple = recliner.evaluate(kin, memory)
    tau = generalised_force(model, q, joint, couple.points, couple.forces)
    # a pure couple of M about +y on a joint about -y: -M, to round-off
    assert tau[model.joints[joint].idx_v] == pytest.approx(-moment, rel=1e-9)


def test_occupant_pressed_into_the_seatback_turns_it_rearward(built):
    sim, dynamics = built
    model, q = sim.occupant.model, sim.q_initial.copy()
    q[model.joints[1].idx_q] -= 0.03  # the pelvis 3 cm rearward, into the seatback
    joint = model.getJointId(SEATBACK)
    back = element(sim, PlaneContact, "seatback")
    contact = back.evaluate(
        dynamics.kinematics(0.0, q, np.zeros(model.nv)), np.zeros(len(back.pair_names))
    )
    k = len(back.pair_names)
    on_occupant, on_plane = contact.forces[:k], contact.forces[k:]
    assert np.sum(on_occupant[:, 0]) > 100.0, "the seatback does not push the occupant forward"
    tau = generalised_force(model, q, joint, contact.points[k:], on_plane)
    # the rearward moment about O of the reaction [N·m]: its lever arms and forces
    expected = -np.cross(contact.points[k:], on_plane).sum(axis=0)[1]
    assert tau[model.joints[joint].idx_v] > 10.0
    assert tau[model.joints[joint].idx_v] == pytest.approx(expected, rel=1e-9)
