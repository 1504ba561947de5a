"""The neck law against the Hybrid III neck certification corridors, in the seated posture.

49 CFR 572.33 (seat-neck-data.md §3 [R20]) certifies the Hybrid III 50th neck in a
pendulum test: in extension the peak head rotation lies in 81-106° and the peak moment
at the occipital condyle in 39-59 lbf·ft; in flexion 64-78° and 65-80 lbf·ft. The numbers
below are the regulation's, converted here (1 lbf·ft = 0.3048 m × 4.4482216152605 N), not
read from the joints file. The shipped law is read as a quasi-static curve through that
box (data/joints.toml): at every rotation of the box's range its moment must lie in the
box's moment range.

The check is made on the joint resistance the simulator builds for a seated scenario,
with the neck turned to each rotation from the URDF zero pose: the springs used to be
neutral at the seated posture (the neck flexed 9-12.5° per joint to level the head), so
the simulated moment missed the corridor by the posture (73 N·m at 81° extension in
dv_9.6). The moment is the derivative of the element's stored energy along the whole-neck
rotation (the loading curve, as the pendulum loads it), the two joints in series turned by
half the rotation each.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pinocchio as pin
import pytest

from rearimpact.config.scenario import JOINT_SETS, load_scenario
from rearimpact.engine.simulation import build
from rearimpact.forces.base import BodyKinematics
from rearimpact.forces.joint_resistance import JointResistance

LBF_FT = 0.3048 * 4.4482216152605  # [N·m per lbf·ft], exact by definition of the units
CORRIDORS = {
    # side: (sign of the flexion angle, rotation range [deg], moment range [N·m])
    "extension": (-1.0, (81.0, 106.0), (39.0 * LBF_FT, 59.0 * LBF_FT)),
    "flexion": (1.0, (64.0, 78.0), (65.0 * LBF_FT, 80.0 * LBF_FT)),
}
NECK = ("lower_neck", "upper_neck")
SEATED = ("scenarios/dv_9.6.toml", "scenarios/euroncap_medium.toml")


@functools.cache
def seated_joints(path: str, joints: str) -> tuple[JointResistance, np.ndarray, object]:
    """The joint resistance built for scenario ``path`` with joint set ``joints``."""
    scenario = load_scenario(path).replace(joints=JOINT_SETS[joints])
    sim = build(scenario)
    element = next(e for e in sim.elements if isinstance(e, JointResistance))
    return element, sim.q_initial, sim.occupant.model


def neck_energy(
    element: JointResistance, q_seated: np.ndarray, model: pin.Model, rotation: float
) -> float:
    """Stored energy [J] with each neck joint turned by ``rotation / 2`` [rad] about y."""
    q = q_seated.copy()
    for name in NECK:
        iq = model.joints[model.getJointId(name)].idx_q
        q[iq : iq + 4] = pin.Quaternion(pin.exp3(np.array([0.0, rotation / 2, 0.0]))).coeffs()
    none = np.zeros((0, 3))
    kin = BodyKinematics(
        0.0, q, np.zeros(model.nv), np.zeros(0, dtype=int), np.zeros((0, 3, 3)), none, none, none
    )
    return element.stored_energy(kin, np.zeros(0))


def whole_neck_moment(path: str, joints: str, rotation_deg: float) -> float:
    """The whole-neck moment [N·m] resisting ``rotation_deg`` from the URDF zero pose."""
    element, q, model = seated_joints(path, joints)
    x, h = math.radians(rotation_deg), 1e-6
    return (neck_energy(element, q, model, x + h) - neck_energy(element, q, model, x - h)) / (2 * h)


def test_the_seated_posture_flexes_the_neck() -> None:
    """Premise: the corridor is checked with the neck seated away from the URDF zero, where
    a spring neutral at the seated posture would miss it: euroncap_medium flexes each neck
    joint 12.5° (dv_9.6 flexed it 9.1° until its fitted head_level became 0)."""
    for path in ("scenarios/euroncap_medium.toml",):
        element, q, model = seated_joints(path, "literature")
        for name in NECK:
            iq = model.joints[model.getJointId(name)].idx_q
            flexion = pin.log3(pin.Quaternion(q[iq + 3], *q[iq : iq + 3]).matrix())[1]
            assert math.degrees(flexion) > 9.0, (path, name)


@pytest.mark.parametrize("path", SEATED)
@pytest.mark.parametrize("side", CORRIDORS)
@pytest.mark.parametrize("fraction", [0.0, 0.25, 0.5, 0.75, 1.0])
def test_whole_neck_moment_lies_in_the_572_33_corridor(
    path: str, side: str, fraction: float
) -> None:
    sign, (r_low, r_high), (m_low, m_high) = CORRIDORS[side]
    rotation = r_low + fraction * (r_high - r_low)
    moment = sign * whole_neck_moment(path, "literature", sign * rotation)
    # Central difference of a C¹ piecewise polynomial: error ~h²·V''' < 1e-9 N·m.
    assert m_low < moment < m_high, f"{path} {side} {rotation}°: {moment:.2f} N·m"


@pytest.mark.parametrize("path", SEATED)
def test_the_anatomical_zero_carries_no_neck_moment(path: str) -> None:
    """At the URDF zero the springs are unloaded (it was 13 N·m in dv_9.6).

    The difference straddles the kink between the flexion and extension stiffness: it
    gives ``(k_pos − k_neg)·h/8`` = 1e-5 N·m for the per-joint 158.6 and 75.6 N·m/rad.
    """
    assert abs(whole_neck_moment(path, "literature", 0.0)) < 1e-4


@pytest.mark.parametrize("path", SEATED)
@pytest.mark.parametrize("fraction", [0.0, 0.5, 1.0])
def test_calibrated_flexion_side_lies_in_the_corridor(path: str, fraction: float) -> None:
    """The calibration fits extension only; its flexion side is the literature law."""
    _, (r_low, r_high), (m_low, m_high) = CORRIDORS["flexion"]
    rotation = r_low + fraction * (r_high - r_low)
    assert m_low < whole_neck_moment(path, "calibrated", rotation) < m_high
