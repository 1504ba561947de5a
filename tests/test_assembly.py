"""The model's one-call assembly: the occupant posed in its seat, its planes and contact links."""

import numpy as np
import pytest

from rearimpact.exceptions import ScenarioError
from rearimpact.model.assembly import assemble
from rearimpact.model.mounted import MountedBody
from rearimpact.model.rig import RigSpec
from rearimpact.model.seat import Posture, SeatSpec, sphere_centres
from rearimpact.shipped import default_occupant

LINKS = {
    "seat_pan": ("pelvis", "thigh_left", "thigh_right"),
    "seatback": ("pelvis", "chest"),
    "headrest": ("head",),
    "floor": ("foot_left", "foot_right"),
}
"""Contact links as a scenario names them: link roles."""
PIVOT = np.array([0.05, 0.0, -0.02])
SEATBACK_BODY = MountedBody(
    "seatback",
    PIVOT,
    np.array([0.0, -1.0, 0.0]),
    10.0,
    np.array([-0.1, 0.0, 0.4]),
    np.eye(3),
    ("seatback", "headrest"),
)


def gap(assembly, contact: str, links: tuple[str, ...]) -> float:
    """Smallest distance [m] of the spheres on ``links`` from the plane of ``contact``."""
    plane = assembly.planes[contact]
    centres, radii = sphere_centres(assembly.occupant, assembly.configuration, links)
    return float(np.min((centres - plane.origin) @ plane.normal - radii))


@pytest.fixture(scope="module")
def seated():
    return assemble(default_occupant(), SeatSpec(), Posture(), LINKS)


def test_contact_links_are_resolved_from_the_roles_the_urdf_declares(seated):
    roles = seated.occupant.roles.links
    assert seated.contact_links == {
        name: tuple(roles[r] for r in given) for name, given in LINKS.items()
    }


def test_the_pelvis_just_touches_the_pan_and_the_trunk_the_seatback(seated):
    # place_in_seat closes both linear gaps by alternate projection: to rounding
    assert gap(seated, "seat_pan", seated.contact_links["seat_pan"]) == pytest.approx(0.0, abs=1e-9)
    assert gap(seated, "seatback", seated.contact_links["seatback"]) == pytest.approx(0.0, abs=1e-9)


def test_the_floor_is_under_the_lowest_foot_sphere_without_a_floor_height(seated):
    assert gap(seated, "floor", seated.contact_links["floor"]) == pytest.approx(0.0, abs=1e-12)


def test_a_plane_a_mounted_body_carries_is_given_in_its_joint_frame():
    assembly = assemble(default_occupant(), SeatSpec(), Posture(), LINKS, (SEATBACK_BODY,))
    for name in ("seatback", "headrest"):
        in_b1, in_body = assembly.planes[name], assembly.contact_plane(name)
        np.testing.assert_allclose(in_body.origin, in_b1.origin - PIVOT, atol=1e-15)
        np.testing.assert_allclose(in_body.normal, in_b1.normal, atol=1e-15)
        assert assembly.plane_body(name) is SEATBACK_BODY
    assert assembly.plane_body("seat_pan") is None
    assert assembly.contact_plane("seat_pan") is assembly.planes["seat_pan"]
    assert "seatback" in assembly.occupant.link_joint


def test_a_rig_without_a_seat_has_no_planes_and_welds_the_held_body():
    assembly = assemble(default_occupant(), SeatSpec(), Posture(), LINKS, rig=RigSpec("chest"))
    assert assembly.planes == {}
    chest = assembly.occupant.roles.link("chest")
    assert assembly.occupant.link_joint[chest] == 0
    assert not [s for s in assembly.contact_spheres("seatback") if s.link == chest]


def test_a_seatback_contact_of_the_arms_only_is_refused_naming_the_links():
    arms = {**LINKS, "seatback": ("upper_arm_left", "upper_arm_right")}
    with pytest.raises(ScenarioError, match=r"\[contact.seatback\] links = \['upper_arm_left'"):
        assemble(default_occupant(), SeatSpec(), Posture(), arms)
