"""Seat geometry and the occupant's initial seated posture.

The vehicle frame B1 has x forward, y left, z up and its origin at the seat reference
point O: the line where the seat-pan and seatback surfaces meet, on the seat centreline.

- Seat pan: through O, tilted front-up by ``pan_angle_deg``, from 0.1 m behind O (the
  cushion runs under the seatback) to ``pan_length`` in front of it.
- Seatback: through O, reclined rearward by ``back_angle_deg`` from vertical (the paper's
  9°, 22°, 35°), pivoting about O; ``back_height`` long.
- Headrest: a plane parallel to the seatback, its face ``backset`` behind the back of
  the head in the initial posture, spanning ``headrest_length`` down from
  ``headrest_top`` (distance along the seatback from O). The backset is measured
  horizontally, as FMVSS 202a and the RCAR/IIHS procedures define it: the head moved
  straight rearward by ``backset`` just touches the headrest face, so the gap along the
  seatback normal is ``backset·cos(back_angle)``. A negative backset puts the face in
  front of the head: settling pushes the head forward. It is allowed down to -0.03 m,
  what the occupant comes to rest from (docs/reliability.md; the run reports whether it
  did, :mod:`rearimpact.engine.rest_check`).
- Floor: horizontal, at ``floor_height`` (z in B1), or at the lowest foot sphere of the
  initial posture when not given.
- Edges: the pan, seatback and headrest fade their contact over ``edge_taper`` inside
  each border (:class:`~rearimpact.model.plane.Plane`), a cushion's rounded rim:
  a sphere that slides off an edge loses its force and stored energy continuously, and
  the fade's gradient pushes it off the rim, so the contact stays conservative.

Initial posture: the URDF zero pose (upright trunk, thighs horizontal) is rotated so the
trunk lies parallel to the seatback (pelvis pitched back by the seatback angle), the hips
flexed so the thighs follow the seat pan, the knees so the shanks stay vertical, the
upper arms along the trunk and the elbows opened so the forearms lie parallel to the
thighs (Hybrid III seating practice; the hands would rest on the thighs), and the neck
flexed by ``head_level`` times the recline (shared equally by the lower and upper neck):
1 levels the head, 0 leaves it in line with the torso. User ``posture`` entries are then
applied on top. The pelvis is then translated so its seat-pan spheres and its back
spheres just touch the pan and the seatback. Last, each upper arm is swung back at the
shoulder toward hanging vertically until its elbow sphere touches the seatback
(:func:`rest_arms`): that is where relaxed upper arms come to rest, whereas hanging
vertically they would pass through a reclined seatback. A settling phase (see
:mod:`rearimpact.engine.simulation`) brings the occupant to rest.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from rearimpact.checks import (
    NAME_RULE,
    FieldError,
    Span,
    check_fields,
    check_number,
    is_name,
    is_number,
)
from rearimpact.exceptions import ScenarioError
from rearimpact.model.occupant import Occupant
from rearimpact.model.plane import Plane

PAN_BEHIND = 0.10  # [m] pan extent behind the seat reference point


@dataclass(frozen=True)
class SeatSpec:
    """Seat parameters (all lengths [m], angles [deg]); see the module docstring."""

    back_angle_deg: float = 22.0
    pan_angle_deg: float = 0.0
    pan_length: float = 0.50
    back_height: float = 0.75
    width: float = 0.50
    headrest: bool = True
    headrest_top: float = 0.90
    headrest_length: float = 0.25
    headrest_width: float = 0.28
    backset: float = 0.05
    edge_taper: float = 0.02
    floor_height: float | None = None

    def __post_init__(self) -> None:
        check_fields(self, "seat", SEAT_SPANS)
        if not isinstance(self.headrest, bool):
            raise FieldError("seat", "headrest", self.headrest, "true or false")
        if self.floor_height is not None:
            check_fields(self, "seat", {"floor_height": FLOOR_SPAN})


SEAT_SPANS = {
    "back_angle_deg": Span(0.0, 60.0, "deg"),
    "pan_angle_deg": Span(-10.0, 30.0, "deg"),
    "pan_length": Span(0.2, 1.0, "m"),
    "back_height": Span(0.3, 1.2, "m"),
    "width": Span(0.3, 1.0, "m"),
    "headrest_top": Span(0.4, 1.3, "m"),
    "headrest_length": Span(0.05, 0.5, "m"),
    "headrest_width": Span(0.1, 0.6, "m"),
    "backset": Span(-0.03, 0.3, "m"),
    "edge_taper": Span(0.0, 0.05, "m"),
}
"""Allowed values of the :class:`SeatSpec` numbers (the seat of a passenger car)."""
FLOOR_SPAN = Span(-1.0, 0.0, "m")
"""Allowed ``floor_height`` when given (z of the floor in B1) [m]."""
HEAD_LEVEL = Span(0.0, 1.0)
ROTATION = Span(-180.0, 180.0, "deg")


def rot_y(angle: float) -> np.ndarray:
    """Return the rotation by ``angle`` [rad] about +y (positive turns +z toward +x)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def seatback_normal(seat: SeatSpec) -> np.ndarray:
    """Unit normal of the seatback surface, pointing forward (toward the occupant)."""
    b = np.radians(seat.back_angle_deg)
    return np.array([np.cos(b), 0.0, np.sin(b)])


