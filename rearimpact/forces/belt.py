"""A seat belt: webbing along a path of vehicle-fixed and body-fixed points (Huang 1998).

Huang models belts as springs between points in the vehicle frame and points on the
bodies. Here one belt is a polyline (a lap belt: left anchor, left and right pelvis
points, right anchor; a shoulder belt: D-ring, chest points, buckle). The webbing slides
without friction through every intermediate point, so the tension is uniform along it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from rearimpact.checks import (
    NAME_RULE,
    FieldError,
    Span,
    bad_value,
    check_fields,
    check_number,
    is_name,
)
from rearimpact.exceptions import ScenarioError
from rearimpact.forces.base import (
    EMPTY,
    BodyKinematics,
    ChannelPattern,
    Contribution,
    ForceElement,
    add_point_force,
    clip,
    kernel,
    rigid_points,
    rigid_velocities,
)
from rearimpact.forces.element_type import (
    BodyPoint,
    BuildContext,
    ElementType,
    PointSpec,
    finish,
    positions_at,
    read_point,
)
from rearimpact.toml_reader import Table, errors_prefixed_by

DEFAULT_K_STRAIN = 1.4e5  # [N]
_MIN_SEGMENT = 1e-6  # [m]
K_STRAIN, UNLOADING, DAMPING, V_SWITCH = 0, 1, 2, 3
"""Entries of the packed law :func:`_belt_kernel` reads (:class:`BeltLaw`, SI units)."""
POINTS, VELOCITIES, UNITS = 0, 1, 2
"""Layers of the path work array: the path points [m], their velocities [m/s] and each
segment's unit vector."""
FORCES, POSITIONS, POINT_VELOCITIES = 0, 1, 2
"""Layers of the output vectors: each body-fixed point's force [N], position [m] and
velocity [m/s]."""


LAW_SPANS = {
    "k_strain": Span(0.0, lo_open=True, unit="N"),
    "slack": Span(0.0, 1.0, unit="m"),
    "damping": Span(0.0, unit="N·s/m"),
    "unloading": Span(0.0, 1.0, lo_open=True),
    "v_switch": Span(0.0, lo_open=True, unit="m/s"),
}
"""Allowed values of each :class:`BeltLaw` field."""


@dataclass(frozen=True)
class BeltLaw:
    """Webbing properties.

    The tension of a taut belt is
    ``T = k_strain·e·(unloading + (1 - unloading)·w) + damping·dL/dt`` with
    ``w = clip((dL/dt) / v_switch, 0, 1)``, clipped at ``T >= 0``, and ``T = 0`` while
    ``e <= 0``. With ``unloading < 1`` the belt gives back only that fraction of the
    elastic force while it shortens or rests (one-sided blend, as in the plane contact:
    it never returns more than :meth:`Belt.stored_energy`).

    Attributes:
        k_strain: force per unit strain [N]. The default 140 kN is about 8 % stretch at the
            FMVSS 209 test load of 11 120 N, the middle of the 6-10 % quoted for typical
            webbing in data-sources.md (unconfirmed); the FMVSS 209 elongation limits imply
            at least 28-56 kN (unconfirmed).
        slack: webbing length added to the initial path length [m] (the paper's loosely
            attached lap belt).
        damping: damping on the elongation rate while taut [N·s/m]; 0 by default, the paper
            modelling belts as springs.
        unloading: fraction of the elastic tension kept while the belt shortens [-].
        v_switch: elongation rate over which unloading blends into loading [m/s]; the
            same 50 mm/s band as the plane contact's, for the same reason.
    """

    k_strain: float = DEFAULT_K_STRAIN
    slack: float = 0.0
    damping: float = 0.0
    unloading: float = 1.0
    v_switch: float = 5e-2

    def __post_init__(self) -> None:
        check_fields(self, "belt law", LAW_SPANS)


