"""A yielding seatback: the recliner between the vehicle and the seatback body.

``[seat.recliner]`` makes the seatback (with the head restraint fixed to it) a rigid body
on a revolute joint at the seat reference point O about the vehicle y axis
(:class:`~rearimpact.model.mounted.MountedBody`), and this element the recliner
that holds it::

    [seat.recliner]
    yield_moment = 1500.0          # M_y [N·m]
    stiffness = 8000.0             # k0 [N·m/rad], initial loading slope
    hardening = 500.0              # k_h [N·m/rad], slope after yield, default 0
    unloading_stiffness = 20000.0  # k_u [N·m/rad], >= k0 + k_h
    damping = 20.0                 # c [N·m·s/rad], default 0
    mass = 8.0                     # seatback and head restraint [kg]
    com_height = 0.35              # mass centre along the seatback from O [m]
    com_behind = 0.05              # mass centre behind the seatback surface [m]
    pitch_inertia = 0.4            # about the mass centre, y axis [kg·m²]

The rotation ``φ`` is measured from the settled angle, rearward positive. With the largest
rotation so far ``φm`` (the element's memory, like the contact law's Smax), the moment
resisting rearward rotation is ``M = P + m(φ) + c·φ̇`` with

* loading (``φ >= φm``): ``m = mL(φ) = M_y·tanh(k0·φ/M_y) + k_h·φ``;
* unloading and reloading (``φ < φm``): the elastic line
  ``m = mL(φm) - k_u·(φm - φ)``, which crosses zero at the permanent set
  ``φp = φm - mL(φm)/k_u``; forward of the set it keeps its slope.

The stored energy is ``P·φ + ½·k_u·(φ - φp)²``, what unloading gives back; everything else
the occupant puts in is dissipated (yield and damping), which is non-negative because the
loading slope never exceeds ``k_u``. The element books it from its own state
(:data:`DISSIPATION_TERMS`): ``plastic``, the plastic moment times the plastic rate,
``mL(φ)·dφp/dt = mL·(1 - mL'(φ)/k_u)·φ̇`` on the loading curve (0 on the elastic line);
``damping``, ``c·φ̇²``; ``stop``, the end stop's ``(Ms - k_s·δ)·δ̇`` (below).

End stop. However weak the recliner, the seatback cannot turn past its end stop: at the
absolute angle ``stop_angle_deg`` from vertical (default :data:`STOP_ANGLE_DEG`, 90°:
the seatback horizontal, where it would lie on the rear seat or the floor; the reference
data give no measured recliner travel, so this is a geometric bound of the cabin, not a
mechanism's), a stiff, damped stop adds, with ``δ`` the joint angle past the stop,
``Ms = max(0, k_s·δ + c_s·δ̇)`` for ``δ > 0`` (0 otherwise; :class:`EndStop`,
:data:`STOP_STIFFNESS`, :data:`STOP_DAMPING`). Its elastic part stores ``½·k_s·δ²`` and
returns it; the rest of its work, ``(Ms - k_s·δ)·δ̇``, is ``c_s·δ̇² >= 0``, or, where the
clamp holds ``Ms`` at zero while the seatback leaves the stop, ``-k_s·δ·δ̇ > 0``: the
stop only dissipates. A seatback turning more than :data:`PLAUSIBLE_ROTATION_DEG` (the
dynamic seatback deflection at which Euro NCAP caps a seat's score) has left the range
of production seats; the run summary says so
(:func:`rearimpact.report.summary.seatback_lines`).

Preload ``P``. While the occupant settles, the recliner holds the seatback near the
design angle with a stiff spring (:data:`HOLD_STIFFNESS`, :data:`HOLD_DAMPING`, about the
joint's zero). :meth:`Recliner.settled` then takes the spring's elastic moment as ``P``
and the settled angle as the zero of ``φ``: at t = 0 the recliner carries exactly the
occupant's settled load moment about O plus the seatback's weight moment, so the seated
occupant is in equilibrium at the design angle (to the hold spring's deflection,
``P/HOLD_STIFFNESS``, 0.02° at 300 N·m). A run without settling (``settle_time = 0``)
starts with no preload: the seatback is then not in equilibrium at t = 0.

Channels: ``<name>_moment_Nm`` (``M``, the end stop's included), ``<name>_rotation_deg``
(``φ``), ``<name>_permanent_set_deg`` (``φp`` of the largest rotation so far: at the end
of a run, the set the seatback keeps once unloaded) and ``<name>_stop_moment_Nm``
(``Ms``). The seatback's own sagittal rotation since
t = 0 is the derived channel ``seatback_rotation_deg``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rearimpact.checks import FieldError, Span, check_fields
from rearimpact.forces.base import BodyKinematics, ChannelPattern, Contribution, ForceElement
from rearimpact.forces.element_type import BuildContext, ElementType, finish
from rearimpact.model.mounted import MountedBody
from rearimpact.toml_reader import Table

SEATBACK = "seatback"
"""The name of the seatback body's link and joint, and of the seat plane it carries."""
RECLINER_NAME = "recliner"
"""The name of a scenario's recliner element (its table's); its channels start with it."""
CARRIED_PLANES = ("seatback", "headrest")
"""The seat planes that move with the seatback body."""
HOLD_STIFFNESS = 1.0e6
"""Stiffness of the spring holding the seatback while the occupant settles [N·m/rad]."""
HOLD_DAMPING = 2.0e3
"""Damping of the holding spring [N·m·s/rad]: about critical for a seatback of 1.4 kg·m²
about O."""
COUPLE_ARM = 1.0
"""Lever [m] of the force couple that applies the recliner moment to the seatback body."""
STOP_ANGLE_DEG = 90.0
"""Default end stop of the seatback, absolute from vertical [deg]: the seatback horizontal
(see the module docstring)."""
STOP_STIFFNESS = 1.0e5
"""End-stop stiffness ``k_s`` [N·m/rad]: 250 J of occupant and seatback motion (a torso of
20 kg·m² about O at 5 rad/s) stops within 0.07 rad (4°)."""
STOP_DAMPING = 2.0e3
"""End-stop damping ``c_s`` [N·m·s/rad]: about 0.7 of critical for 20 kg·m² on ``k_s``."""
PLAUSIBLE_ROTATION_DEG = 32.0
"""Largest seatback rotation of a plausible production seat [deg]: the dynamic seatback
deflection at which Euro NCAP caps the whiplash score (seat-neck-data.md §1, [R6], M)."""
DISSIPATION_TERMS = ("plastic", "damping", "stop")
"""What a recliner books its dissipated power in: yield, its damper, its end stop."""

