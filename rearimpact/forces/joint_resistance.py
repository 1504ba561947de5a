"""Joint resistance: nonlinear springs, dampers and range-of-motion stops at every joint.

Each joint axis resists

* its deviation ``θ`` from the *neutral* posture (the initial seated posture, which the
  muscles hold) with an elastic moment ``−(k1·θ + k3·θ³)``;
* its excess ``δ`` beyond a stop angle, measured from the *anatomical reference* posture
  (the URDF zero pose; the range of motion is a property of the anatomy, not of the
  seat), with a stop moment ``∓k_stop·δ²``, scaled by ``1 − e_stop`` while the excess
  decreases (energy dissipated in the stop); and
* its angular velocity ``ω`` with a viscous moment ``−c·ω``.

A revolute joint has one axis with ``θ = q − q0`` (``q − q_ref`` for the stops). A
spherical joint has three: the rotation vector ``θ = log(R0ᵀR)`` of the child relative
to its neutral orientation (``log(R_refᵀR)`` for the stops), in the child joint frame
(x lateral bending, y flexion, z axial rotation). Its elastic and stop moments derive
from the potential ``V = Σ_axes ½k1θ² + ¼k3θ⁴ + ⅓k_stop·δ³``: the generalised force
conjugate to the local angular velocity ``ω = J_r(θ)·θ̇`` is ``τ = −J_r(θ)^(−T)·∇_θV``
for each of the two rotation vectors, so that the joints do exactly the work ``−dV``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np
import pinocchio as pin

from rearimpact.checks import Span, check_fields
from rearimpact.exceptions import ModelError, ScenarioError
from rearimpact.forces.base import BodyKinematics, Contribution, ForceElement, kernel
from rearimpact.toml_reader import Table, read_toml

STOP_RATE_BAND = 0.5  # [rad/s]
"""Excess rate over which a stop's gain blends from loading to unloading [rad/s].

