"""Seat geometry and initial posture: backset, head posture, range-of-motion check."""

import dataclasses
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from rearimpact.config.scenario import load_scenario, read_scenario_data, scenario_from_data
from rearimpact.engine.simulation import build
from rearimpact.exceptions import ScenarioError
from rearimpact.model.seat import Posture, sphere_centres

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"


def headrest_scenario(angle: float, backset: float, head_level: float = 1.0):
    scenario = load_scenario(SCENARIOS / "headrest_22deg.toml")
    return scenario.replace(
        seat=dataclasses.replace(scenario.seat, back_angle_deg=angle, backset=backset),
        posture=Posture(head_level=head_level),
    )


@pytest.mark.parametrize("angle", [9.0, 22.0, 35.0])
@pytest.mark.parametrize("backset", [0.0, 0.05, 0.14])
def test_backset_is_the_horizontal_gap_from_head_to_headrest(angle, backset):
    """FMVSS 202a: the head moved straight rearward by the backset just touches the face."""
    sim = build(headrest_scenario(angle, backset))
    plane = sim.planes["headrest"]
    centres, radii = sphere_centres(sim.occupant, sim.q_initial, ("head",))
    moved = centres - np.array([backset, 0.0, 0.0])
    gap = np.min((moved - plane.origin) @ plane.normal - radii)
    # the plane is placed by closed-form geometry: rounding only
    assert gap == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("head_level", [0.0, 0.4, 1.0])
def test_head_level_flexes_each_neck_joint_by_its_share_of_the_recline(head_level):
    sim = build(headrest_scenario(35.0, 0.05, head_level))
    model, q = sim.occupant.model, sim.q_initial
    for joint in ("lower_neck", "upper_neck"):
        i = model.idx_qs[model.getJointId(joint)]
        rotvec = pin.log3(pin.Quaternion(q[i + 3], q[i], q[i + 1], q[i + 2]).matrix())
        # exact posing by quaternion products: rounding only
        np.testing.assert_allclose(
            rotvec, [0.0, head_level * np.radians(35.0) / 2, 0.0], atol=1e-12
        )
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    head = data.oMi[model.getJointId("upper_neck")].rotation
    pitch = np.degrees(np.arctan2(-head[0, 2], head[2, 2]))  # rearward lean of the head
    # the torso lies back by the recline; the neck takes head_level of it out
    assert pitch == pytest.approx(35.0 * (1.0 - head_level), abs=1e-9)


def test_posture_beyond_a_stop_is_refused_naming_joint_angle_and_range():
    data = read_scenario_data(SCENARIOS / "headrest_22deg.toml")
    data["posture"] = {"upper_neck": [0.0, 40.0, 0.0]}
    scenario = scenario_from_data(data, SCENARIOS / "headrest_22deg.toml")
    with pytest.raises(ScenarioError) as info:
        build(scenario)
    message = str(info.value)
    assert "headrest_22deg.toml" in message
    # 40 deg added to the 11 deg head-level flexion, against the calibrated set's 39 deg
    # flexion stop (the Hybrid III corridor law's 78 deg for the neck, per joint)
    assert "upper_neck.y at 51.0°" in message and "..39.0°" in message
    assert "[posture]" in message


@pytest.mark.parametrize(("value", "expected"), [(True, 1.0), (False, 0.0), (0.25, 0.25)])
def test_head_level_reads_true_false_or_a_fraction(value, expected):
    data = read_scenario_data(SCENARIOS / "headrest_22deg.toml")
    data["posture"] = {"head_level": value}
    assert scenario_from_data(data, SCENARIOS / "x.toml").posture.head_level == expected


@pytest.mark.parametrize("value", [1.5, -0.1, "yes"])
def test_head_level_out_of_range_is_refused(value):
    data = read_scenario_data(SCENARIOS / "headrest_22deg.toml")
    data["posture"] = {"head_level": value}
    with pytest.raises(ScenarioError, match=r"x\.toml.*head_level.*\[0, 1\]"):
        scenario_from_data(data, SCENARIOS / "x.toml")


@pytest.mark.parametrize("angle", [9.0, 22.0, 35.0])
def test_upper_arms_rest_on_the_seatback_forearms_along_the_thighs(angle):
    """Each upper arm swings back from the trunk line until its elbow sphere touches the
    seatback (a vertical one would pass through it at these reclines); the forearm stays
    parallel to the (flat) seat pan."""
    sim = build(headrest_scenario(angle, 0.05))
    model, q = sim.occupant.model, sim.q_initial
    for side in ("left", "right"):
        centres, radii = sphere_centres(sim.occupant, q, (f"upper_arm_{side}",))
        gap = np.min(
            (centres - sim.planes["seatback"].origin) @ sim.planes["seatback"].normal - radii
        )
        # brentq to 1e-10 rad on a lever of 0.3 m
        assert gap == pytest.approx(0.0, abs=1e-9)
        i = model.idx_qs[model.getJointId(f"shoulder_{side}")]
        extension = pin.log3(pin.Quaternion(q[i + 3], q[i], q[i + 1], q[i + 2]).matrix())[1]
        assert 0.0 < extension < np.radians(angle)  # between the trunk line and vertical
        elbow = q[model.idx_qs[model.getJointId(f"elbow_{side}")]]
        # recline opened, shoulder extension taken back: rounding only
        assert elbow == pytest.approx(np.radians(angle) - extension, abs=1e-12)
        data = model.createData()
        pin.forwardKinematics(model, data, q)
        forearm = data.oMi[model.getJointId(f"elbow_{side}")].rotation[:, 0]
        np.testing.assert_allclose(forearm, [1.0, 0.0, 0.0], atol=1e-12)  # horizontal


def test_arms_set_in_the_posture_are_left_alone():
    scenario = headrest_scenario(22.0, 0.05)
    scenario = scenario.replace(posture=Posture(rotations={"shoulder_left": (0.0, 0.0, 0.0)}))
    sim = build(scenario)
    model, q = sim.occupant.model, sim.q_initial
    left = q[model.idx_qs[model.getJointId("shoulder_left")] :][:4]
    right = q[model.idx_qs[model.getJointId("shoulder_right")] :][:4]
    np.testing.assert_allclose(left, [0.0, 0.0, 0.0, 1.0], atol=1e-15)
    assert right[1] > 0.0  # the right arm was swung back onto the seatback


@pytest.mark.parametrize(
    "f, low, high, root",
    [
        (lambda x: np.cos(x) - 0.5, 0.0, 2.0, np.pi / 3),  # decreasing through the root
        (lambda x: x**3 - 2.0, 0.0, 2.0, 2.0 ** (1 / 3)),  # increasing
        (lambda x: x - 1.0, 0.0, 1.0, 1.0),  # root at an end
    ],
)
def test_bisect_root_finds_the_closed_form_root(f, low, high, root):
    from rearimpact.model.seat import bisect_root

    assert bisect_root(f, low, high, 1e-10) == pytest.approx(root, abs=1e-10)
