"""Section forces: the wrench transmitted through a joint, in SAE J211-1 axes.

The section load at joint ``j`` is the force and moment that the parent body applies on
the subtree carried by ``j`` (for ``upper_neck``: the neck on the head; ``lower_neck``:
the upper torso on neck and head; ``lumbar``: the lower torso on the whole upper body).
It is the sum of the constraint reaction and the joint's own resistance torque, i.e. what
a load cell cut into the segment would read. Pinocchio's RNEA gives it directly: after
``pin.rnea(model, data, q, v, a, fext)`` (with ``model.gravity`` the field the motion was
computed in), ``data.f[j]`` is the wrench that the subtree of ``j`` needs beyond gravity
and the external forces, ``sum(I a + v x* I v) - gravity - fext``, which by Newton-Euler
is the wrench the parent applies on it, expressed in the joint frame at the joint centre.

Axes: the model's link frames are x forward, y left, z up (in the seated posture). SAE
J211-1 local axes are x forward, y right, z down: the rotation by 180° about x, so
``(x, y, z)_J211 = (x, -y, -z)_model`` for forces and moments alike (a proper rotation).
With the load taken on the distal part, this gives the J211 polarities: ``Fx > 0`` the
head pushed forward (head rearward relative to the torso), ``Fz > 0`` tension, ``My > 0``
flexion (the neck holding the head against chin-down rotation, as when the head's mass
centre lies in front of the occipital condyles).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pinocchio as pin

from rearimpact.engine.dynamics import storage_view
from rearimpact.exceptions import ModelError

__all__ = [
    "COMPONENTS",
    "J211_FROM_MODEL",
    "SECTIONS",
    "SectionForces",
]

SECTIONS = ("upper_neck", "lower_neck", "lumbar")
"""Joint roles whose section loads are recorded; each also names its channels."""
COMPONENTS = ("fx_N", "fy_N", "fz_N", "mx_Nm", "my_Nm", "mz_Nm")
J211_FROM_MODEL = np.diag([1.0, -1.0, -1.0])
"""Rotation from model link axes (x fwd, y left, z up) to SAE J211 axes (x fwd, y right,
z down)."""
_SIGNS = np.array([1.0, -1.0, -1.0, 1.0, -1.0, -1.0])


class SectionForces:
    """Section loads at named joints of a Pinocchio model.

    Args:
        model: the occupant model.
        joints: the sections, each naming its channels; default :data:`SECTIONS`. With
            ``required=False`` the ones the model lacks are left out.
        required: raise if a joint is missing.
        names: the model joint of each section (a joint role's joint, see
            :attr:`rearimpact.model.roles.Roles.joints`); a section not in it is the joint
            of its own name.

    Raises:
        ModelError: a required joint is not in the model, or is the root.
    """

    def __init__(
        self,
        model: pin.Model,
        joints: Sequence[str] = SECTIONS,
        required: bool = False,
        names: Mapping[str, str] | None = None,
    ) -> None:
        model_names = list(model.names)
        joint_of = {j: (names or {}).get(j, j) for j in joints}
        missing = [joint_of[j] for j in joints if joint_of[j] not in model_names]
        if required and missing:
            raise ModelError(
                f"section joints {missing} are not in the model; joints: "
                f"{', '.join(model_names[1:])}"
            )
        self.joints = tuple(j for j in joints if joint_of[j] in model_names)
        self.joint_ids = tuple(model_names.index(joint_of[j]) for j in self.joints)
        self._ids = np.array(self.joint_ids, dtype=np.intp)
        self._data: pin.Data | None = None
        self._f = np.zeros((0, 6))
        if any(
            j == 0 or model.joints[j].shortname() == "JointModelFreeFlyer" for j in self.joint_ids
        ):
            raise ModelError(
                f"section joints {list(self.joints)} include the root or universe; a section "
                "lies between two bodies"
            )

    def __len__(self) -> int:
        return len(self.joints)

    def evaluate(
        self,
        model: pin.Model,
        data: pin.Data,
        q: np.ndarray,
        v: np.ndarray,
        a: np.ndarray,
        fext: pin.StdVec_Force,
    ) -> np.ndarray:
        """Return the section wrenches of one state, J211 axes.

        ``model.gravity`` must hold the field the accelerations were computed in (for
        :class:`~rearimpact.engine.dynamics.OccupantDynamics`, the pseudo-gravity at that time,
        as left by ``evaluate``). Overwrites ``data``'s RNEA quantities.

        Args:
            model: the model.
            data: its data.
            q: configuration.
            v: generalised velocity.
            a: generalised acceleration.
            fext: joint-local external wrenches, one per joint.

        Returns:
            (k, 6): per joint, force [N] then moment about the joint centre [N·m] on the
            distal subtree, in the distal body's J211 axes.
        """
        pin.rnea(model, data, q, v, a, fext)
        return self._subtree_wrenches(data)[self._ids] * _SIGNS

    def _subtree_wrenches(self, data: pin.Data) -> np.ndarray:
        """Return an (njoints, 6) view of ``data.f``, made once per ``data``."""
        if data is not self._data:
            self._data = data
            self._f = storage_view([data.f[j].vector for j in range(len(data.f))], 6)
        return self._f

    def channels(self, wrenches: np.ndarray) -> dict[str, np.ndarray]:
        """Name the columns of stacked wrenches ``(n, k, 6)`` as channels.

        Returns:
            ``{"<joint>_<component>": (n,)}``, e.g. ``upper_neck_fx_N``.
        """
        return dict(zip(self.channel_names, wrenches.reshape(len(wrenches), -1).T, strict=True))

    @property
    def channel_names(self) -> tuple[str, ...]:
        """``<joint>_<component>`` for each joint, then each of :data:`COMPONENTS`."""
        return tuple(f"{joint}_{comp}" for joint in self.joints for comp in COMPONENTS)