LAW_SPANS = {
    "yield_moment": Span(0.0, unit="N·m", lo_open=True),
    "stiffness": Span(0.0, unit="N·m/rad", lo_open=True),
    "hardening": Span(0.0, unit="N·m/rad"),
    "unloading_stiffness": Span(0.0, unit="N·m/rad", lo_open=True),
    "damping": Span(0.0, unit="N·m·s/rad"),
}
"""Allowed values of the :class:`ReclinerLaw` numbers."""
BODY_SPANS = {
    "mass": Span(0.0, 100.0, "kg", lo_open=True),
    "com_height": Span(0.0, 1.5, "m"),
    "com_behind": Span(-0.3, 0.3, "m"),
    "pitch_inertia": Span(0.0, 50.0, "kg·m²", lo_open=True),
    "stop_angle_deg": Span(0.0, 90.0, "deg", lo_open=True),
}
"""Allowed values of the seatback body's numbers (:class:`ReclinerSpec`)."""


@dataclass(frozen=True)
class ReclinerLaw:
    """The recliner's moment-rotation law (see the module docstring).

    Attributes:
        yield_moment: ``M_y`` [N·m], > 0.
        stiffness: ``k0`` [N·m/rad], > 0.
        hardening: ``k_h`` [N·m/rad], >= 0.
        unloading_stiffness: ``k_u`` [N·m/rad], >= ``k0 + k_h``.
        damping: ``c`` [N·m·s/rad], >= 0.
    """

    yield_moment: float
    stiffness: float
    unloading_stiffness: float
    hardening: float = 0.0
    damping: float = 0.0

    def __post_init__(self) -> None:
        check_fields(self, "recliner", LAW_SPANS)
        steepest = self.stiffness + self.hardening
        if self.unloading_stiffness < steepest:
            raise FieldError(
                "recliner",
                "unloading_stiffness",
                self.unloading_stiffness,
                f"a number >= stiffness + hardening = {steepest:g} [N·m/rad] "
                "(unloading steeper than loading, or the recliner would create "
                "energy)",
            )

    def loading(self, phi: float) -> float:
        """Return ``mL(φ)`` [N·m] at a rotation ``φ`` >= 0 [rad] on the loading curve.

        In Python floats: ``k0·φ/M_y`` overflows to ``inf`` (``tanh`` 1) without a warning
        for a yield moment of a few 1e-320 N·m, where a numpy ``φ`` would warn.
        """
        phi = float(phi)
        return (
            self.yield_moment * math.tanh(self.stiffness * phi / self.yield_moment)
            + self.hardening * phi
        )

    def plastic_power(self, phi: float, largest: float, rate: float) -> float:
        """Return the power [W] the yield dissipates, ``mL(φ)·dφp/dt``, at rate ``rate``.

        On the loading curve (``φ >= largest``) ``dφp/dt = (1 - mL'(φ)/k_u)·φ̇``, with
        ``mL' = k0·sech²(k0·φ/M_y) + k_h``; on the elastic line the set does not move.
        """
        phi = float(phi)
        if phi < largest:
            return 0.0
        slope = self.stiffness * (1.0 - math.tanh(self.stiffness * phi / self.yield_moment) ** 2)
        return (
            self.loading(phi) * (1.0 - (slope + self.hardening) / self.unloading_stiffness) * rate
        )

    def permanent_set(self, largest: float) -> float:
        """Return ``φp`` [rad] after the largest rotation ``largest`` >= 0 [rad]."""
        return largest - self.loading(largest) / self.unloading_stiffness

    def moment(self, phi: float, largest: float) -> float:
        """Return the elastic-plastic moment ``m`` [N·m] (no preload, no damping).

        Args:
            phi: rotation from the settled angle, rearward positive [rad].
            largest: the largest rotation before, ``φm`` >= 0 [rad].
        """
        if phi >= largest:
            return self.loading(phi)
        return self.loading(largest) - self.unloading_stiffness * (largest - phi)

    def energy(self, phi: float, largest: float) -> float:
        """Return the elastic energy [J] unloading from ``φ`` would give back (no preload)."""
        offset = phi - self.permanent_set(max(largest, phi))
        return 0.5 * self.unloading_stiffness * offset * offset


