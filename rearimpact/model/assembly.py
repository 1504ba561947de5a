"""The occupant assembled for a run: loaded, posed in its seat (or held by its rig), planes laid.

:func:`assemble` is the one call that goes from the occupant's URDF and the seat, posture
and rig records to an :class:`Assembly`, a value the engine composes the force elements on
(:func:`rearimpact.engine.simulation.build`). In order it

1. loads the occupant and checks its roles (:mod:`rearimpact.model.roles`);
2. mounts the bodies the force elements ask for on the vehicle (the seatback on its
   recliner; :mod:`rearimpact.model.mounted`);
3. resolves each contact's links (a link role names its link), once;
4. poses the occupant: in the seat (:mod:`rearimpact.model.seat`: the posed configuration,
   the pelvis placed against the pan and seatback, the upper arms laid on the seatback), or,
   for a rig without a seat, in its zero posture turned as the rig holds it
   (:func:`~rearimpact.model.rig.rig_configuration`);
5. welds the bodies a rig holds to the sled (:func:`~rearimpact.model.rig.held_on_sled`);
6. lays out the seat planes in B1: the pan and seatback from the seat, the headrest at its
   backset behind the posed head, the floor at ``floor_height`` or under the lowest floor
   sphere (none without a seat).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rearimpact.exceptions import ScenarioError
from rearimpact.model.mounted import MountedBody, with_mounted_bodies
from rearimpact.model.occupant import ContactSphere, Occupant, load_occupant
from rearimpact.model.plane import Plane
from rearimpact.model.rig import RigSpec, held_link, held_on_sled, rig_configuration
from rearimpact.model.seat import (
    Posture,
    SeatSpec,
    arm_links,
    back_plane,
    floor_plane,
    headrest_plane,
    pan_plane,
    place_in_seat,
    posed_configuration,
    rest_arms,
    seatback_normal,
    sphere_centres,
)

SEAT_CONTACTS = ("seat_pan", "seatback", "floor")
"""The contacts every seat has; ``headrest`` too when the seat has one."""


@dataclass(frozen=True)
class Assembly:
    """The occupant posed for a run, with its seat planes and contact links.

    Attributes:
        occupant: the occupant, with the bodies mounted on the vehicle, reduced to its
            free bodies when a rig holds it (:func:`~rearimpact.model.rig.held_on_sled`).
        configuration: the posed configuration ``q`` (before settling).
        planes: the seat planes by contact name, in B1 at the posed configuration (none for
            a rig without a seat).
        contact_links: each contact's links, link roles resolved to link names.
        bodies: the bodies mounted on the vehicle.
    """

    occupant: Occupant
    configuration: np.ndarray
    planes: Mapping[str, Plane]
    contact_links: Mapping[str, tuple[str, ...]]
    bodies: tuple[MountedBody, ...] = ()

    @property
    def mounted_joints(self) -> frozenset[str]:
        """The joints of the bodies mounted on the vehicle (one per body, of its name)."""
        return frozenset(body.name for body in self.bodies)

    def contact_spheres(self, contact: str) -> tuple[ContactSphere, ...]:
        """Return the spheres of ``contact`` that can move (welded ones move with the seat)."""
        return tuple(
            s for s in self.occupant.spheres_on(self.contact_links[contact]) if s.joint_id != 0
        )

    def plane_body(self, contact: str) -> MountedBody | None:
        """Return the mounted body that carries the plane of ``contact``, if one does."""
        return next((body for body in self.bodies if contact in body.planes), None)

    def contact_plane(self, contact: str) -> Plane:
        """Return the plane of ``contact`` in the frame it is fixed in.

        B1 for a fixed plane; for a plane a mounted body carries, the body's joint frame at
        angle 0 (B1 moved to the pivot).
        """
        plane, body = self.planes[contact], self.plane_body(contact)
        return (
            plane if body is None else dataclasses.replace(plane, origin=plane.origin - body.pivot)
        )


def assemble(
    occupant_path: Path,
    seat: SeatSpec,
    posture: Posture,
    contact_links: Mapping[str, tuple[str, ...]],
    bodies: Sequence[MountedBody] = (),
    rig: RigSpec | None = None,
    source: Path | None = None,
) -> Assembly:
    """Return the occupant of ``occupant_path`` posed in ``seat`` (see the module docstring).

    Args:
        occupant_path: the occupant URDF.
        seat: the seat.
        posture: the head level and joint rotations added to the seated posture.
        contact_links: each contact's links as the scenario names them (roles or links).
        bodies: the bodies the force elements mount on the vehicle.
        rig: the body a sled holds, if any.
        source: the scenario file, named in messages.

    Raises:
        ModelError: a bad occupant, or a contact's link without a sphere; ScenarioError: a
            seatback contact of the arms only, a bad posture or rig.
    """
    occupant = load_occupant(occupant_path)
    occupant.check_roles()
    occupant = with_mounted_bodies(occupant, bodies)
    links = {
        contact: tuple(occupant.roles.link(name) for name in names)
        for contact, names in contact_links.items()
    }
    seated = rig is None or rig.seated
    if seated:
        q = _seated_configuration(occupant, seat, posture, links, contact_links, source)
    else:
        q = rig_configuration(occupant, rig, posture, source)
    if rig is not None:
        occupant, q = held_on_sled(occupant, q, held_link(occupant, rig, source))
    planes = _seat_planes(occupant, q, seat, links) if seated else {}
    return Assembly(occupant, q, planes, links, tuple(bodies))


def _seated_configuration(
    occupant: Occupant,
    seat: SeatSpec,
    posture: Posture,
    links: Mapping[str, tuple[str, ...]],
    given: Mapping[str, tuple[str, ...]],
    source: Path | None,
) -> np.ndarray:
    """Return the occupant posed in ``seat`` (:mod:`rearimpact.model.seat`).

    ``links`` are each contact's links resolved, ``given`` as the scenario names them (for
    messages).

    Raises:
        ModelError: a contact's link without a sphere; ScenarioError: a seatback contact
            of the arms only, or a bad posture.
    """
    headrest = ("headrest",) if seat.headrest else ()
    for name in (*SEAT_CONTACTS, *headrest):
        occupant.contact_spheres(links[name], f"the {name} contact")
    q = posed_configuration(occupant, seat, posture, source)
    arms = arm_links(occupant)
    trunk = tuple(link for link in links["seatback"] if link not in arms)
    if not trunk:
        raise ScenarioError(
            f"{source}: [contact.seatback] links = {list(given['seatback'])}; the seat places "
            f"the occupant by its trunk: name a link other than {' and '.join(sorted(arms))}"
        )
    q = place_in_seat(occupant, q, seat, links["seat_pan"], trunk)
    return rest_arms(occupant, q, seat, posture)


def _seat_planes(
    occupant: Occupant, q: np.ndarray, seat: SeatSpec, links: Mapping[str, tuple[str, ...]]
) -> dict[str, Plane]:
    """Return the seat planes in B1, the headrest and floor placed from the posed ``q``."""
    planes = {"seat_pan": pan_plane(seat), "seatback": back_plane(seat)}
    if seat.headrest:
        centres, radii = sphere_centres(occupant, q, links["headrest"])
        head_back = float(np.min(centres @ seatback_normal(seat) - radii))
        planes["headrest"] = headrest_plane(seat, head_back)
    height = seat.floor_height
    if height is None:
        centres, radii = sphere_centres(occupant, q, links["floor"])
        height = float(np.min(centres[:, 2] - radii))
    planes["floor"] = floor_plane(height)
    return planes
