"""A test rig: part of the occupant held rigidly on the sled, the rest free.

A laboratory test often drives one body of a specimen instead of seating a whole person:
Stemper (2004) potted T1 of an isolated head and neck in a cup bolted to a sled. A
scenario's ``[rig]`` table (:class:`RigSpec`) names the held body (a link role such as
``chest``, which carries T1, or a link name). At build:

1. the occupant is posed: seated as usual when the scenario has a ``[seat]`` table, else
   in its zero posture with the ``[posture]`` rotations, turned so the held body is
   pitched by ``pitch_deg`` about the lateral axis, its frame origin at the origin of B1
   (:func:`rig_configuration`);
2. the held body, every body between it and the pelvis and every branch hanging from them
   (legs, lower trunk) is welded to the sled: :func:`held_on_sled` builds Pinocchio's
   reduced model (``pin.buildReducedModel``) with those joints locked at the posed
   configuration. The bodies carried by the held body (for the chest: neck, head, arms)
   keep their joints; bodies mounted on the vehicle (a seatback on its recliner) stay free.

The welded bodies belong to the universe joint 0, i.e. they are fixed in B1. B1 moves with
the pulse, so the held body's inertial acceleration is the pulse, and the free bodies feel
the pseudo-gravity g - a(t)·x̂ of :mod:`rearimpact.engine.dynamics` like any occupant.
Links on joint 0 keep their frames (``Occupant.link_joint`` maps them to 0, their
``link_placement`` is their B1 pose), so a spring or belt point on the held body is a point
fixed on the sled.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from rearimpact.checks import NAME_RULE, FieldError, Span, check_number, is_name
from rearimpact.exceptions import ScenarioError
from rearimpact.model.occupant import ContactSphere, Occupant
from rearimpact.model.seat import Posture, apply_posture_rotations, rot_y, set_rotation

__all__ = [
    "RigSpec",
    "held_link",
    "held_on_sled",
    "rig_configuration",
    "sled_links",
    "welded_joints",
]

PITCH = Span(-90.0, 90.0, "deg")
"""Allowed pitch of the held body [deg]."""
NECK_ROLES = ("lower_neck", "upper_neck")
"""The joints that level the head (``[posture] head_level``), sharing the rotation equally."""


@dataclass(frozen=True)
class RigSpec:
    """The ``[rig]`` table: which body the sled holds, and how.

    Attributes:
        held: the held body: a link role (:data:`~rearimpact.model.roles.LINK_ROLES`) or a
            link name of the occupant.
        pitch_deg: rotation of the held body about the lateral (+y, left) axis from its
            zero-posture orientation [deg], positive turning its top forward (flexion);
            ``None`` when seated (the seat sets it); without a seat 0 when the scenario
            omits it (the zero posture's orientation; stated in scenarios/README.md and
            docs/validation.md).
        seated: the scenario has a ``[seat]``: the occupant is seated and posed in it as
            usual before the held body is welded where it sits.
    """

    held: str
    pitch_deg: float | None = 0.0
    seated: bool = False

    def __post_init__(self) -> None:
        if not is_name(self.held):
            raise FieldError("rig", "held", self.held, f"a link role or link name ({NAME_RULE})")
        if self.seated:
            if self.pitch_deg is not None:
                raise FieldError(
                    "rig",
                    "pitch_deg",
                    self.pitch_deg,
                    "no pitch with a [seat]: the seat sets the held body's "
                    "orientation (remove pitch_deg or the [seat] table)",
                )
        elif self.pitch_deg is None:
            raise FieldError("rig", "pitch_deg", None, f"a number in {PITCH} without a [seat]")
        else:
            object.__setattr__(
                self, "pitch_deg", check_number("rig", "pitch_deg", self.pitch_deg, PITCH)
            )


def held_link(occupant: Occupant, rig: RigSpec, source: Path | None = None) -> str:
    """Return the occupant link the rig holds (its role resolved).

    Raises:
        ScenarioError: the occupant has no such link (names its links), or holding it
            would weld every joint (an end body such as the head carries no joint).
    """
    link = occupant.roles.link(rig.held)
    where = "" if source is None else f"{source}: "
    if link not in occupant.link_joint:
        raise ScenarioError(
            f"{where}rig.held = {rig.held!r}: the occupant {occupant.path} has "
            f"no such link; allowed: a link role or one of its links "
            f"{sorted(occupant.link_joint)}"
        )
    if len(welded_joints(occupant, link)) == len(
        occupant.model.subtrees[occupant.model.getJointId("root")]
    ):
        raise ScenarioError(
            f"{where}rig.held = {rig.held!r}: it carries no joint, so holding "
            "it welds the whole occupant; allowed: a body that carries a "
            "free joint (e.g. chest, pelvis)"
        )
    return link


def _link_pose(occupant: Occupant, q: np.ndarray, link: str) -> pin.SE3:
    """Return the B1 pose of ``link``'s frame at ``q``."""
    pin.forwardKinematics(occupant.model, occupant.data, q)
    joint_pose = occupant.data.oMi[occupant.link_joint[link]]
    placement = occupant.link_placement[link]
    return joint_pose * pin.SE3(placement[:3, :3].copy(), placement[:3, 3].copy())