@dataclass(frozen=True)
class EndStop:
    """The seatback's end stop (see the module docstring).

    Attributes:
        angle: joint angle where the stop engages, from the design angle, rearward
            positive [rad].
        stiffness: ``k_s`` [N·m/rad].
        damping: ``c_s`` [N·m·s/rad].
    """

    angle: float
    stiffness: float = STOP_STIFFNESS
    damping: float = STOP_DAMPING

    def moment(self, angle: float, rate: float) -> float:
        """Return ``Ms`` [N·m] at joint angle ``angle`` [rad] and rate ``rate`` [rad/s]."""
        depth = angle - self.angle
        if depth <= 0.0:
            return 0.0
        return max(0.0, self.stiffness * depth + self.damping * rate)

    def lost_power(self, angle: float, rate: float) -> float:
        """Return the power [W] the stop dissipates, ``(Ms - k_s·δ)·δ̇`` (0 outside it)."""
        depth = angle - self.angle
        if depth <= 0.0:
            return 0.0
        return (self.moment(angle, rate) - self.stiffness * depth) * rate

    def energy(self, angle: float) -> float:
        """Return the elastic energy ``½·k_s·δ²`` [J] the stop gives back."""
        depth = max(angle - self.angle, 0.0)
        return 0.5 * self.stiffness * depth * depth


