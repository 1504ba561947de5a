"""The head-restraint geometry a rating protocol measures, taken from a simulated seat.

At the first sample of a result (t = 0: the occupant settled in the seat, before the
pulse), with the head's collision spheres and the head-restraint plane as simulated
(carried by the seatback on a recliner, :func:`rearimpact.analysis.seat_outputs.placed_plane`):

- **backset** [mm]: horizontally from the back of the head (the rearmost point of the
  head's spheres, at that point's height) to the head-restraint face, as the RCAR head
  restraint measuring device and FMVSS 202a measure it. (The scenario key
  ``seat.backset`` is the horizontal travel that brings the head onto the inclined face,
  shorter by ``r (1 / cos(recline) - 1)`` for a sphere of radius ``r``.)
- **effective height** [mm]: from the H-point to the top edge of the head restraint,
  along the seatback (the torso line), as Euro NCAP and FMVSS 202a measure height; the
  H-point is taken as the midpoint of the hip joint centres.
- **below head top** [mm]: vertically from the top of the head (the highest point of
  its spheres) down to the head restraint's top edge, as IIHS reports "distance below top
  of head" (negative when the restraint reaches above the head).

The head restraint is measured as the plane it is (its face extended, the top edge at
``half_u`` along ``u`` from its origin); the H-point of a human model is not that of an
H-point machine, and these are the simulated occupant's head and hips, not a HRMD's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rearimpact.analysis.seat_outputs import HEADREST, placed_plane
from rearimpact.exceptions import ProtocolError
from rearimpact.model.roles import Roles
from rearimpact.results.result import Result

HIPS = ("hip_left", "hip_right")
"""Joint roles whose centres' midpoint is the H-point."""


@dataclass(frozen=True)
class SeatGeometry:
    """The measured geometry [mm] (module docstring)."""

    backset: float
    effective_height: float
    below_head_top: float

    def as_dict(self) -> dict[str, float]:
        """Return the values by measure name."""
        return {
            "backset": self.backset,
            "effective_height": self.effective_height,
            "below_head_top": self.below_head_top,
        }


def seat_geometry(result: Result, source: str = "the result") -> SeatGeometry:
    """Return the head-restraint geometry of ``result`` at its first sample.

    Raises:
        ProtocolError: naming ``source``: the seat has no head restraint, or the result
            carries no drawing geometry (an older result).
    """
    drawing = result.metadata.get("drawing", {})
    planes = drawing.get("planes", {})
    if HEADREST not in planes:
        raise ProtocolError(
            f"{source}: the seat has no head restraint ([seat] headrest = "
            "false); a rating protocol needs one"
        )
    plane = planes[HEADREST]
    body = drawing.get("plane_bodies", {}).get(HEADREST)
    origin, normal = (
        x[0]
        for x in placed_plane(
            result.body_rotation[:1],
            result.joint_position[:1],
            body,
            plane["origin"],
            plane["normal"],
        )
    )
    u = placed_plane(
        result.body_rotation[:1], result.joint_position[:1], body, np.zeros(3), plane["u"]
    )[1][0]
    top = origin + u * plane["half_u"]
    roles = Roles.from_metadata(result.metadata)
    head = roles.link("head")
    centres, radii = _spheres(result, drawing, head)
    rears = centres - np.outer(radii, [1.0, 0.0, 0.0])
    faces = origin[0] - (rears[:, 2] - origin[2]) * normal[2] / normal[0]
    back = int(np.argmin(rears[:, 0] - faces))
    point, face_x = rears[back], faces[back]
    joints = list(result.joint_names)
    hips = [result.joint_position[0, joints.index(roles.joint(j))] for j in HIPS]
    h_point = np.mean(hips, axis=0)
    head_top = float(np.max(centres[:, 2] + radii))
    return SeatGeometry(
        backset=float(point[0] - face_x) * 1e3,
        effective_height=float((top - h_point) @ u) * 1e3,
        below_head_top=(head_top - float(top[2])) * 1e3,
    )


def _spheres(result: Result, drawing: dict, link: str) -> tuple[np.ndarray, np.ndarray]:
    """B1 centres [m] and radii [m] of ``link``'s collision spheres at the first sample."""
    spheres = [s for s in drawing.get("spheres", []) if s["link"] == link]
    if not spheres:
        raise ProtocolError(f"the result has no collision spheres on the head link {link!r}")
    centres = np.array(
        [
            result.joint_position[0, s["joint_id"] - 1]
            + result.body_rotation[0, s["joint_id"] - 1] @ np.asarray(s["center"])
            for s in spheres
        ]
    )
    return centres, np.array([s["radius"] for s in spheres])
