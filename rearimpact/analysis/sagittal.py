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

Channels whose links the occupant lacks are left out.
"""

from __future__ import annotations

import numpy as np

from rearimpact.constants import G
from rearimpact.model.seat import SeatSpec, seatback_up
from rearimpact.results.result import Result


def sagittal_angle(rotation: np.ndarray) -> np.ndarray:
    """Return the sagittal angle [rad] of bodies with rotation matrices ``(..., 3, 3)``."""
    z_axis = rotation[..., :, 2]
    return np.arctan2(-z_axis[..., 0], z_axis[..., 2])


def _unwrap_relative(angle: np.ndarray) -> np.ndarray:
    return np.degrees(np.unwrap(angle - angle[0]))


def standard_channels(result: Result) -> dict[str, np.ndarray]:
    """Compute the standard channels available for this occupant's links."""
    names = list(result.body_names)
    angle = {
        link: sagittal_angle(result.body_rotation[:, names.index(link)])
        for link in ("chest", "neck", "head", "pelvis")
        if link in names
    }
    out: dict[str, np.ndarray] = {}
    for link in ("chest", "neck", "pelvis"):
        if link in angle:
            out[f"{link}_rotation_deg"] = _unwrap_relative(angle[link])
    if "head" in angle and "chest" in angle:
        out["head_chest_rotation_deg"] = _unwrap_relative(angle["head"] - angle["chest"])
    _, _, com_acc = result.com_kinematics("R")
    for link in ("head", "chest", "pelvis"):
        if link in names:
            b = names.index(link)
            out[f"{link}_accel_g"] = np.linalg.norm(com_acc[:, b], axis=1) / G
            out[f"{link}_accel_x_b1_g"] = result.com_acceleration[:, b, 0] / G
            out[f"{link}_x_b1_m"] = result.com_position[:, b, 0]
            out[f"{link}_z_b1_m"] = result.com_position[:, b, 2]
    return out


def pelvis_ramp(result: Result, seat: SeatSpec) -> np.ndarray:
    """Return the travel of the pelvis mass centre up the seatback since t = 0 [m].

    Positive when the occupant "ramps" (slides up the seatback), the motion the paper's
    loose lap belt is there to limit.
    """
    position = result.com_position[:, result.body_index("pelvis")]
    return (position - position[0]) @ seatback_up(seat)