def seatback_up(seat: SeatSpec) -> np.ndarray:
    """Unit vector up along the seatback surface."""
    b = np.radians(seat.back_angle_deg)
    return np.array([-np.sin(b), 0.0, np.cos(b)])


def pan_plane(seat: SeatSpec) -> Plane:
    """The seat pan rectangle."""
    a = np.radians(seat.pan_angle_deg)
    u = np.array([np.cos(a), 0.0, np.sin(a)])
    normal = np.array([-np.sin(a), 0.0, np.cos(a)])
    centre = u * (seat.pan_length - PAN_BEHIND) / 2
    return Plane(
        centre, normal, u, (seat.pan_length + PAN_BEHIND) / 2, seat.width / 2, seat.edge_taper
    )


def back_plane(seat: SeatSpec) -> Plane:
    """The seatback rectangle."""
    up = seatback_up(seat)
    return Plane(
        up * seat.back_height / 2,
        seatback_normal(seat),
        up,
        seat.back_height / 2,
        seat.width / 2,
        seat.edge_taper,
    )


def headrest_plane(seat: SeatSpec, head_back: float) -> Plane:
    """The headrest rectangle, its face ``backset`` (horizontally) behind ``head_back``.

    Args:
        seat: seat parameters.
        head_back: distance of the back of the head in front of the seatback plane [m].
    """
    up = seatback_up(seat)
    offset = head_back - seat.backset * np.cos(np.radians(seat.back_angle_deg))
    centre = up * (seat.headrest_top - seat.headrest_length / 2) + seatback_normal(seat) * offset
    return Plane(
        centre,
        seatback_normal(seat),
        up,
        seat.headrest_length / 2,
        seat.headrest_width / 2,
        seat.edge_taper,
    )


def floor_plane(height: float) -> Plane:
    """A horizontal floor at z = ``height`` [m], 2 m square around x = 0.5 m."""
    return Plane(
        np.array([0.5, 0.0, height]), np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0]), 1.0, 1.0
    )


