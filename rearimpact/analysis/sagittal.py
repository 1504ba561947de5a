"""The paper's standard output channels: sagittal rotations and resultant accelerations.

Definitions (B1: x forward, y left, z up):

- The *sagittal angle* of a body is the direction of its link z axis (up along the
  segment in the seated posture) projected on the x-z plane, atan2(-z_x, z_z): zero when
  upright, positive when the top of the segment leans rearward (extension).
- ``chest_rotation_deg``: sagittal angle of ``chest`` minus its value at t = 0 (Figs 6-8).
- ``neck_rotation_deg``: the same for ``neck`` (Figs 9-11).
- ``head_chest_rotation_deg``: sagittal angle of ``head`` minus that of ``chest``, minus
  the same difference at t = 0 (Figs 14-15); positive = head extended relative to chest.
- ``head_accel_g``, ``chest_accel_g``: magnitude of the mass-centre acceleration in the
  inertial frame R (sled acceleration added back, gravity not subtracted) [g] (Figs 12-13).
- ``head_x_b1_m``, ``pelvis_x_b1_m``, ``pelvis_z_b1_m``: mass-centre coordinates in B1 [m].

- ``pelvis_ramp_mm``: travel of the pelvis mass centre up the seatback since t = 0 [mm]
  (:func:`pelvis_ramp`; it needs the seat, so
  :func:`rearimpact.analysis.derived.derived_channels` adds it).

Each channel is named after its link role (:mod:`rearimpact.model.roles`) and computed
from the link the result's roles map it to; channels whose links the occupant lacks are
left out.
"""

from __future__ import annotations

import numpy as np

from rearimpact.constants import G
from rearimpact.model.roles import Roles
from rearimpact.model.seat import SeatSpec, seatback_up
from rearimpact.results.result import Result


def sagittal_angle(rotation: np.ndarray) -> np.ndarray:
    """Return the sagittal angle [rad] of bodies with rotation matrices ``(..., 3, 3)``."""
    z_axis = rotation[..., :, 2]
    return np.arctan2(-z_axis[..., 0], z_axis[..., 2])


def _unwrap_relative(angle: np.ndarray) -> np.ndarray:
    return np.degrees(np.unwrap(angle - angle[0]))


def standard_channels(result: Result) -> dict[str, np.ndarray]:
    """Compute the standard channels of the link roles the occupant has, named by role."""
    names, roles = list(result.body_names), Roles.from_metadata(result.metadata)
    body = {
        role: names.index(roles.link(role))
        for role in ("chest", "neck", "head", "pelvis")
        if roles.link(role) in names
    }
    angle = {role: sagittal_angle(result.body_rotation[:, b]) for role, b in body.items()}
    out: dict[str, np.ndarray] = {}
    for role in ("chest", "neck", "pelvis"):
        if role in angle:
            out[f"{role}_rotation_deg"] = _unwrap_relative(angle[role])
    if "head" in angle and "chest" in angle:
        out["head_chest_rotation_deg"] = _unwrap_relative(angle["head"] - angle["chest"])
    _, _, com_acc = result.com_kinematics("R")
    for role in ("head", "chest", "pelvis"):
        if role in body:
            b = body[role]
            out[f"{role}_accel_g"] = np.linalg.norm(com_acc[:, b], axis=1) / G
            out[f"{role}_accel_x_b1_g"] = result.com_acceleration[:, b, 0] / G
            out[f"{role}_x_b1_m"] = result.com_position[:, b, 0]
            out[f"{role}_z_b1_m"] = result.com_position[:, b, 2]
    return out


def pelvis_ramp(result: Result, seat: SeatSpec) -> np.ndarray:
    """Return the travel of the pelvis mass centre up the seatback since t = 0 [m].

    Positive when the occupant "ramps" (slides up the seatback), the motion the paper's
    loose lap belt is there to limit.
    """
    pelvis = Roles.from_metadata(result.metadata).link("pelvis")
    position = result.com_position[:, result.body_index(pelvis)]
    return (position - position[0]) @ seatback_up(seat)