@dataclass(frozen=True)
class ReclinerSpec:
    """A recliner as a scenario gives it (``[seat.recliner]``), and its seatback body.

    Attributes:
        name: element name; its channels start with it.
        law: the moment-rotation law.
        mass: seatback with head restraint [kg]. Default 8 kg: ASSUMPTION (a steel frame
            with foam and trim; no measured value was found).
        com_height: mass centre along the seatback from O [m]. Default 0.35 m: ASSUMPTION
            (about mid-height of a 0.75 m seatback, pulled down by the recliner hardware
            and up by the head restraint).
        com_behind: mass centre behind the seatback surface [m]. Default 0.05 m:
            ASSUMPTION (half a 0.1 m thick seatback).
        pitch_inertia: moment of inertia about the mass centre, y axis [kg·m²]. Default
            0.4: a uniform 8 kg slab 0.75 m tall and 0.1 m thick, ``m·(h² + t²)/12``.
        stop_angle_deg: the end stop, absolute from vertical [deg], in (0, 90]; it
            must lie behind the design angle (:meth:`end_stop`). Default
            :data:`STOP_ANGLE_DEG`.
    """

    name: str
    law: ReclinerLaw
    mass: float = 8.0
    com_height: float = 0.35
    com_behind: float = 0.05
    pitch_inertia: float = 0.4
    stop_angle_deg: float = STOP_ANGLE_DEG

    def __post_init__(self) -> None:
        check_fields(self, "recliner", BODY_SPANS)

    def end_stop(self, back_angle_deg: float) -> EndStop:
        """Return the end stop of a seatback designed at ``back_angle_deg`` [deg].

        Raises:
            FieldError: the stop is not behind the design angle.
        """
        if not self.stop_angle_deg > back_angle_deg:
            raise FieldError(
                "recliner",
                "stop_angle_deg",
                self.stop_angle_deg,
                f"an angle from vertical behind the seatback's design angle "
                f"{back_angle_deg:g} deg, up to 90 deg",
            )
        return EndStop(math.radians(self.stop_angle_deg - back_angle_deg))

    def body(self, back_angle_deg: float) -> MountedBody:
        """Return the seatback body of a seatback reclined ``back_angle_deg`` [deg]."""
        b = math.radians(back_angle_deg)
        up, normal = (
            np.array([-math.sin(b), 0.0, math.cos(b)]),
            np.array([math.cos(b), 0.0, math.sin(b)]),
        )
        inertia = np.diag([self.pitch_inertia, self.pitch_inertia, self.pitch_inertia])
        return MountedBody(
            SEATBACK,
            np.zeros(3),
            np.array([0.0, -1.0, 0.0]),
            self.mass,
            up * self.com_height - normal * self.com_behind,
            inertia,
            CARRIED_PLANES,
        )


MEMORY_SIZE = 4
"""Length of a :class:`Recliner`'s memory ``[holding, φ0, P, φm]``."""


