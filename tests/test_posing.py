"""Seat geometry a scenario sets: the pan angle in the posture, the floor and the headrest.

Each test states the geometry of the seat as the ``rearimpact.model.seat`` docstring defines it
(angles from the vehicle axes, lengths along the seatback from the seat reference point)
and checks the built simulation against that hand geometry, not against the functions
that place the planes.
"""

import dataclasses
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from rearimpact.config.scenario import load_scenario
from rearimpact.engine.simulation import build
from rearimpact.forces.base import BodyKinematics
from rearimpact.forces.plane_contact import PlaneContact
from rearimpact.model.seat import sphere_centres

SCENARIO = Path(__file__).resolve().parent.parent / "scenarios" / "headrest_22deg.toml"


def _built(**seat):
    scenario = load_scenario(SCENARIO)
    return build(scenario.replace(seat=dataclasses.replace(scenario.seat, **seat)))


def _origins(sim):
    model = sim.occupant.model
    data = model.createData()
    pin.forwardKinematics(model, data, sim.q_initial)
    return lambda joint: data.oMi[model.getJointId(joint)].translation


def _pitch_deg(vector):
    """Angle of ``vector`` above the forward x axis in the x-z plane [deg]."""
    return np.degrees(np.arctan2(vector[2], vector[0]))


@pytest.mark.parametrize("pan", [-8.0, 0.0, 12.0])
def test_thighs_follow_the_tilted_pan_shanks_stay_vertical(pan):
    """A front-up pan (positive angle) lifts the knees: hip-to-knee rises by the pan angle.

    The hand answer: the thigh lies on the pan, pitched up by ``pan_angle_deg``; the knee
    opens by the same angle, so the shank hangs vertically; the forearm is parallel to the
    thigh. Posing is exact (quaternion products): tolerance 1e-9 deg, rounding only.
    """
    sim = _built(pan_angle_deg=pan)
    origin = _origins(sim)
    for side in ("left", "right"):
        thigh = origin(f"knee_{side}") - origin(f"hip_{side}")
        shank = origin(f"ankle_{side}") - origin(f"knee_{side}")
        assert _pitch_deg(thigh) == pytest.approx(pan, abs=1e-9)
        assert _pitch_deg(shank) == pytest.approx(-90.0, abs=1e-9)
    model = sim.occupant.model
    data = model.createData()
    pin.forwardKinematics(model, data, sim.q_initial)
    forearm = data.oMi[model.getJointId("elbow_left")].rotation[:, 0]
    assert _pitch_deg(forearm) == pytest.approx(pan, abs=1e-9)


def _lowest_foot(sim):
    centres, radii = sphere_centres(sim.occupant, sim.q_initial, ("foot_left", "foot_right"))
    return float(np.min(centres[:, 2] - radii))


def test_floor_height_places_the_floor_there_and_default_is_the_lowest_foot_sphere():
    default = _built()
    assert default.planes["floor"].origin[2] == pytest.approx(_lowest_foot(default), abs=1e-15)
    lowered = _built(floor_height=-0.6)
    floor = lowered.planes["floor"]
    np.testing.assert_array_equal(floor.normal, [0.0, 0.0, 1.0])
    assert floor.origin[2] == -0.6
    # the given floor is well below the feet (about -0.43 m): they hang free of it
    assert _lowest_foot(lowered) - floor.origin[2] > 0.1


def _headrest_force(sim, along, across, depth=0.005, radius=0.05):
    """Normal force [N] on a still sphere pressed ``depth`` into the headrest face.

    The sphere's centre is ``along`` [m] up the seatback from the seat reference point and
    ``across`` [m] to the side of the centreline, on the face's normal line.
    """
    plane = sim.planes["headrest"]
    back = np.radians(sim.scenario.seat.back_angle_deg)
    up = np.array([-np.sin(back), 0.0, np.cos(back)])
    normal = np.array([np.cos(back), 0.0, np.sin(back)])
    face = float(plane.origin @ normal)
    centre = up * along + np.array([0.0, across, 0.0]) + normal * (face + radius - depth)
    element = PlaneContact(
        "headrest",
        plane,
        sim.scenario.contacts["headrest"].law,
        [1],
        [[0.0, 0.0, 0.0]],
        [radius],
        ["probe"],
    )
    element.bind({1: 0})
    kin = BodyKinematics(
        0.0,
        np.zeros(0),
        np.zeros(0),
        np.array([1]),
        np.eye(3)[None],
        centre[None],
        np.zeros((1, 3)),
        np.zeros((1, 3)),
    )
    force = element.evaluate(kin, element.initial_memory()).forces[0]
    return float(force @ normal)


@pytest.mark.parametrize(("top", "length", "width"), [(0.9, 0.25, 0.28), (0.8, 0.1, 0.4)])
def test_headrest_spans_length_below_its_top_and_its_width(top, length, width):
    """The headrest pushes fully on a sphere ``edge_taper`` inside its rectangle, less
    1 mm inside, and not at all 1 mm outside.

    The rectangle runs from ``headrest_top - headrest_length`` to ``headrest_top`` along
    the seatback and ``±headrest_width / 2`` across; its contact fades over the seat's
    ``edge_taper`` (20 mm) inside the border.
    """
    sim = _built(headrest_top=top, headrest_length=length, headrest_width=width)
    middle, rim = top - length / 2, sim.scenario.seat.edge_taper
    assert rim == 0.02

    def ring(inset):
        return [
            (top - inset, 0.0),
            (top - length + inset, 0.0),
            (middle, width / 2 - inset),
            (middle, -width / 2 + inset),
        ]

    for along, across in ring(rim):
        # 5 mm into a linear range of stiffness K0 = 48 570 N/m: about 240 N
        assert _headrest_force(sim, along, across) > 100.0, (along, across)
    for along, across in ring(1e-3):
        assert 0.0 < _headrest_force(sim, along, across) < 10.0, (along, across)
    for along, across in ring(-1e-3):
        assert _headrest_force(sim, along, across) == 0.0, (along, across)