def _checked_path(
    name: str, law: BeltLaw, path: Sequence[BodyPoint]
) -> tuple[str, tuple[BodyPoint, ...]]:
    """Return the name and path of a belt, or raise naming what is wrong with them."""
    if not isinstance(name, str) or not name:
        raise ScenarioError(f"belt: name = {name!r}; allowed: a nonempty string")
    if not isinstance(law, BeltLaw):
        raise ScenarioError(f"belt '{name}': {bad_value('law', law, 'a BeltLaw')}")
    path = tuple(path)
    if len(path) < 2 or not all(isinstance(p, BodyPoint) for p in path):
        raise ScenarioError(
            f"belt '{name}': "
            + bad_value("path", [type(p).__name__ for p in path], "at least 2 BodyPoints")
        )
    if all(p.body is None for p in path):
        raise ScenarioError(
            f"belt '{name}': "
            + bad_value(
                "path bodies", [p.body for p in path], "at least one point on a body (not None)"
            )
        )
    return name, path


@kernel
def _belt_kernel(
    rotation: np.ndarray,
    position: np.ndarray,
    linear: np.ndarray,
    angular: np.ndarray,
    slots: np.ndarray,
    local: np.ndarray,
    rows: np.ndarray,
    law: np.ndarray,
    rest_length: float,
    path: np.ndarray,
    vectors: np.ndarray,
    wrench: np.ndarray,
) -> tuple[float, float, float, float, float]:
    """Evaluate the belt (see :class:`Belt` and :class:`BeltLaw`).

    Scalar code, which compiles fast (see :mod:`rearimpact.forces.base`).

    Args:
        rotation: (n, 3, 3) :attr:`BodyKinematics.rotation`.
        position: (n, 3) :attr:`BodyKinematics.position` [m].
        linear: (n, 3) :attr:`BodyKinematics.linear` [m/s].
        angular: (n, 3) :attr:`BodyKinematics.angular` [rad/s].
        slots: (k,) body slot of each body-fixed point.
        local: (k, 3) body-fixed points in their joint frames [m].
        rows: (k,) path index of each body-fixed point.
        law: ``(k_strain, unloading, damping, v_switch)`` in SI units (:data:`K_STRAIN` ...).
        rest_length: ``L0`` [m].
        path: (3, m, 3) work array: the path points [m], their velocities [m/s] and the
            unit vector of each segment (row ``i`` from point ``i`` to ``i + 1``). The
            vehicle-fixed points and their zero velocities are set by the caller; the
            rest is overwritten.
        vectors: (3, k, 3) output: the force [N], B1 position [m] and velocity [m/s] of
            each body-fixed point; overwritten.
        wrench: (n, 6) per-slot B1 wrench about the joint-frame origin; the webbing
            forces are added.

    Returns:
        ``(tension, length, power, hysteresis, damping)``: tension [N], path length ``L``
        [m], the power of the webbing forces [W], and the power [W] the unloading
        hysteresis and the damping dissipate (:data:`DISSIPATION_TERMS`; see
        :class:`Belt`).
    """
    forces, body, body_vel = vectors[FORCES], vectors[POSITIONS], vectors[POINT_VELOCITIES]
    points, vel, unit = path[POINTS], path[VELOCITIES], path[UNITS]
    rigid_points(rotation, position, slots, local, body)
    rigid_velocities(linear, angular, position, slots, body, body_vel)
    for i in range(len(rows)):
        for c in range(3):
            points[rows[i], c] = body[i, c]
            vel[rows[i], c] = body_vel[i, c]
    n_seg = len(points) - 1
    length = 0.0
    rate = 0.0
    for i in range(n_seg):
        s0 = points[i + 1, 0] - points[i, 0]
        s1 = points[i + 1, 1] - points[i, 1]
        s2 = points[i + 1, 2] - points[i, 2]
        seg_length = math.sqrt(s0 * s0 + s1 * s1 + s2 * s2)
        if _MIN_SEGMENT > seg_length:
            seg_length = _MIN_SEGMENT
        unit[i, 0] = s0 / seg_length
        unit[i, 1] = s1 / seg_length
        unit[i, 2] = s2 / seg_length
        length += seg_length
        rate += (
            unit[i, 0] * (vel[i + 1, 0] - vel[i, 0])
            + unit[i, 1] * (vel[i + 1, 1] - vel[i, 1])
            + unit[i, 2] * (vel[i + 1, 2] - vel[i, 2])
        )
    tension = hysteresis = damped = 0.0
    strain = length / rest_length - 1.0
    if strain > 0.0:
        k_strain, unloading = law[K_STRAIN], law[UNLOADING]
        damping, v_switch = law[DAMPING], law[V_SWITCH]
        w = clip(rate / v_switch, 0.0, 1.0)
        elastic = k_strain * strain * (unloading + (1.0 - unloading) * w)
        tension = elastic + damping * rate
        hysteresis = k_strain * strain * (1.0 - unloading) * w * rate
        damped = damping * rate * rate
        if 0.0 > tension:
            tension = 0.0
            damped = -elastic * rate
    power = 0.0
    for i in range(len(rows)):
        r = rows[i]
        for c in range(3):
            f = 0.0
            if r < n_seg:
                f += tension * unit[r, c]
            if r > 0:
                f -= tension * unit[r - 1, c]
            forces[i, c] = f
        add_point_force(wrench, slots[i], position, body[i], forces[i])
        power += (
            forces[i, 0] * body_vel[i, 0]
            + forces[i, 1] * body_vel[i, 1]
            + (forces[i, 2] * body_vel[i, 2])
        )
    return tension, length, power, hysteresis, damped