class Recliner(ForceElement):
    """The recliner moment on the seatback body (see the module docstring).

    The memory is ``[holding, φ0, P, φm]``: 1 while the occupant settles (the hold spring
    acts), then 0; the joint angle ``φ0`` [rad] that ``φ`` is measured from; the preload
    ``P`` [N·m]; the largest rotation ``φm`` [rad].

    Args:
        name: element name.
        law: the moment-rotation law.
        body: Pinocchio joint id of the seatback body (a rotation about -y from B1).
        stop: the end stop (default: none, for a bare law in tests).
    """

    dissipation_terms = DISSIPATION_TERMS
    channel_patterns = (
        ChannelPattern(
            "{element}_moment_Nm",
            "N·m",
            "about -y at O",
            "recliner moment resisting rearward seatback rotation (preload, "
            "elastic-plastic and damping)",
        ),
        ChannelPattern(
            "{element}_rotation_deg",
            "deg",
            "about -y at O",
            "seatback rotation from the settled angle, rearward positive",
        ),
        ChannelPattern(
            "{element}_permanent_set_deg",
            "deg",
            "about -y at O",
            "permanent set of the largest rotation so far (what the seatback keeps once unloaded)",
        ),
        ChannelPattern(
            "{element}_stop_moment_Nm",
            "N·m",
            "about -y at O",
            "moment of the seatback's end stop (part of the recliner moment)",
        ),
    )

    def __init__(self, name: str, law: ReclinerLaw, body: int, stop: EndStop | None = None) -> None:
        self.name, self.law, self.bodies = name, law, (int(body),)
        self.stop = EndStop(math.inf) if stop is None else stop
        self._keys = (
            f"{name}_moment_Nm",
            f"{name}_rotation_deg",
            f"{name}_permanent_set_deg",
            f"{name}_stop_moment_Nm",
        )
        self._couple = np.array([[0.0, 0.0, COUPLE_ARM], [0.0, 0.0, 0.0]])

    @property
    def channel_names(self) -> tuple[str, ...]:
        """Moment [N·m], rotation [deg], permanent set [deg] and end-stop moment [N·m]."""
        return self._keys

    def initial_memory(self) -> np.ndarray:
        """Holding, no reference angle, no preload, no rotation yet (:data:`MEMORY_SIZE`)."""
        return np.array([1.0, 0.0, 0.0, 0.0])

    def angle(self, kin: BodyKinematics) -> tuple[float, float]:
        """Return the joint angle [rad] and its rate [rad/s], rearward positive.

        Raises:
            UnboundElementError: called before :meth:`bind`.
        """
        self._require_bound("evaluated")
        s = self.slots[0]
        rotation = kin.rotation[s]
        return (math.atan2(-rotation[0, 2], rotation[2, 2]), -float(kin.angular[s, 1]))

    def moment(self, kin: BodyKinematics, memory: np.ndarray) -> tuple[float, float]:
        """Return the moment ``M`` [N·m] and the stored energy [J] in state ``kin``.

        Raises:
            MemorySizeError: ``memory`` is not the layout of :meth:`initial_memory`.
        """
        self._require_memory(memory, MEMORY_SIZE)
        angle, rate = self.angle(kin)
        if memory[0]:
            return (
                HOLD_STIFFNESS * angle + HOLD_DAMPING * rate,
                0.5 * HOLD_STIFFNESS * angle * angle,
            )
        phi, preload, largest = angle - memory[1], memory[2], memory[3]
        return (
            preload
            + self.law.moment(phi, largest)
            + self.law.damping * rate
            + self.stop.moment(angle, rate),
            preload * phi + self.law.energy(phi, largest) + self.stop.energy(angle),
        )

    def booked_power(self, kin: BodyKinematics, memory: np.ndarray, out: np.ndarray) -> None:
        """Write the yield's, the damper's and the end stop's dissipated power [W].

        While the occupant settles, the hold spring's damper (``HOLD_DAMPING·φ̇²``).

        Raises:
            MemorySizeError: ``memory`` is not the layout of :meth:`initial_memory`.
        """
        self._require_memory(memory, MEMORY_SIZE)
        angle, rate = self.angle(kin)
        if memory[0]:
            out[:] = (0.0, HOLD_DAMPING * rate * rate, 0.0)
            return
        out[:] = (
            self.law.plastic_power(angle - memory[1], memory[3], rate),
            self.law.damping * rate * rate,
            self.stop.lost_power(angle, rate),
        )

    def settled(self, kin: BodyKinematics, memory: np.ndarray) -> np.ndarray:
        """Return the memory at t = 0: the hold spring's moment becomes the preload."""
        if not memory[0]:
            return memory
        angle = self.angle(kin)[0]
        return np.array([0.0, angle, HOLD_STIFFNESS * angle, 0.0])

    def advance_memory(self, kin: BodyKinematics, memory: np.ndarray) -> np.ndarray:
        """Keep the largest rotation ``φm``."""
        if memory[0]:
            return memory
        phi = self.angle(kin)[0] - memory[1]
        return memory if phi <= memory[3] else np.array([*memory[:3], phi])

    def evaluate(self, kin: BodyKinematics, memory: np.ndarray) -> Contribution:
        """Return ``M`` about +y at O as a couple of two forces along x, ``COUPLE_ARM`` apart."""
        s = self.slots[0]
        force = self.moment(kin, memory)[0] / COUPLE_ARM
        points = kin.position[s] + self._couple
        return Contribution(
            slots=np.array([s, s]),
            forces=np.array([[force, 0.0, 0.0], [-force, 0.0, 0.0]]),
            points=points,
            point_velocities=kin.point_velocities(np.array([s, s]), points),
        )

    def apply(
        self, kin: BodyKinematics, memory: np.ndarray, wrench: np.ndarray, tau: np.ndarray
    ) -> float:
        """Add ``M`` about +y to the seatback's wrench; return its power ``M·ω_y`` [W].

        The moment :meth:`evaluate`'s couple adds, without building the couple.
        """
        s = self.slots[0]
        moment = self.moment(kin, memory)[0]
        wrench[s, 4] += moment
        return moment * float(kin.angular[s, 1])

    def stored_energy(self, kin: BodyKinematics, memory: np.ndarray) -> float:
        """Return the preload's work and the elastic energy unloading gives back [J]."""
        return self.moment(kin, memory)[1]

    def channels(self, kin: BodyKinematics, memory: np.ndarray) -> dict[str, float]:
        """Return the moment, the rotation, the permanent set and the end-stop moment."""
        angle, rate = self.angle(kin)
        if memory[0]:
            return dict(zip(self._keys, (self.moment(kin, memory)[0], 0.0, 0.0, 0.0), strict=True))
        phi = angle - memory[1]
        largest = max(memory[3], phi)
        return dict(
            zip(
                self._keys,
                (
                    self.moment(kin, memory)[0],
                    math.degrees(phi),
                    math.degrees(self.law.permanent_set(largest)),
                    self.stop.moment(angle, rate),
                ),
                strict=True,
            )
        )


