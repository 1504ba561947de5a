"""Seat-design channels: the seatback's rotation and the head-to-head-restraint distance.

- ``seatback_rotation_deg``: sagittal rotation of the seatback body since t = 0 (its
  dynamic opening from the settled angle), rearward positive; only with a yielding
  seatback (``[seat.recliner]``, :mod:`rearimpact.forces.recliner`).
- ``head_headrest_distance_m``: horizontal distance from the head mass centre to the
  head-restraint face at the head mass centre's height, positive while the head is in
  front of it; the face moves with its body when it is carried by one (the seatback on a
  recliner: the drawing's ``plane_bodies``). Only with a head restraint. The face is the
  contact plane extended (its edges are ignored).
"""

from __future__ import annotations

import numpy as np

from rearimpact.analysis.sagittal import sagittal_angle
from rearimpact.forces.recliner import SEATBACK
from rearimpact.model.roles import Roles
from rearimpact.results.result import Result

HEADREST = "headrest"
"""The head restraint's contact plane (by contact name)."""


def seat_channels(result: Result) -> dict[str, np.ndarray]:
    """Return the channels of the module docstring that ``result`` allows."""
    out: dict[str, np.ndarray] = {}
    names = list(result.body_names)
    if SEATBACK in names:
        angle = sagittal_angle(result.body_rotation[:, names.index(SEATBACK)])
        out["seatback_rotation_deg"] = np.degrees(np.unwrap(angle - angle[0]))
    drawing = result.metadata.get("drawing", {})
    planes = drawing.get("planes", {})
    head = Roles.from_metadata(result.metadata).link("head")
    if HEADREST in planes and head in names:
        plane = planes[HEADREST]
        origin, normal = placed_plane(
            result.body_rotation,
            result.joint_position,
            drawing.get("plane_bodies", {}).get(HEADREST),
            plane["origin"],
            plane["normal"],
        )
        com = result.com_position[:, names.index(head)]
        face_x = origin[:, 0] - (com[:, 2] - origin[:, 2]) * normal[:, 2] / normal[:, 0]
        out["head_headrest_distance_m"] = com[:, 0] - face_x
    return out


def placed_plane(
    rotation: np.ndarray, position: np.ndarray, body: int | None, origin, normal
) -> tuple[np.ndarray, np.ndarray]:
    """Return the (m, 3) B1 origin [m] and normal of a plane at m samples.

    Args:
        rotation: (m, b, 3, 3) body rotations (:attr:`Result.body_rotation` or frames of it).
        position: (m, b, 3) joint-frame origins [m] (:attr:`Result.joint_position`).
        body: Pinocchio joint id of the body carrying the plane, ``None`` for a fixed plane.
        origin: (3,) the plane's origin [m], in B1 or in its body's joint frame.
        normal: (3,) its unit normal, likewise.
    """
    origin, normal = np.asarray(origin, dtype=float), np.asarray(normal, dtype=float)
    m = len(rotation)
    if body is None:
        return np.broadcast_to(origin, (m, 3)), np.broadcast_to(normal, (m, 3))
    turn = rotation[:, body - 1]
    return (
        position[:, body - 1] + np.einsum("mij,j->mi", turn, origin),
        np.einsum("mij,j->mi", turn, normal),
    )
