"""Bodies mounted on the vehicle, added to an occupant's multibody model.

A force-element type may ask for rigid bodies of its own
(:meth:`~rearimpact.forces.element_type.ElementType.mounted_bodies`: the seatback on its
recliner). :func:`with_mounted_bodies` appends each as a revolute joint whose parent is the
universe (the occupant's floating pelvis is the model's other root), after the occupant's
joints, so the occupant's joint ids and configuration indices do not change and Pinocchio's
ABA integrates the bodies with the occupant. The joint frame coincides with B1 at angle 0.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from rearimpact.exceptions import ModelError
from rearimpact.model.occupant import Occupant


@dataclass(frozen=True, eq=False)
class MountedBody:
    """A rigid body on a revolute joint on the vehicle (a child of the universe).

    Every vector is in B1 at the joint's zero angle, which is the body's design position:
    the joint frame then coincides with B1, so geometry given in B1 at q = 0 is geometry in
    the body's frame.

    Attributes:
        name: the body's link and joint name.
        pivot: a point of the joint axis [m].
        axis: unit joint axis (the positive rotation) [-].
        mass: [kg], > 0.
        com: mass centre [m].
        inertia: (3, 3) inertia about the mass centre [kg·m²].
        planes: the seat planes that move with the body (by contact name).
    """

    name: str
    pivot: np.ndarray
    axis: np.ndarray
    mass: float
    com: np.ndarray
    inertia: np.ndarray
    planes: tuple[str, ...] = ()


def with_mounted_bodies(occupant: Occupant, bodies: Sequence[MountedBody]) -> Occupant:
    """Return ``occupant`` with ``bodies`` added to its model (``occupant`` if none).

    Each body becomes a link of its own name on a joint of its own name; it has no visual
    shapes (playback draws the seat planes it carries).

    Args:
        occupant: the loaded occupant.
        bodies: the bodies, each on a revolute joint on the vehicle.

    Raises:
        ModelError: a body's name is already a link or joint of the occupant.
    """
    if not bodies:
        return occupant
    model = pin.Model(occupant.model)
    link_joint, placement = dict(occupant.link_joint), dict(occupant.link_placement)
    for body in bodies:
        if body.name in link_joint or model.existJointName(body.name):
            raise ModelError(
                f"{occupant.path}: the occupant has a link or joint named "
                f"'{body.name}', the name of a body mounted on the vehicle; "
                "rename it in the URDF"
            )
        axis = np.asarray(body.axis, dtype=float)
        jid = model.addJoint(
            0,
            pin.JointModelRevoluteUnaligned(axis / np.linalg.norm(axis)),
            pin.SE3(np.eye(3), np.asarray(body.pivot, dtype=float)),
            body.name,
        )
        com = np.asarray(body.com, dtype=float) - body.pivot
        model.appendBodyToJoint(
            jid, pin.Inertia(body.mass, com, np.asarray(body.inertia)), pin.SE3.Identity()
        )
        frame = model.addJointFrame(jid, 0)
        model.addBodyFrame(body.name, jid, pin.SE3.Identity(), frame)
        link_joint[body.name], placement[body.name] = jid, np.eye(4)
    return dataclasses.replace(
        occupant, model=model, link_joint=link_joint, link_placement=placement
    )