class ReclinerType(ElementType):
    """The ``[seat.recliner]`` table (one recliner, named ``recliner``).

    Keys: ``yield_moment``, ``stiffness``, ``unloading_stiffness`` and the optional ones of
    :class:`ReclinerLaw` and :class:`ReclinerSpec` (see the module docstring).
    """

    table = RECLINER_NAME
    parent = "seat"

    @classmethod
    def read(cls, name: str, table: Table) -> ReclinerSpec:
        """Read the recliner table (the ranges of :class:`ReclinerLaw`, named per key)."""
        law = {key: table.raw(key) for key in ("yield_moment", "stiffness", "unloading_stiffness")}
        law |= {key: table.raw(key, getattr(ReclinerLaw, key)) for key in ("hardening", "damping")}
        body = {
            key: table.raw(key, getattr(ReclinerSpec, key))
            for key in ("mass", "com_height", "com_behind", "pitch_inertia", "stop_angle_deg")
        }
        return finish(table, lambda: ReclinerSpec(name, ReclinerLaw(**law), **body))

    @classmethod
    def mounted_bodies(cls, spec: ReclinerSpec, seat) -> tuple[MountedBody, ...]:
        """The seatback body, at the seat's design angle."""
        return (spec.body(seat.back_angle_deg),)

    @classmethod
    def build(cls, spec: ReclinerSpec, context: BuildContext) -> Recliner:
        """Return the recliner on the seatback body, with its end stop.

        Raises:
            ScenarioError: the end stop is not behind the design angle (naming the file
                and the key).
        """
        try:
            stop = spec.end_stop(context.back_angle_deg)
        except FieldError as exc:
            raise exc.at(str(context.scenario), "seat.recliner.stop_angle_deg") from None
        return Recliner(
            spec.name, spec.law, context.joint_id(SEATBACK, f"recliner '{spec.name}'"), stop
        )
