"""A point-to-point spring-damper: a tether, a test rig, a simple airbag stand-in.

``[springs.NAME]`` joins a body point to the vehicle or to another body::

    [springs.tether]
    from = { link = "head", point = [-0.10, 0.0, 0.05] }
    to = { anchor = [-0.35, 0.0, 0.85] }        # or { link = ..., point = ... }
    stiffness = 2.0e4       # [N/m]
    damping = 50.0          # [N·s/m], default 0
    rest_length = 0.20      # [m], default: the distance in the posed configuration
    tension_only = true     # default false: it pushes as well as pulls
    preload = 10.0          # [N], default 0

With ``L`` the distance between the ends, ``u`` the unit vector from ``from`` to ``to``
and ``L̇`` its rate, the tension (positive pulling the ends together) is
``T = k·(L - L0) + P + c·L̇``; the ``from`` end gets ``T·u``, the ``to`` end ``-T·u``.
A tension-only spring is slack (``T = 0``) while its elastic force ``k·(L - L0) + P`` is
not positive, and never pushes (``T >= 0``). Below :data:`MIN_LENGTH` the direction is
undefined and the spring applies no force. The stored energy is the work of the elastic
force from ``L0``, ``½·k·(L - L0)² + P·(L - L0)`` (for a tension-only spring the integral
of the clipped elastic force); the damper dissipates ``c·L̇²``, so the power on the
occupant is ``-dV/dt - c·L̇²`` wherever the spring is taut (and no more than ``-dV/dt``
where a tension-only spring's damper would push). The element books that loss from its
own state as its ``damping`` term: ``(T - T_elastic)·L̇``, ``c·L̇²`` or, where the clamp
holds a tension-only spring at ``T = 0`` while its damper would push, ``-T_elastic·L̇``
(``T_elastic`` the elastic force the potential derives from, ``max(k·(L - L0) + P, 0)``
for a tension-only spring).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rearimpact.checks import NAME_RULE, FieldError, Span, check_fields, check_number, is_name
from rearimpact.exceptions import ScenarioError
from rearimpact.forces.base import BodyKinematics, Contribution, ForceElement
from rearimpact.forces.element_type import (
    BodyPoint,
    BuildContext,
    ElementType,
    PointSpec,
    finish,
    positions_at,
    read_point,
)
from rearimpact.toml_reader import Table

MIN_LENGTH = 1e-9
"""Shortest distance [m] at which the spring applies a force (its direction is defined)."""


LAW_SPANS = {
    "stiffness": Span(0.0, unit="N/m"),
    "damping": Span(0.0, unit="N s/m"),
    "preload": Span(unit="N"),
}
"""Allowed values of the :class:`SpringLaw` numbers."""


@dataclass(frozen=True)
class SpringLaw:
    """The spring-damper's properties (see the module docstring).

    Attributes:
        stiffness: ``k`` [N/m], >= 0.
        damping: ``c`` [N·s/m], >= 0.
        rest_length: ``L0`` [m], >= 0; ``None`` for the distance in the initial
            configuration (measured when the element is built).
        tension_only: whether it only pulls (a tether) [-].
        preload: ``P``, the tension at the rest length [N].
    """

    stiffness: float
    damping: float = 0.0
    rest_length: float | None = None
    tension_only: bool = False
    preload: float = 0.0

    def __post_init__(self) -> None:
        check_fields(self, "spring", LAW_SPANS)
        if self.rest_length is not None:
            object.__setattr__(
                self,
                "rest_length",
                check_number("spring", "rest_length", self.rest_length, Span(0.0, unit="m")),
            )
        if not isinstance(self.tension_only, bool):
            raise FieldError("spring", "tension_only", self.tension_only, "true or false")

    def tension(self, rest_length: float, length: float, rate: float) -> float:
        """Return the tension ``T`` [N] at ``length`` [m] and its rate ``rate`` [m/s]."""
        elastic = self.stiffness * (length - rest_length) + self.preload
        if not self.tension_only:
            return elastic + self.damping * rate
        return max(elastic + self.damping * rate, 0.0) if elastic > 0.0 else 0.0

    def damper_power(self, rest_length: float, length: float, rate: float) -> float:
        """Return the power [W] the damper dissipates at ``length`` [m] and ``rate`` [m/s]."""
        if not self.tension_only:
            return self.damping * rate * rate
        elastic = self.stiffness * (length - rest_length) + self.preload
        if elastic <= 0.0:
            return 0.0
        return (self.tension(rest_length, length, rate) - elastic) * rate

    def potential(self, rest_length: float, length: float) -> float:
        """Return the work [J] of the elastic force from ``rest_length`` to ``length``."""
        k, p, x = self.stiffness, self.preload, length - rest_length
        if not self.tension_only:
            return 0.5 * k * x * x + p * x
        if k == 0.0:
            return max(p, 0.0) * x
        slack = -p / k  # the extension at which the elastic force vanishes [m]
        return 0.5 * k * (max(x - slack, 0.0) ** 2 - max(-slack, 0.0) ** 2)


@dataclass(frozen=True)
class SpringSpec:
    """A spring as a scenario file gives it (``[springs.NAME]``).

    Attributes:
        name: element name; channels start with it.
        law: its properties.
        ends: the ``from`` and ``to`` points; at least one on a link.
    """

    name: str
    law: SpringLaw
    ends: tuple[PointSpec, PointSpec]

    def __post_init__(self) -> None:
        if not is_name(self.name):
            raise FieldError(
                "spring",
                "name",
                self.name,
                f"a spring name of {NAME_RULE} (it names the spring's channels)",
            )
        if all(p.link is None for p in self.ends):
            raise ScenarioError(
                f"spring '{self.name}': from and to are both anchors; "
                "allowed: at least one end on a link"
            )


class Spring(ForceElement):
    """A spring-damper between two points (see the module docstring).

    Attributes:
        name: element name; channels ``<name>_force_N`` (tension ``T``) and
            ``<name>_length_m`` (``L``).
        law: its properties.
        ends: the ``from`` and ``to`` points.
        rest_length: ``L0`` [m].
    """

    dissipation_terms = ("damping",)

    def __init__(
        self, name: str, law: SpringLaw, ends: tuple[BodyPoint, BodyPoint], rest_length: float
    ) -> None:
        """Build the element.

        Raises:
            ScenarioError: both ends vehicle-fixed, or a negative rest length.
        """
        if len(ends) != 2 or all(p.body is None for p in ends):
            raise ScenarioError(f"spring '{name}': it needs two ends, at least one on a body")
        check_number(f"spring '{name}'", "rest_length", rest_length, Span(0.0, unit="m"))
        self.name, self.law, self.ends = name, law, tuple(ends)
        self.rest_length = float(rest_length)
        self.bodies = tuple(sorted({p.body for p in ends if p.body is not None}))
        self._on_body = [i for i, p in enumerate(ends) if p.body is not None]
        self._local = np.array([ends[i].position for i in self._on_body])
        self._keys = (f"{name}_force_N", f"{name}_length_m")
        self._slots: np.ndarray | None = None

    @classmethod
    def measured(
        cls, name: str, law: SpringLaw, ends: tuple[BodyPoint, BodyPoint], kin: BodyKinematics
    ) -> Spring:
        """Return the spring, its rest length (unless the law gives one) measured in ``kin``."""
        length = law.rest_length
        if length is None:
            a, b = positions_at(ends, kin)
            length = float(np.linalg.norm(b - a))
        return cls(name, law, ends, length)

    def bind(self, slots: dict[int, int]) -> None:
        """Learn the slot of each body end."""
        super().bind(slots)
        self._slots = np.array([slots[self.ends[i].body] for i in self._on_body], dtype=int)

    @property
    def channel_names(self) -> tuple[str, ...]:
        """Tension [N] and length [m]."""
        return self._keys

    def _state(self, kin: BodyKinematics):
        """Return the end points [m], their velocities [m/s], ``u``, ``L``, ``L̇`` and ``T``.

        Raises:
            UnboundElementError: called before :meth:`bind`.
        """
        self._require_bound("evaluated")
        points = np.array([p.position for p in self.ends])
        velocities = np.zeros((2, 3))
        points[self._on_body] = kin.points(self._slots, self._local)
        velocities[self._on_body] = kin.point_velocities(self._slots, points[self._on_body])
        span = points[1] - points[0]
        length = float(np.linalg.norm(span))
        if length < MIN_LENGTH:
            return points, velocities, np.zeros(3), length, 0.0, 0.0
        unit = span / length
        rate = float(unit @ (velocities[1] - velocities[0]))
        return (
            points,
            velocities,
            unit,
            length,
            rate,
            self.law.tension(self.rest_length, length, rate),
        )

    def evaluate(self, kin: BodyKinematics, memory: np.ndarray) -> Contribution:
        """Return ``T·u`` at the ``from`` end and ``-T·u`` at the ``to`` end (body ends)."""
        points, velocities, unit, _, _, tension = self._state(kin)
        on = self._on_body
        forces = np.array([tension * unit, -tension * unit])[on]
        return Contribution(
            slots=self._slots, forces=forces, points=points[on], point_velocities=velocities[on]
        )

    def booked_power(self, kin: BodyKinematics, memory: np.ndarray, out: np.ndarray) -> None:
        """Write the damper's dissipated power [W] (0 below :data:`MIN_LENGTH`)."""
        _, _, _, length, rate, _ = self._state(kin)
        out[0] = (
            0.0 if length < MIN_LENGTH else self.law.damper_power(self.rest_length, length, rate)
        )

    def stored_energy(self, kin: BodyKinematics, memory: np.ndarray) -> float:
        """Return the work of the elastic force from the rest length [J]."""
        return self.law.potential(self.rest_length, self._state(kin)[3])

    def channels(self, kin: BodyKinematics, memory: np.ndarray) -> dict[str, float]:
        """Return the tension ``T`` [N] and the length ``L`` [m]."""
        state = self._state(kin)
        return dict(zip(self._keys, (state[5], state[3]), strict=True))

    def drawing(self) -> dict:
        """A ``path`` from ``from`` to ``to``, thickened by the tension."""
        return {
            "kind": "path",
            "group": SpringType.table,
            "name": self.name,
            "points": [p.to_json() for p in self.ends],
            "force_channel": self._keys[0],
        }


class SpringType(ElementType):
    """The ``[springs.NAME]`` table.

    Keys: ``from``, ``to``, ``stiffness`` and the optional ones of :class:`SpringLaw` (see
    the module docstring).
    """

    table = "springs"

    @classmethod
    def read(cls, name: str, table: Table) -> SpringSpec:
        """Read one spring table (the ranges of :class:`SpringLaw`, named per key)."""
        ends = tuple(read_point(table.table(end)) for end in ("from", "to"))
        values = {"stiffness": table.raw("stiffness")} | {
            key: table.raw(key, default)
            for key, default in (
                ("damping", 0.0),
                ("rest_length", None),
                ("tension_only", False),
                ("preload", 0.0),
            )
        }
        return finish(table, lambda: SpringSpec(name, SpringLaw(**values), ends))

    @classmethod
    def build(cls, spec: SpringSpec, context: BuildContext) -> Spring:
        """Return the spring, its default rest length measured in the posed configuration."""
        ends = tuple(
            context.attach(p, f"[springs.{spec.name}] {end}")
            for p, end in zip(spec.ends, ("from", "to"), strict=True)
        )
        return Spring.measured(spec.name, spec.law, ends, context.kinematics)