@dataclass(frozen=True)
class Posture:
    """Initial joint rotations added to the automatic seat alignment.

    Attributes:
        head_level: fraction of the seatback recline the neck flexion takes out of the
            head's pitch, in [0, 1]: 1 levels the head (Hybrid III seating practice),
            0 keeps it in line with the torso [-].
        rotations: per joint, a rotation vector [deg] (spherical) or an angle [deg]
            (revolute), about the joint frame axes (y = flexion).
    """

    head_level: float = 1.0
    rotations: dict[str, tuple[float, ...]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        level = self.head_level
        if isinstance(level, bool):
            level = float(level)
        elif level not in HEAD_LEVEL:
            raise FieldError("posture", "head_level", level, f"true, false or {HEAD_LEVEL}")
        object.__setattr__(self, "head_level", float(level))
        if not isinstance(self.rotations, dict):
            raise FieldError("posture", "rotations", self.rotations, "a table of joint rotations")
        object.__setattr__(
            self,
            "rotations",
            {joint: _rotation(joint, value) for joint, value in self.rotations.items()},
        )


def _rotation(joint: Any, value: Any) -> tuple[float, ...]:
    """Return a posture entry as a tuple: an angle in :data:`ROTATION` or 3 numbers [deg]."""
    if not is_name(joint):
        raise FieldError("posture", str(joint), value, f"keys that are joint names ({NAME_RULE})")
    if is_number(value) or (isinstance(value, tuple) and len(value) == 1):
        angle = value[0] if isinstance(value, tuple) else value
        return (check_number("posture", joint, angle, ROTATION),)
    if isinstance(value, tuple | list) and len(value) == 3 and all(map(is_number, value)):
        return tuple(float(x) for x in value)
    raise FieldError("posture", joint, value, f"{ROTATION}, or a list of 3 numbers")


def set_rotation(model: pin.Model, q: np.ndarray, joint: str, rotvec: np.ndarray) -> None:
    """Turn ``joint`` in ``q`` (in place) further by the rotation vector ``rotvec`` [rad].

    A revolute joint takes the component of ``rotvec`` along its axis.
    """
    j = model.getJointId(joint)
    i = model.idx_qs[j]
    if model.nqs[j] == 4:
        current = pin.Quaternion(q[i + 3], q[i], q[i + 1], q[i + 2]).matrix()
        q[i : i + 4] = pin.Quaternion(current @ pin.exp3(rotvec)).coeffs()
    else:
        q[i] += float(model.joints[j].extract().axis @ rotvec)


def posed_configuration(
    occupant: Occupant, seat: SeatSpec, posture: Posture, source: Path | None = None
) -> np.ndarray:
    """Return the initial configuration before the pelvis is placed against the seat.

    Args:
        occupant: the occupant to pose.
        seat: the seat it sits in.
        posture: head level and the joint rotations added.
        source: the scenario file ``posture`` comes from, named in errors.

    Raises:
        ScenarioError: a ``posture`` joint the occupant does not have, or a rotation of
            the wrong length for its joint.
    """
    model = occupant.model
    q = pin.neutral(model)
    back = np.radians(seat.back_angle_deg)
    pan = np.radians(seat.pan_angle_deg)
    q[3:7] = pin.Quaternion(rot_y(-back)).coeffs()
    names = set(model.names)
    flex = {
        "hip_left": back - pan,
        "hip_right": back - pan,
        "knee_left": pan,
        "knee_right": pan,
        "elbow_left": back - pan,
        "elbow_right": back - pan,
    }
    if posture.head_level:
        neck = posture.head_level * back / 2
        flex.update({"lower_neck": neck, "upper_neck": neck})
    for role, angle in flex.items():
        joint = occupant.roles.joint(role)
        if joint in names:
            set_rotation(model, q, joint, np.array([0.0, angle, 0.0]))
    return apply_posture_rotations(occupant, q, posture, source)


def apply_posture_rotations(
    occupant: Occupant, q: np.ndarray, posture: Posture, source: Path | None = None
) -> np.ndarray:
    """Return ``q`` with the ``posture`` joint rotations applied on top.

    Raises:
        ScenarioError: a ``posture`` joint the occupant does not have, or a rotation of
            the wrong length for its joint.
    """
    where = "" if source is None else f"{source}: "
    model = occupant.model
    q = q.copy()
    names = set(model.names)
    for key, values in posture.rotations.items():
        joint = occupant.roles.joint(key)
        if joint not in names or joint == "root":
            raise ScenarioError(
                f"{where}posture.{key}: the occupant {occupant.path} has no such joint; "
                f"its joints are {', '.join(list(model.names)[2:])}"
            )
        expected = 3 if model.nvs[model.getJointId(joint)] == 3 else 1
        if len(values) != expected:
            raise ScenarioError(
                f"{where}posture.{key} = {list(values)}; joint '{joint}' needs "
                f"{'a rotation vector of 3 numbers' if expected == 3 else 'one angle'} [deg]"
            )
        rotvec = np.radians(values) if expected == 3 else np.array([0.0, np.radians(values[0]), 0])
        set_rotation(model, q, joint, rotvec)
    return q


def sphere_centres(occupant: Occupant, q: np.ndarray, links: tuple[str, ...]):
    """Return B1 centres [m] and radii [m] of the spheres on ``links`` at ``q``."""
    data = occupant.data
    pin.forwardKinematics(occupant.model, data, q)
    spheres = occupant.spheres_on(links)
    centres = np.array([data.oMi[s.joint_id].act(s.center) for s in spheres]).reshape(-1, 3)
    return centres, np.array([s.radius for s in spheres])


def _gap(plane: Plane, centres: np.ndarray, radii: np.ndarray) -> float:
    return float(np.min((centres - plane.origin) @ plane.normal - radii))


def place_in_seat(
    occupant: Occupant,
    q: np.ndarray,
    seat: SeatSpec,
    pan_links: tuple[str, ...],
    back_links: tuple[str, ...],
) -> np.ndarray:
    """Translate the pelvis so the pan and back spheres just touch the pan and seatback.

    Both gaps are linear in the pelvis translation, so alternately closing one then the
    other converges geometrically (the two planes are not parallel).
    """
    q = q.copy()
    pan, back = pan_plane(seat), back_plane(seat)
    pan_c, pan_r = sphere_centres(occupant, q, pan_links)
    back_c, back_r = sphere_centres(occupant, q, back_links)
    shift = np.zeros(3)
    for _ in range(60):
        shift -= pan.normal * _gap(pan, pan_c + shift, pan_r)
        shift -= back.normal * _gap(back, back_c + shift, back_r)
    q[:3] += shift
    return q


ARMS = {
    "shoulder_left": ("upper_arm_left", "elbow_left"),
    "shoulder_right": ("upper_arm_right", "elbow_right"),
}
"""Shoulder joint role: the upper-arm link role whose spheres :func:`rest_arms` lays on
the seatback, and the elbow joint role that keeps the forearm's direction meanwhile."""


def arm_links(occupant: Occupant) -> frozenset[str]:
    """Return the occupant's upper-arm links (the links :func:`rest_arms` moves)."""
    return frozenset(occupant.roles.link(link) for link, _ in ARMS.values())


def bisect_root(f: Callable[[float], float], low: float, high: float, xtol: float) -> float:
    """Return a root of ``f`` in ``[low, high]`` within ``xtol``, by bisection.

    ``f(low)`` and ``f(high)`` must have opposite signs (or one be zero). Used instead of
    ``scipy.optimize.brentq`` because importing scipy.optimize costs 0.2-0.5 s of every
    run's start-up, and posing needs only a few tens of evaluations.
    """
    f_low = f(low)
    while high - low > xtol:
        mid = 0.5 * (low + high)
        f_mid = f(mid)
        if (f_mid > 0.0) == (f_low > 0.0):
            low, f_low = mid, f_mid
        else:
            high = mid
    return 0.5 * (low + high)


def rest_arms(occupant: Occupant, q: np.ndarray, seat: SeatSpec, posture: Posture) -> np.ndarray:
    """Swing each upper arm back (shoulder extension) toward vertical onto the seatback.

    The extension ``φ`` runs from 0 (along the trunk) to the recline (vertical); it
    is the root of the arm's sphere gap to the seatback plane, or the recline when the
    vertical arm still clears it. The elbow flexes by ``φ`` so the forearm keeps its
    direction. Shoulders set in ``posture.rotations``, and arms without spheres, are
    left as they are.
    """
    q = q.copy()
    back = back_plane(seat)
    recline = np.radians(seat.back_angle_deg)
    names = set(occupant.model.names)
    posed = {occupant.roles.joint(key) for key in posture.rotations}
    for shoulder, (upper_arm, elbow_role) in ARMS.items():
        joint, link = occupant.roles.joint(shoulder), occupant.roles.link(upper_arm)
        elbow = occupant.roles.joint(elbow_role)
        if joint in posed or link not in occupant.link_joint or not occupant.spheres_on((link,)):
            continue

        def gap(phi: float, joint: str = joint, link: str = link) -> float:
            trial = q.copy()
            set_rotation(occupant.model, trial, joint, np.array([0.0, phi, 0.0]))
            return _gap(back, *sphere_centres(occupant, trial, (link,)))

        if gap(0.0) <= 0.0:
            continue
        phi = recline if gap(recline) > 0.0 else bisect_root(gap, 0.0, recline, 1e-10)
        set_rotation(occupant.model, q, joint, np.array([0.0, phi, 0.0]))
        if elbow in names and elbow not in posed:
            set_rotation(occupant.model, q, elbow, np.array([0.0, -phi, 0.0]))
    return q