Narrow in angle: a joint reversing in its stop at excess ``δ`` and frequency ``ω`` spends
``STOP_RATE_BAND²/(2ω²δ)`` of rotation in the band, 0.04 mrad for ``δ`` = 0.1 rad and
``ω`` = 25 rad/s, against neck rotation rates of 10-50 rad/s in a rear impact. The
earlier 0.01 rad/s was far below the rate change of one integration step, a switch that
fixed-step integration resolved differently at every step size."""
DEFAULT_JOINTS_FILE = Path(__file__).resolve().parents[1] / "data" / "joints.toml"
JOINT_AXES: dict[str, int] = {
    "lumbar": 3,
    "thoracic": 3,
    "lower_neck": 3,
    "upper_neck": 3,
    "shoulder_left": 3,
    "shoulder_right": 3,
    "hip_left": 3,
    "hip_right": 3,
    "elbow_left": 1,
    "elbow_right": 1,
    "knee_left": 1,
    "knee_right": 1,
    "ankle_left": 1,
    "ankle_right": 1,
}
SPHERICAL_AXIS_NAMES = ("lateral", "flexion", "axial")
_SPHERICAL = "JointModelSpherical"
_REVOLUTE = {"JointModelRevoluteUnaligned", "JointModelRX", "JointModelRY", "JointModelRZ"}
_FREE_FLYER = "JointModelFreeFlyer"
_TINY = 1e-200
_EMPTY_SLOTS = np.zeros(0, dtype=int)
_EMPTY_VECTORS = np.zeros((0, 3))
_EMPTY_SLOTS.flags.writeable = False
_EMPTY_VECTORS.flags.writeable = False


@dataclass(frozen=True)
class AxisLaw:
    """Resistance law of one joint axis.

    Attributes:
        k1: linear stiffness [N·m/rad].
        k3: cubic stiffness [N·m/rad³].
        c: viscous damping [N·m·s/rad].
        lower: stop angle below neutral, < 0 [rad].
        upper: stop angle above neutral, > 0 [rad].
        k_stop: stop stiffness; the stop moment is ``k_stop·δ²`` for an excess ``δ``
            [N·m/rad²].
        e_stop: stop energy dissipation, 0 <= e_stop < 1: while the excess decreases the
            stop moment is multiplied by ``1 − e_stop``. The factor blends linearly from 1
            to ``1 − e_stop`` as the excess rate goes from ``+STOP_RATE_BAND`` to
            ``−STOP_RATE_BAND``, which keeps the moment continuous (no chattering when
            the excess rate changes sign); at rest in a stop it is ``1 − e_stop/2``.
    """

    k1: float
    k3: float
    c: float
    lower: float
    upper: float
    k_stop: float
    e_stop: float = 0.0

    def __post_init__(self) -> None:
        check_fields(self, "axis law", AXIS_SPANS)


AXIS_SPANS = {
    "k1": Span(0.0, unit="N·m/rad"),
    "k3": Span(0.0, unit="N·m/rad³"),
    "c": Span(0.0, unit="N·m·s/rad"),
    "lower": Span(hi=0.0, unit="rad", hi_open=True),
    "upper": Span(0.0, unit="rad", lo_open=True),
    "k_stop": Span(0.0, unit="N·m/rad²"),
    "e_stop": Span(0.0, 1.0, hi_open=True),
}
"""Allowed values of each :class:`AxisLaw` field."""


JointLaw = AxisLaw | tuple[AxisLaw, AxisLaw, AxisLaw]


def _conjugate_left_matrix(quat: np.ndarray) -> np.ndarray:
    """Return the 4×4 matrix ``L`` with ``L @ q = conj(quat) ⊗ q`` (x, y, z, w order)."""
    pv = -quat[:3]
    pw = quat[3]
    skew = np.array([[0.0, -pv[2], pv[1]], [pv[2], 0.0, -pv[0]], [-pv[1], pv[0], 0.0]])
    mat = np.empty((4, 4))
    mat[:3, :3] = pw * np.eye(3) + skew
    mat[:3, 3] = pv
    mat[3, :3] = -pv
    mat[3, 3] = pw
    return mat


@kernel
def _half_cross(theta: np.ndarray, x: np.ndarray, n_spherical: int) -> np.ndarray:
    """Return ``S·x`` for the block-diagonal ``S = [θ/2]×`` (zero rows for revolute axes)."""
    out = np.zeros_like(x)
    for i in range(n_spherical):
        o = 3 * i
        out[o] = (theta[o + 2] * -0.5) * x[o + 1] + (theta[o + 1] * 0.5) * x[o + 2]
        out[o + 1] = (theta[o + 2] * 0.5) * x[o] + (theta[o] * -0.5) * x[o + 2]
        out[o + 2] = (theta[o + 1] * -0.5) * x[o] + (theta[o] * 0.5) * x[o + 1]
    return out


@kernel
def _rotation_vectors(
    q: np.ndarray, quat_rows: np.ndarray, q_index: np.ndarray, q_offset: np.ndarray, n_axes: int
) -> tuple[np.ndarray, np.ndarray]:
    """Return each axis's angle ``θ`` [rad] from a reference posture and its ``J_r^(−1)`` ``c``.

    Args:
        q: configuration.
        quat_rows: (n_spherical, 4, 4) ``[2·L[:3]; L[3]]`` with ``L`` the
            :func:`_conjugate_left_matrix` of each reference quaternion: maps the joint's
            quaternion to ``(2u, w)``, summed pairwise so that ``u`` is exactly 0 at the
            reference posture.
        q_index: index in ``q`` of each joint, spherical then revolute.
        q_offset: (n_revolute,) reference angle of each revolute joint [rad].
        n_axes: number of axes.

    Returns:
        ``(theta, coef)``, each (n_axes,); ``coef`` is the ``c`` of ``J_r^(−1)`` per
        spherical axis (0 for revolute axes).
    """
    n_spherical = len(quat_rows)
    theta = np.empty(n_axes)
    coef = np.zeros(n_axes)
    rel = np.empty(4)
    for i in range(n_spherical):
        m, j = quat_rows[i], q_index[i]
        for r in range(4):
            rel[r] = (m[r, 0] * q[j] + m[r, 1] * q[j + 1]) + (
                m[r, 2] * q[j + 2] + m[r, 3] * q[j + 3]
            )
        s = np.sqrt(
            0.25 * (rel[0] * rel[0]) + 0.25 * (rel[1] * rel[1]) + 0.25 * (rel[2] * rel[2]) + _TINY
        )
        half = np.arctan(s / rel[3])
        ratio = half / s
        for r in range(3):
            theta[3 * i + r] = rel[r] * ratio
            coef[3 * i + r] = (1.0 - rel[3] * ratio) / (half * half)
    for i in range(len(q_offset)):
        theta[3 * n_spherical + i] = q[q_index[n_spherical + i]] - q_offset[i]
    return theta, coef


@kernel
def _jr_inverse(theta: np.ndarray, coef: np.ndarray, x: np.ndarray, sign: float,
                n_spherical: int) -> np.ndarray:
    """Return ``(I + sign·S + c·S²)·x``: ``J_r^(−1)·x`` for sign +1, ``J_r^(−T)·x`` for −1."""
    s_x = _half_cross(theta, x, n_spherical)
    ss_x = _half_cross(theta, s_x, n_spherical)
    return x + sign * s_x + coef * ss_x


@kernel
def _joint_kernel(
    q: np.ndarray,
    v: np.ndarray,
    quat_rows: np.ndarray,
    stop_quat_rows: np.ndarray,
    q_index: np.ndarray,
    q_offset: np.ndarray,
    stop_q_offset: np.ndarray,
    v_index: np.ndarray,
    laws: np.ndarray,
    axes: np.ndarray,
    tau: np.ndarray,
) -> float:
    """Evaluate the joint resistance (see :class:`JointResistance`).

    Args:
        q: configuration.
        v: generalised velocity.
        quat_rows: the neutral posture's spherical rows, as :func:`_rotation_vectors` takes.
        stop_quat_rows: the same for the anatomical reference posture of the stops.
        q_offset: (n_revolute,) neutral angle of each revolute joint [rad].
        stop_q_offset: (n_revolute,) anatomical reference angle of each revolute joint [rad].
        q_index: index in ``q`` of each joint, spherical then revolute.
        v_index: (n_axes,) index in ``v`` of each axis.
        laws: (9, n_axes) rows ``k1, k3, c, lower, upper, k_stop`` and the stop gains at
            rest, unloading and per excess rate, in SI units.
        axes: (3, n_axes) output: the angle ``θ`` from the neutral posture [rad], the
            angle from the anatomical reference [rad] and the resisting generalised force
            [N·m] per axis; overwritten.
        tau: (nv,) generalised forces; the joint moments [N·m] are added.

    Returns:
        The power of the joint moments [W].
    """
    k1, k3, c, lower, upper, k_stop, ks_rest, ks_unload, ks_per_rate = laws
    n_spherical = len(quat_rows)
    n_axes = len(v_index)
    theta, coef = _rotation_vectors(q, quat_rows, q_index, q_offset, n_axes)
    anatomical, stop_coef = _rotation_vectors(q, stop_quat_rows, q_index, stop_q_offset, n_axes)
    omega = v[v_index]
    stop_rate = _jr_inverse(anatomical, stop_coef, omega, 1.0, n_spherical)
    elastic = theta * (k1 + k3 * (theta * theta))
    stop = np.empty(n_axes)
    for a in range(n_axes):
        excess = anatomical[a] - min(max(anatomical[a], lower[a]), upper[a])
        gain = min(
            max(ks_rest[a] + math.copysign(ks_per_rate[a], excess) * stop_rate[a],
                ks_unload[a]),
            k_stop[a],
        )
        stop[a] = gain * excess * abs(excess)
    axes[0] = theta
    axes[1] = anatomical
    axes[2] = (_jr_inverse(theta, coef, elastic, -1.0, n_spherical)
               + _jr_inverse(anatomical, stop_coef, stop, -1.0, n_spherical) + c * omega)
    power = 0.0
    for a in range(n_axes):
        tau[v_index[a]] -= axes[2, a]
        power -= axes[2, a] * omega[a]
    return power


class JointResistance(ForceElement):
    """Springs, dampers and stops at every spherical and revolute joint of the occupant.

    Axes are laid out spherical joints first (x, y, z each), then revolute joints. The
    rotation vector of a spherical joint comes from the relative quaternion
    ``(u, w) = conj(q0) ⊗ q`` as ``θ = 2·u·atan(|u|/w)/|u|``, which is insensitive to the
    quaternion's norm, picks the shorter rotation (|θ| <= π) and is singularity-free for
    |θ| < π; the stops keep the joints well inside that.

    ``J_r^(−1)(θ) = I + S + c·S²`` with ``S = [θ/2]×`` and
    ``c = (1 − (h/2)·cot(h/2))/(h/2)²`` at ``h = |θ|``. ``c`` is evaluated in closed form
    as ``(1 − w·atan(s/w)/s)/atan(s/w)²`` (``s = |u|``) instead of a small-angle series:
    its rounding error grows like ``ε/|θ|²`` but multiplies ``S² ~ |θ|²``, so the error
    in ``J_r^(−1)`` stays at machine precision for every angle down to zero (a tiny
    constant added to ``s²`` only keeps ``θ = 0`` free of 0/0).

    Args:
        name: element name.
        model: occupant model; joints must be free flyer, spherical or revolute.
        laws: law of every non-free-flyer joint by Pinocchio joint name: one
            :class:`AxisLaw` for a revolute joint, three (x, y, z) for a spherical one.
        q_neutral: (nq,) neutral configuration of the springs (the initial seated posture).
        q_reference: (nq,) anatomical reference configuration the stop angles are measured
            from (the occupant's URDF zero pose, ``pin.neutral(model)``); default
            ``q_neutral``.

    Attributes:
        joint_names: names of the resisted joints, spherical first, in axis order.

    Raises:
        ModelError: the model has a joint type other than free flyer, spherical, revolute.
        ScenarioError: a law is missing, names no model joint, has the wrong number of
            axes, or ``q_neutral`` or ``q_reference`` has the wrong shape.
    """

    def __init__(
        self,
        name: str,
        model: pin.Model,
        laws: dict[str, JointLaw],
        q_neutral: np.ndarray,
        q_reference: np.ndarray | None = None,
    ) -> None:
        self.name = name
        q_neutral = np.asarray(q_neutral, dtype=float)
        q_reference = q_neutral if q_reference is None else np.asarray(q_reference, dtype=float)
        for label, config in (("q_neutral", q_neutral), ("q_reference", q_reference)):
            if config.shape != (model.nq,) or not np.all(np.isfinite(config)):
                raise ScenarioError(
                    f"{name}: {label} must be a finite vector of length nq = {model.nq}, "
                    f"got shape {config.shape}"
                )
        spherical, revolute = [], []
        for j in range(1, model.njoints):
            kind = model.joints[j].shortname()
            if kind == _SPHERICAL:
                spherical.append(j)
            elif kind in _REVOLUTE:
                revolute.append(j)
            elif kind != _FREE_FLYER:
                raise ModelError(
                    f"{name}: joint {model.names[j]!r} is a {kind}; joint resistance "
                    f"supports {_SPHERICAL}, {', '.join(sorted(_REVOLUTE))} and {_FREE_FLYER}"
                )
        names = [model.names[j] for j in spherical + revolute]
        missing = [n for n in names if n not in laws]
        unknown = sorted(set(laws) - set(names))
        if missing:
            raise ScenarioError(f"{name}: no joint law for model joint(s) {missing}")
        if unknown:
            raise ScenarioError(
                f"{name}: joint law(s) for {unknown}, which the model does not have; "
                f"model joints: {names}"
            )
        axis_laws: list[AxisLaw] = []
        for j in spherical:
            law = laws[model.names[j]]
            if not (isinstance(law, tuple) and len(law) == 3):
                raise ScenarioError(
                    f"{name}: spherical joint {model.names[j]!r} needs a tuple of three "
                    f"AxisLaw (x, y, z), got {law!r}"
                )
            for axis, axis_law in zip("xyz", law, strict=True):
                if max(-axis_law.lower, axis_law.upper) >= math.pi:
                    raise ScenarioError(
                        f"{name}: {model.names[j]}.{axis} stops ({axis_law.lower}, "
                        f"{axis_law.upper}) must lie inside (-pi, pi) [rad]"
                    )
            axis_laws.extend(law)
        for j in revolute:
            law = laws[model.names[j]]
            if not isinstance(law, AxisLaw):
                raise ScenarioError(
                    f"{name}: revolute joint {model.names[j]!r} needs one AxisLaw, got {law!r}"
                )
            axis_laws.append(law)

        self.joint_names = tuple(names)
        n_sph_axes = 3 * len(spherical)
        n_axes = n_sph_axes + len(revolute)

        def column(attr: str) -> np.ndarray:
            return np.array([getattr(law, attr) for law in axis_laws])

        self._k1, self._k3, self._c = column("k1"), column("k3"), column("c")
        self._lower, self._upper, self._k_stop = column("lower"), column("upper"), column("k_stop")
        e = column("e_stop")

        ks_rest = self._k_stop * (1.0 - 0.5 * e)
        ks_unload = self._k_stop * (1.0 - e)
        ks_per_rate = self._k_stop * e / (2.0 * STOP_RATE_BAND)
        self._laws = np.array(
            [self._k1, self._k3, self._c, self._lower, self._upper, self._k_stop]
            + [ks_rest, ks_unload, ks_per_rate]
        )
        self._q_index = np.array([model.joints[j].idx_q for j in spherical + revolute], dtype=int)
        self._q_offset = q_neutral[self._q_index[len(spherical) :]]
        self._stop_q_offset = q_reference[self._q_index[len(spherical) :]]
        self._quat_rows = self._reference_rows(model, spherical, q_neutral, "q_neutral")
        self._stop_quat_rows = self._reference_rows(model, spherical, q_reference, "q_reference")
        v_index = np.zeros(n_axes, dtype=int)
        for i, j in enumerate(spherical):
            v_index[3 * i : 3 * i + 3] = model.joints[j].idx_v + np.arange(3)
        for i, j in enumerate(revolute):
            v_index[n_sph_axes + i] = model.joints[j].idx_v
        self._v_index = v_index

        self._axis_names = [f"{n}.{axis}" for n in names[: len(spherical)] for axis in "xyz"]
        self._axis_names += names[len(spherical) :]
        self._flexion_axes = np.r_[3 * np.arange(len(spherical)) + 1, np.arange(n_sph_axes, n_axes)]
        angles = [
            f"{n}_{axis}_deg" for n in names[: len(spherical)] for axis in SPHERICAL_AXIS_NAMES
        ] + [f"{n}_flexion_deg" for n in names[len(spherical) :]]
        self._channel_names = tuple(angles) + tuple(
            f"{n}_flexion_moment_Nm" for n in names)
        self.axes = np.zeros((3, n_axes))

    def _reference_rows(
        self, model: pin.Model, spherical: list[int], config: np.ndarray, label: str
    ) -> np.ndarray:
        """Return the :func:`_rotation_vectors` rows of the spherical joints at ``config``."""
        rows = np.zeros((len(spherical), 4, 4))
        for i, j in enumerate(spherical):
            iq = model.joints[j].idx_q
            norm = np.linalg.norm(config[iq : iq + 4])
            if norm < 1e-9:
                raise ScenarioError(
                    f"{self.name}: {label} quaternion of {model.names[j]!r} has norm {norm:g}"
                )
            left = _conjugate_left_matrix(config[iq : iq + 4] / norm)
            rows[i, :3] = 2.0 * left[:3]
            rows[i, 3] = left[3]
        return rows

    def _resistance(self, kin: BodyKinematics, tau: np.ndarray) -> float:
        """Run :func:`_joint_kernel` into :attr:`axes`, adding to ``tau``; return the power."""
        return _joint_kernel(
            kin.q, kin.v, self._quat_rows, self._stop_quat_rows, self._q_index, self._q_offset,
            self._stop_q_offset, self._v_index, self._laws, self.axes, tau,
        )

    def _stop_excess(self, anatomical: np.ndarray) -> np.ndarray:
        """Return each axis's signed angle beyond its stops (0 inside them) [rad]."""
        return anatomical - np.clip(anatomical, self._lower, self._upper)

    def stop_violations(self, q: np.ndarray, tolerance: float = 1e-3) -> list[str]:
        """Describe every axis that ``q`` puts beyond its stops by more than ``tolerance`` [rad].

        Returns:
            One line per violating axis, e.g. ``"lower_neck.y at 25.0° (stops -22.5°..
            22.5° from the URDF zero pose)"``; empty when every axis is within its range.
        """
        anatomical = _rotation_vectors(np.asarray(q, dtype=float), self._stop_quat_rows,
                                       self._q_index, self._stop_q_offset, len(self._v_index))[0]
        bad = np.flatnonzero(np.abs(self._stop_excess(anatomical)) > tolerance)
        return [
            f"{self._axis_names[a]} at {np.degrees(anatomical[a]):.1f}° (stops "
            f"{np.degrees(self._lower[a]):.1f}°..{np.degrees(self._upper[a]):.1f}° from the "
            "URDF zero pose)"
            for a in bad
        ]

    @property
    def channel_names(self) -> tuple[str, ...]:
        """Joint angles [deg], then flexion-axis moments [N·m] (see :meth:`channels`)."""
        return self._channel_names

    def apply(self, kin, memory, wrench, tau) -> float:
        """Add the joint moments to ``tau``; return their power [W]."""
        return self._resistance(kin, tau)

    def record(self, kin, memory, out) -> float:
        """Write the channels from the last :meth:`apply`; return the stored energy [J]."""
        theta, anatomical, resistance = self.axes
        n = len(theta)
        out[:n] = np.degrees(theta)
        out[n:] = -resistance[self._flexion_axes]
        t2 = theta * theta
        excess = np.abs(self._stop_excess(anatomical))
        return float(
            t2.dot(0.5 * self._k1 + 0.25 * self._k3 * t2)
            + (excess * excess * excess).dot(self._k_stop) / 3.0
        )

    def evaluate(self, kin: BodyKinematics, memory: np.ndarray) -> Contribution:
        """Return the joint moments as generalised forces ``tau`` (nv,) [N·m]."""
        tau = np.zeros(len(kin.v))
        self._resistance(kin, tau)
        return Contribution(
            tau=tau,
            slots=_EMPTY_SLOTS,
            forces=_EMPTY_VECTORS,
            points=_EMPTY_VECTORS,
            point_velocities=_EMPTY_VECTORS,
        )

    def stored_energy(self, kin: BodyKinematics, memory: np.ndarray) -> float:
        """Return ``V`` [J]: elastic plus stop potential on the loading curve."""
        return self._evaluated_record(kin, memory)[1]

    def channels(self, kin: BodyKinematics, memory: np.ndarray) -> dict[str, float]:
        """Return joint angles [deg] and flexion-axis moments [N·m], named by joint.

        Spherical joints give ``<joint>_lateral_deg``, ``<joint>_flexion_deg`` and
        ``<joint>_axial_deg`` (rotation-vector components about x, y, z of the child
        frame), revolute joints ``<joint>_flexion_deg``; every joint gives
        ``<joint>_flexion_moment_Nm``, the moment the joint applies to the child about
        its y axis (elastic, stop and damping).
        """
        out = self._evaluated_record(kin, memory)[0]
        return dict(zip(self._channel_names, out.tolist(), strict=True))

    def _evaluated_record(self, kin: BodyKinematics, memory: np.ndarray) -> tuple[np.ndarray, float]:
        """Evaluate at ``kin`` and return the channel row and the stored energy [J]."""
        self._resistance(kin, np.zeros(len(kin.v)))
        out = np.empty(len(self._channel_names))
        return out, self.record(kin, memory, out)


def _axis_law(table: Table) -> AxisLaw:
    """Build one :class:`AxisLaw` from its TOML table; errors name the file and the key."""
    values = {f.name: table.raw(f.name) for f in fields(AxisLaw)}
    table.done()
    with table.fields():
        return AxisLaw(**values)


def load_joint_laws(path: str | Path | None = None) -> dict[str, JointLaw]:
    """Read joint laws from a TOML file (default: the shipped ``data/joints.toml``).

    Each joint named in :data:`JOINT_AXES` is a table; a spherical joint has sub-tables
    ``x``, ``y``, ``z`` and a revolute joint holds the axis-law keys itself (``k1``,
    ``k3``, ``c``, ``lower``, ``upper``, ``k_stop``, ``e_stop``; SI units, radians).

    Args:
        path: TOML file, or ``None`` for the shipped defaults.

    Returns:
        Joint law by joint name, for the joints the file lists.

    Raises:
        ScenarioError: unreadable file, unknown joint name, missing axis or key, bad value.
    """
    path = Path(DEFAULT_JOINTS_FILE if path is None else path)
    try:
        top = Table(path, "", read_toml(path))
    except ScenarioError as exc:
        raise ScenarioError(f"cannot read joint laws: {exc}") from None
    laws: dict[str, JointLaw] = {}
    for joint in list(top.data):
        if joint not in JOINT_AXES:
            raise ScenarioError(f"{path}: unknown joint {top.quoted(joint)}; allowed: "
                                f"{', '.join(sorted(JOINT_AXES))}")
        table = top.table(joint)
        if JOINT_AXES[joint] == 1:
            laws[joint] = _axis_law(table)
            continue
        laws[joint] = tuple(_axis_law(table.table(axis)) for axis in "xyz")
        table.done()
    top.done()
    return laws