DISSIPATION_TERMS = ("hysteresis", "damping")
"""What a belt books its dissipated power in: its unloading loop and its damper."""


class Belt(ForceElement):
    """A belt of uniform tension along a path of points.

    With ``L`` the sum of the segment lengths and ``L0`` the rest length (initial path
    length plus ``law.slack``), the strain is ``e = (L - L0)/L0`` and the tension follows
    :class:`BeltLaw`. Each body-fixed point gets ``T·(unit vector toward the previous point
    + unit vector toward the next point)``; an end point has one of the two. The initial
    path length is given, or measured in a state by :meth:`measured` (what :class:`BeltType`
    does with the posed configuration); the element keeps it (no memory).

    The webbing stores ``½·unloading·k_strain·L0·e²`` (the unloading branch) and books what
    it dissipates from its own state: the loading branch's excess over the unloading one,
    ``k_strain·e·(1 - unloading)·w·dL/dt`` (``hysteresis``), and the damper's
    ``(T - T_elastic)·dL/dt``, which is ``damping·(dL/dt)²`` or, where the clamp ``T >= 0``
    holds, ``-T_elastic·dL/dt`` (``damping``); both are non-negative.

    Attributes:
        name: element name; channels start with it.
        law: the webbing properties.
        path: the belt points in order.
        rest_length: ``L0`` = initial path length + slack [m].
    """

    dissipation_terms = DISSIPATION_TERMS
    channel_patterns = (
        ChannelPattern(
            "{element}_force_N",
            "N",
            "along the webbing",
            "tension of the {element} belt (zero while slack)",
        ),
        ChannelPattern(
            "{element}_length_m", "m", "-", "path length of the {element} belt through its points"
        ),
        ChannelPattern(
            "{element}_strain",
            "1",
            "-",
            "strain of the {element} belt, path length / rest length - 1 (negative while slack)",
        ),
    )

    def __init__(
        self,
        name: str,
        law: BeltLaw,
        path: Sequence[BodyPoint],
        initial_length: float,
    ) -> None:
        """Build the element.

        Args:
            name: element name, unique in a scenario.
            law: the webbing properties.
            path: at least two points, at least one of them body-fixed.
            initial_length: path length at the initial configuration [m].

        Raises:
            ScenarioError: on a bad name, path or length.
        """
        self.name, self.path = _checked_path(name, law, path)
        check_number(
            f"belt '{name}'", "initial_length", initial_length, Span(0.0, lo_open=True, unit="m")
        )
        self.law = law
        rows = np.array([i for i, p in enumerate(self.path) if p.body is not None], dtype=int)
        ids = np.array([self.path[i].body for i in rows], dtype=int)
        self.bodies = tuple(int(b) for b in np.unique(ids))
        self._body_index = np.searchsorted(np.array(self.bodies), ids)
        self._rows = rows
        self._local = np.array([self.path[i].position for i in rows])
        self._path = np.zeros((3, len(self.path), 3))
        self._path[POINTS] = [p.position if p.body is None else np.zeros(3) for p in self.path]
        self._law = np.array([law.k_strain, law.unloading, law.damping, law.v_switch])
        self.rest_length = float(initial_length) + law.slack
        self._keys = (f"{name}_force_N", f"{name}_length_m", f"{name}_strain")
        self._vectors = np.zeros((3, len(rows), 3))
        self._point_slots: np.ndarray | None = None
        self._booked = (0.0, 0.0)
        self._tension = self._path_length = 0.0
        """Tension [N] and path length [m] of the last :meth:`apply`."""

    @classmethod
    def measured(
        cls, name: str, law: BeltLaw, path: Sequence[BodyPoint], kin: BodyKinematics
    ) -> Belt:
        """Return the belt whose initial path length is that in ``kin``.

        Raises:
            ScenarioError: on a bad name or path, or if two consecutive points coincide.
        """
        name, path = _checked_path(name, law, path)
        lengths = np.linalg.norm(np.diff(positions_at(path, kin), axis=0), axis=1)
        short = int(np.argmin(lengths))
        if lengths[short] < _MIN_SEGMENT:
            raise ScenarioError(
                f"belt '{name}': "
                + bad_value(
                    f"distance of path points {short} and {short + 1}",
                    float(lengths[short]),
                    f"at least {_MIN_SEGMENT:g} [m] (the points coincide)",
                )
            )
        return cls(name, law, path, float(lengths.sum()))

    def bind(self, slots: dict[int, int]) -> None:
        """Learn the body slots and map each body-fixed point to its body's slot."""
        super().bind(slots)
        self._point_slots = self.slots[self._body_index]

    def drawing(self) -> dict:
        """A ``path`` through the belt points, thickened by the tension (see DRAWING_KINDS)."""
        return {
            "kind": "path",
            "group": BeltType.table,
            "name": self.name,
            "points": [p.to_json() for p in self.path],
            "force_channel": self._keys[0],
        }

    @property
    def channel_names(self) -> tuple[str, ...]:
        """Tension [N], path length [m] and strain [-] (see :meth:`channels`)."""
        return self._keys

    def apply(self, kin, memory, wrench, tau) -> float:
        """Add the webbing forces to ``wrench``; return their power [W].

        Raises:
            UnboundElementError: called before :meth:`bind`.
            MemorySizeError: ``memory`` is not empty (the belt keeps no history).
        """
        self._require_memory(memory, 0)
        self._tension, self._path_length, power, *booked = self._state(kin, wrench)
        self._mark_applied(kin)
        self._booked = booked
        return power

    def booked_power(self, kin, memory, out) -> None:
        """Write the hysteresis's and the damper's dissipated power [W] (last :meth:`apply`).

        Raises:
            NotAppliedError: no :meth:`apply` at ``kin`` before.
        """
        self._require_applied(kin, "booked_power")
        out[0], out[1] = self._booked

    def record(self, kin, memory, out) -> float:
        """Write the channels from the last :meth:`apply`; return the stored energy [J].

        Raises:
            NotAppliedError: no :meth:`apply` at ``kin`` before.
        """
        self._require_applied(kin, "record")
        l0 = self.rest_length
        strain = self._path_length / l0 - 1.0
        out[:] = (self._tension, self._path_length, strain)
        return 0.5 * self.law.unloading * self.law.k_strain * l0 * max(strain, 0.0) ** 2

    def evaluate(self, kin: BodyKinematics, memory: np.ndarray) -> Contribution:
        """Return the webbing force at each body-fixed point.

        Raises:
            UnboundElementError: called before :meth:`bind`.
            MemorySizeError: ``memory`` is not empty (the belt keeps no history).
        """
        self._require_memory(memory, 0)
        self._state(kin, np.zeros((len(kin.position), 6)))
        return Contribution.point_forces(self._point_slots, self._vectors.copy())

    def stored_energy(self, kin: BodyKinematics, memory: np.ndarray) -> float:
        """Return ``unloading·½·k_strain·L0·e²`` while taut, else 0 [J]."""
        return self._evaluated_record(kin)[1]

    def channels(self, kin: BodyKinematics, memory: np.ndarray) -> dict[str, float]:
        """Return tension [N], path length [m] and strain [-] (negative while slack)."""
        return dict(zip(self._keys, self._evaluated_record(kin)[0].tolist(), strict=True))

    def _evaluated_record(self, kin: BodyKinematics) -> tuple[np.ndarray, float]:
        """Evaluate at ``kin`` and return the channel row and the stored energy [J]."""
        self.apply(kin, EMPTY, np.zeros((len(kin.position), 6)), None)
        out = np.empty(3)
        return out, self.record(kin, EMPTY, out)

    def _state(
        self, kin: BodyKinematics, wrench: np.ndarray
    ) -> tuple[float, float, float, float, float]:
        """Run :func:`_belt_kernel` into ``self._vectors``, adding to ``wrench``.

        Raises:
            UnboundElementError: called before :meth:`bind`.
        """
        self._require_bound("evaluated")
        return _belt_kernel(
            kin.rotation,
            kin.position,
            kin.linear,
            kin.angular,
            self._point_slots,
            self._local,
            self._rows,
            self._law,
            self.rest_length,
            self._path,
            self._vectors,
            wrench,
        )


