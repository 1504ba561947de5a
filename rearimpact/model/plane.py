"""A finite plane of the seat: a rectangle the occupant's contact spheres meet.

The seat (:mod:`rearimpact.model.seat`) lays its surfaces out as :class:`Plane` records;
the plane contact (:class:`~rearimpact.forces.plane_contact.PlaneContact`) applies its law
on them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rearimpact.checks import Span, check_fields
from rearimpact.exceptions import ScenarioError


def _vector(owner: str, key: str, value: object) -> np.ndarray:
    arr = np.array(value, dtype=float)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ScenarioError(f"{owner}: {key} = {value!r}; allowed: 3 finite numbers")
    return arr


@dataclass(frozen=True, eq=False)
class Plane:
    """A finite rectangle, in the vehicle frame B1 or in the joint frame of a plane body.

    The coordinates are those of the frame the plane is fixed in: B1 for a fixed plane,
    the joint frame of its body for one attached to a body (``plane_body`` of
    :class:`~rearimpact.forces.plane_contact.PlaneContact`).

    A sphere interacts only while its centre projects inside the rectangle. At the border
    its penetration ``x`` is either cut (``taper = 0``: a centre projecting outside gets no
    force, one exactly on the border the full force, and a sphere leaving while pressed
    loses its stored energy at once) or faded to ``y = w·x``, a rounded rim: each in-plane
    coordinate ``a`` gives the factor ``smoothstep(clip((half - |a|) / taper, 0, 1))`` of
    ``w``, so force and stored energy fall smoothly (C¹) to zero over a band of width
    ``taper`` inside the border. The force is the gradient of the energy in ``y``, so in
    the band it has an in-plane part ``Fn·x·∇w`` that pushes the sphere off the rim, and a
    sphere sliding off gets back the energy the contact stored. ``normal`` and ``u_axis``
    are normalised on construction.

    Attributes:
        origin: centre of the rectangle [m].
        normal: unit normal pointing out of the surface toward the occupant.
        u_axis: first in-plane unit axis; the second is :attr:`v_axis`.
        half_u: half extent along ``u_axis`` [m] (``inf`` for unbounded).
        half_v: half extent along ``v_axis`` [m] (``inf`` for unbounded).
        taper: width of the fade band inside the border [m].
    """

    origin: np.ndarray
    normal: np.ndarray
    u_axis: np.ndarray
    half_u: float
    half_v: float
    taper: float = 0.0

    def __post_init__(self) -> None:
        owner = "plane"
        origin = _vector(owner, "origin", self.origin)
        normal = _vector(owner, "normal", self.normal)
        u = _vector(owner, "u_axis", self.u_axis)
        for key, vec in (("normal", normal), ("u_axis", u)):
            if np.linalg.norm(vec) < 1e-9:
                raise ScenarioError(f"{owner}: {key} = {vec.tolist()}; allowed: a nonzero vector")
        normal = normal / np.linalg.norm(normal)
        u = u / np.linalg.norm(u)
        if abs(float(normal @ u)) > 1e-6:
            raise ScenarioError(
                f"{owner}: u_axis = {u.tolist()}; allowed: a vector perpendicular to "
                f"normal = {normal.tolist()} (|u_axis·n| = {abs(float(normal @ u)):.3g})"
            )
        u = u - (normal @ u) * normal
        u = u / np.linalg.norm(u)
        check_fields(
            self,
            owner,
            dict.fromkeys(("half_u", "half_v"), Span(0.0, unit="m", lo_open=True, inf_ok=True)),
        )
        check_fields(self, owner, {"taper": Span(0.0, min(self.half_u, self.half_v), "m")})
        for key, arr in (("origin", origin), ("normal", normal), ("u_axis", u)):
            arr.flags.writeable = False
            object.__setattr__(self, key, arr)
        object.__setattr__(self, "half_u", float(self.half_u))
        object.__setattr__(self, "half_v", float(self.half_v))
        object.__setattr__(self, "taper", float(self.taper))

    @property
    def v_axis(self) -> np.ndarray:
        """Second in-plane unit axis, ``normal × u_axis``."""
        return np.cross(self.normal, self.u_axis)