def rig_configuration(
    occupant: Occupant, rig: RigSpec, posture: Posture, source: Path | None = None
) -> np.ndarray:
    """Return the configuration of an occupant on an unseated rig (step 1 of the module).

    The zero posture, the neck levelling the head (``head_level`` times the pitch, shared
    equally by ``lower_neck`` and ``upper_neck``, opposite to it), then the ``posture``
    rotations; last the root is placed so that the held body's frame is pitched by
    ``pitch_deg`` with its origin at the origin of B1.

    Raises:
        ScenarioError: an unknown held link or posture joint, or a rotation of the wrong
            length.
    """
    link = held_link(occupant, rig, source)
    model = occupant.model
    q = pin.neutral(model)
    pitch = np.radians(rig.pitch_deg)
    if posture.head_level:
        for role in NECK_ROLES:
            joint = occupant.roles.joint(role)
            if model.existJointName(joint):
                set_rotation(model, q, joint, np.array([0.0, -posture.head_level * pitch / 2, 0]))
    q = apply_posture_rotations(occupant, q, posture, source)
    held = _link_pose(occupant, q, link)
    root = pin.XYZQUATToSE3(q[:7])
    target = pin.SE3(rot_y(pitch), np.zeros(3))
    q[:7] = pin.SE3ToXYZQUAT(target * held.inverse() * root)
    return q


def welded_joints(occupant: Occupant, link: str) -> list[int]:
    """Return the ids of the joints :func:`held_on_sled` locks to hold ``link``.

    Every joint of the occupant's tree (the subtree of its root joint ``root``) except
    those carried by ``link`` (below its joint in the tree); bodies mounted on the vehicle
    are not in that tree and stay free.
    """
    model = occupant.model
    root = model.getJointId("root")
    held = occupant.link_joint[link]
    carried = set(model.subtrees[held]) - {held} if held else set()
    return [j for j in model.subtrees[root] if j not in carried]


def held_on_sled(occupant: Occupant, q: np.ndarray, link: str) -> tuple[Occupant, np.ndarray]:
    """Return the occupant with ``link`` welded to the sled at ``q``, and its configuration.

    The reduced model locks :func:`welded_joints` at ``q``; the links, contact spheres and
    visuals keep their places, re-expressed on the joint that now carries them (joint 0,
    B1, for the welded ones).
    """
    model = occupant.model
    reduced = pin.buildReducedModel(model, welded_joints(occupant, link), q)
    q_reduced = pin.neutral(reduced)
    for j in range(1, reduced.njoints):
        source = model.getJointId(reduced.names[j])
        q_reduced[reduced.idx_qs[j] : reduced.idx_qs[j] + reduced.nqs[j]] = q[
            model.idx_qs[source] : model.idx_qs[source] + model.nqs[source]
        ]
    link_joint, placement = {}, {}
    for name in occupant.link_joint:
        frame = reduced.frames[reduced.getFrameId(name, pin.FrameType.BODY)]
        link_joint[name], placement[name] = frame.parentJoint, frame.placement.homogeneous
    spheres = tuple(_moved_sphere(reduced, s) for s in occupant.spheres)
    visuals = tuple(
        dataclasses.replace(
            v,
            joint_id=link_joint[v.link],
            placement=placement[v.link]
            @ np.linalg.inv(occupant.link_placement[v.link])
            @ v.placement,
        )
        for v in occupant.visuals
    )
    held = dataclasses.replace(
        occupant,
        model=reduced,
        link_joint=link_joint,
        link_placement=placement,
        spheres=spheres,
        visuals=visuals,
    )
    return held, q_reduced


def _moved_sphere(reduced: pin.Model, sphere: ContactSphere) -> ContactSphere:
    frame = reduced.frames[
        reduced.getFrameId(f"{sphere.link}/{sphere.name}", pin.FrameType.OP_FRAME)
    ]
    return dataclasses.replace(
        sphere, joint_id=frame.parentJoint, center=frame.placement.translation.copy()
    )


def sled_links(occupant: Occupant) -> dict[str, dict[str, list]]:
    """Return the B1 pose of every link fixed on the sled (on joint 0), JSON-ready.

    ``{link: {"rotation": 3x3 (B1 <- link), "origin": [m]}}``; a result stores it as
    ``metadata["sled_links"]`` so that channels relative to a held body (the head to T1)
    find that body's frame.
    """
    return {
        link: {
            "rotation": occupant.link_placement[link][:3, :3].tolist(),
            "origin": occupant.link_placement[link][:3, 3].tolist(),
        }
        for link, joint in occupant.link_joint.items()
        if joint == 0
    }