@dataclass(frozen=True)
class BeltSpec:
    """A belt as a scenario file gives it (``[belts.NAME]``): its webbing law and its path."""

    name: str
    law: BeltLaw
    path: tuple[PointSpec, ...]

    def __post_init__(self) -> None:
        if not is_name(self.name):
            raise FieldError(
                "belt",
                "name",
                self.name,
                f"a belt name of {NAME_RULE} (it names the belt's channels)",
            )
        owner = f"belt '{self.name}'"
        if not isinstance(self.law, BeltLaw):
            raise FieldError(owner, "law", self.law, "a BeltLaw")
        path = self.path
        if not (
            isinstance(path, tuple | list)
            and len(path) >= 2
            and all(isinstance(p, PointSpec) for p in path)
        ):
            raise FieldError(owner, "path", path, "a list of at least 2 points")
        if all(p.link is None for p in path):
            raise FieldError(owner, "path", path, "at least one point on a link")
        object.__setattr__(self, "path", tuple(path))


class BeltType(ElementType):
    """The ``[belts.NAME]`` table.

    Keys: ``k_strain`` [N], ``slack`` [m], ``damping`` [N·s/m], ``unloading`` [-] (see
    :class:`BeltLaw`) and ``path``, a list of at least two points (``{anchor = [x, y, z]}``
    or ``{link = "...", point = [x, y, z]}``), one of them on a link.
    """

    table = "belts"

    @classmethod
    def read(cls, name: str, table: Table) -> BeltSpec:
        """Read one belt table (see the class docstring)."""
        d = BeltLaw()
        values = {
            key: table.raw(key, getattr(d, key))
            for key in ("k_strain", "slack", "damping", "unloading")
        }
        raw_path = table.raw("path")
        if not isinstance(raw_path, list):
            raise table.fail("path", raw_path, "allowed: a list of at least 2 points")
        points = tuple(
            read_point(Table(table.path, f"{table.key('path')}[{i}]", entry))
            for i, entry in enumerate(raw_path)
        )
        return finish(table, lambda: BeltSpec(name, BeltLaw(**values), points))

    @classmethod
    def build(cls, spec: BeltSpec, context: BuildContext) -> Belt:
        """Return the belt, its initial path length measured in the posed configuration."""
        path = [
            context.attach(p, f"[belts.{spec.name}] path[{i}]") for i, p in enumerate(spec.path)
        ]
        with errors_prefixed_by(context.scenario):
            return Belt.measured(spec.name, spec.law, path, context.kinematics)
