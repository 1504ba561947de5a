"""Seat-design channels: the seatback's rotation and the head-to-head-restraint distance.

- ``seatback_rotation_deg``: sagittal rotation of the seatback body since t = 0 (its
  dynamic opening from the settled angle), rearward positive; only with a yielding
  seatback (``[seat.recliner]``, :mod:`rearimpact.forces.recliner`).
- ``head_headrest_distance_m``: horizontal distance from the head mass centre to the
  head-restraint face at the head mass centre's height, positive while the head is in
  front of it; the face moves with the seatback when the seatback is a body. Only with a
  head restraint. The face is the contact plane extended (its edges are ignored).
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
    n = len(result.time)
    rotation, pivot = np.broadcast_to(np.eye(3), (n, 3, 3)), np.zeros((n, 3))
    if SEATBACK in names:
        b = names.index(SEATBACK)
        rotation, pivot = result.body_rotation[:, b], result.joint_position[:, b]
        angle = sagittal_angle(rotation)
        out["seatback_rotation_deg"] = np.degrees(np.unwrap(angle - angle[0]))
    planes = result.metadata.get("drawing", {}).get("planes", {})
    head = Roles.from_metadata(result.metadata).link("head")
    if HEADREST in planes and head in names:
        plane = planes[HEADREST]
        origin = pivot + rotation @ (np.asarray(plane["origin"], dtype=float) - pivot[0])
        normal = rotation @ np.asarray(plane["normal"], dtype=float)
        com = result.com_position[:, names.index(head)]
        face_x = origin[:, 0] - (com[:, 2] - origin[:, 2]) * normal[:, 2] / normal[:, 0]
        out["head_headrest_distance_m"] = com[:, 0] - face_x
    return out
