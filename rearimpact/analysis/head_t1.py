"""Head-to-T1 channels: what head–neck experiments measure (Stemper 2004 and the like).

T1 is the ``lower_neck`` joint centre, a point of the ``chest`` body (in the shipped
occupants 0.02 m in front of and 0.214 m above the thoracic joint, in the chest frame);
the *T1 frame* is the chest's link frame: x anterior, y left, z up along the trunk in
the zero posture. A chest held on a rig (:mod:`rearimpact.model.rig`) is not a moving
body of the result: its frame is then the constant one the result's metadata records
(``sled_links``).

- ``head_t1_extension_deg``: rotation of the head relative to T1 about T1's lateral axis,
  extension (the head's top turning rearward relative to T1) positive, zero at t = 0 (the
  settled initial posture): ``atan2(-r_xz, r_zz)`` of the relative rotation
  ``R_T1ᵀ R_head``, unwrapped, minus its initial value [deg].
- ``head_t1_retraction_mm``: horizontal (B1 x) displacement of the head mass centre
  relative to T1, rearward negative, zero at t = 0 [mm].
- ``t1_a{x,y,z}_t1_m_s2``, ``head_cg_a{x,y,z}_t1_m_s2``: inertial accelerations (gravity
  not included) of T1 and of the head mass centre, in the T1 frame's axes [m/s²].

Channels of an occupant without a head, a chest or a ``lower_neck`` joint are left out.
"""

from __future__ import annotations

import numpy as np

from rearimpact.model.roles import Roles
from rearimpact.results.result import Result

T1_JOINT = "lower_neck"
"""Joint role whose centre is T1."""
T1_BODY = "chest"
"""Link role of the body that carries T1 (its frame is the T1 frame)."""


def t1_rotation(result: Result) -> np.ndarray | None:
    """Return (n, 3, 3) B1 <- T1 frame rotations, or ``None`` if the result has no chest."""
    chest = Roles.from_metadata(result.metadata).link(T1_BODY)
    names = list(result.body_names)
    if chest in names:
        return result.body_rotation[:, names.index(chest)]
    held = result.metadata.get("sled_links", {}).get(chest)
    if held is None:
        return None
    return np.broadcast_to(np.asarray(held["rotation"], dtype=float), (len(result.time), 3, 3))


def head_t1_channels(result: Result) -> dict[str, np.ndarray]:
    """Return the channels of the module docstring that ``result`` allows."""
    roles = Roles.from_metadata(result.metadata)
    names, joints = list(result.body_names), list(result.joint_names)
    head, t1 = roles.link("head"), roles.joint(T1_JOINT)
    rotation = t1_rotation(result)
    if head not in names or t1 not in joints or rotation is None:
        return {}
    h, j = names.index(head), joints.index(t1)
    relative = np.einsum("tji,tjk->tik", rotation, result.body_rotation[:, h])
    extension = np.unwrap(np.arctan2(-relative[:, 0, 2], relative[:, 2, 2]))
    offset = result.com_position[:, h, 0] - result.joint_position[:, j, 0]
    out = {
        "head_t1_extension_deg": np.degrees(extension - extension[0]),
        "head_t1_retraction_mm": 1e3 * (offset - offset[0]),
    }
    _, _, joint_a = result.joint_kinematics("R")
    _, _, com_a = result.com_kinematics("R")
    for name, acceleration in (("t1", joint_a[:, j]), ("head_cg", com_a[:, h])):
        local = np.einsum("tji,tj->ti", rotation, acceleration)
        for i, axis in enumerate("xyz"):
            out[f"{name}_a{axis}_t1_m_s2"] = local[:, i].copy()
    return out
