"""Analytic pulse shapes and the builder from two of peak, duration and ΔV.

Shapes: :class:`HalfSine`, :class:`Triangle` and :class:`Trapezoid` (piecewise linear).
:func:`make_pulse` builds one from any two of peak [g], duration [s] and ΔV [m/s]; each
shape is checked against the physical ranges of :mod:`rearimpact.pulses.limits` on the
values given and on the ones derived from them.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from rearimpact.checks import Span, check_fields, check_number
from rearimpact.constants import G
from rearimpact.exceptions import ScenarioError
from rearimpact.pulses.limits import PULSE_SPANS, check_physical
from rearimpact.pulses.piecewise_linear import PiecewiseLinear
from rearimpact.pulses.pulse import Pulse, as_output

PEAK = Span(0.0, lo_open=True, unit="m/s²")
"""Allowed peak acceleration of an analytic pulse (its g range is :data:`~.limits.PULSE_LIMITS`)."""
LENGTH = Span(0.0, lo_open=True, unit="s")
"""Allowed length of an analytic pulse (its physical range is :data:`~.limits.PULSE_LIMITS`)."""
PHASE = Span(0.0, unit="s")
"""Allowed length of one phase of a trapezoid (rise, plateau or fall)."""
FRACTION = Span(0.0, 1.0)
"""Allowed shape fraction (peak, rise or fall) of the pulse length [-]."""


@dataclass(frozen=True)
class HalfSine(Pulse):
    """``a(t) = peak · sin(π t / duration)`` for ``0 <= t <= duration``.

    Attributes:
        peak_accel: peak acceleration [m/s²].
        pulse_duration: duration [s].
    """

    shape: ClassVar[str] = "half_sine"
    peak_accel: float
    pulse_duration: float

    def __post_init__(self) -> None:
        check_fields(self, "HalfSine", {"peak_accel": PEAK, "pulse_duration": LENGTH})
        check_physical(
            "HalfSine", peak_g=self.peak / G, duration=self.duration, delta_v=self.delta_v
        )

    @property
    def duration(self) -> float:
        """Time [s] after which the acceleration is zero."""
        return self.pulse_duration

    @property
    def delta_v(self) -> float:
        """``2 · peak · duration / π`` [m/s]."""
        return 2.0 * self.peak_accel * self.pulse_duration / math.pi

    @property
    def peak(self) -> float:
        """Peak acceleration [m/s²]."""
        return self.peak_accel

    def acceleration(self, t: float) -> float:
        """Return the vehicle acceleration [m/s²] at time ``t`` [s]."""
        if 0.0 <= t <= self.pulse_duration:
            return self.peak_accel * math.sin(math.pi * t / self.pulse_duration)
        return 0.0

    def acceleration_array(self, t: np.ndarray) -> np.ndarray:
        """Return the vehicle acceleration [m/s²] at each time of ``t`` [s]."""
        t = np.asarray(t, dtype=float)
        inside = (t >= 0.0) & (t <= self.pulse_duration)
        return np.where(inside, self.peak_accel * np.sin(np.pi * t / self.pulse_duration), 0.0)

    def velocity(self, t: float | np.ndarray) -> float | np.ndarray:
        """Return ``peak·T/π · (1 − cos(π τ/T))`` [m/s] with τ = t clipped to [0, T]."""
        big_t = self.pulse_duration
        tau = np.clip(np.asarray(t, dtype=float), 0.0, big_t)
        return as_output(self.peak_accel * big_t / np.pi * (1.0 - np.cos(np.pi * tau / big_t)))

    def displacement(self, t: float | np.ndarray) -> float | np.ndarray:
        """Return the vehicle displacement [m]; after the pulse it grows at ΔV."""
        big_t = self.pulse_duration
        t = np.asarray(t, dtype=float)
        tau = np.clip(t, 0.0, big_t)
        w = np.pi / big_t
        inside = self.peak_accel / w * (tau - np.sin(w * tau) / w)
        return as_output(inside + self.delta_v * np.maximum(t - big_t, 0.0))


@dataclass(frozen=True)
class Triangle(PiecewiseLinear):
    """Linear rise from 0 to the peak at ``peak_fraction · duration``, linear fall to 0.

    Attributes:
        peak_accel: peak acceleration [m/s²].
        pulse_duration: duration [s].
        peak_fraction: time of the peak as a fraction of the duration, in [0, 1].
    """

    shape: ClassVar[str] = "triangle"
    peak_accel: float
    pulse_duration: float
    peak_fraction: float = 0.5

    def __post_init__(self) -> None:
        check_fields(
            self,
            "Triangle",
            {"peak_accel": PEAK, "pulse_duration": LENGTH, "peak_fraction": FRACTION},
        )
        check_physical("Triangle", peak_g=self.peak_accel / G, duration=self.pulse_duration)
        check_physical("Triangle", delta_v=self.delta_v)

    def _knot_values(self) -> tuple[np.ndarray, np.ndarray]:
        big_t, a, f = self.pulse_duration, self.peak_accel, self.peak_fraction
        if f == 0.0:
            return np.array([0.0, big_t]), np.array([a, 0.0])
        if f == 1.0:
            return np.array([0.0, big_t]), np.array([0.0, a])
        return np.array([0.0, f * big_t, big_t]), np.array([0.0, a, 0.0])


@dataclass(frozen=True)
class Trapezoid(PiecewiseLinear):
    """Linear rise to the peak, a plateau, linear fall to 0. A zero rise or fall is a step.

    Attributes:
        peak_accel: plateau acceleration [m/s²].
        rise: rise time [s], >= 0.
        plateau: plateau time [s], >= 0.
        fall: fall time [s], >= 0; rise + plateau + fall must be > 0.
    """

    shape: ClassVar[str] = "trapezoid"
    peak_accel: float
    rise: float
    plateau: float
    fall: float

    def __post_init__(self) -> None:
        check_fields(
            self, "Trapezoid", {"peak_accel": PEAK, "rise": PHASE, "plateau": PHASE, "fall": PHASE}
        )
        if self.rise + self.plateau + self.fall <= 0.0:
            raise ScenarioError("Trapezoid: rise + plateau + fall = 0; allowed: > 0 [s]")
        check_physical(
            "Trapezoid", peak_g=self.peak_accel / G, duration=self.rise + self.plateau + self.fall
        )
        check_physical("Trapezoid", delta_v=self.delta_v)

    def _knot_values(self) -> tuple[np.ndarray, np.ndarray]:
        a = self.peak_accel
        points = [(0.0, 0.0), (self.rise, a), (self.rise + self.plateau, a)]
        points.append((self.rise + self.plateau + self.fall, 0.0))
        t, acc = [points[0][0]], [points[0][1]]
        for ti, ai in points[1:]:
            if ti > t[-1]:
                t.append(ti)
                acc.append(ai)
            else:
                acc[-1] = ai
        return np.array(t), np.array(acc)


@dataclass(frozen=True)
class _ShapeSpec:
    params: dict[str, float | None]
    form_factor: Callable[[dict[str, float]], float]
    build: Callable[[float, float, dict[str, float]], Pulse]


def _build_trapezoid(peak: float, duration: float, p: dict[str, float]) -> Pulse:
    rise, fall = p["rise_fraction"], p["fall_fraction"]
    return Trapezoid(peak, rise * duration, (1.0 - rise - fall) * duration, fall * duration)


_SHAPES: dict[str, _ShapeSpec] = {
    "half_sine": _ShapeSpec({}, lambda p: 2.0 / math.pi, lambda a, d, p: HalfSine(a, d)),
    "triangle": _ShapeSpec(
        {"peak_fraction": 0.5}, lambda p: 0.5, lambda a, d, p: Triangle(a, d, p["peak_fraction"])
    ),
    "trapezoid": _ShapeSpec(
        {"rise_fraction": None, "fall_fraction": None},
        lambda p: 1.0 - 0.5 * (p["rise_fraction"] + p["fall_fraction"]),
        _build_trapezoid,
    ),
}


def make_pulse(
    shape: str,
    *,
    peak_g: float | None = None,
    duration: float | None = None,
    delta_v: float | None = None,
    **shape_params: float,
) -> Pulse:
    """Build an analytic pulse from exactly two of peak, duration and ΔV.

    Args:
        shape: ``"half_sine"``, ``"triangle"`` or ``"trapezoid"``.
        peak_g: peak acceleration [g] (g = 9.80665 m/s²), in (0, 100].
        duration: pulse duration [s], in [0.001, 1].
        delta_v: velocity change [m/s], in (0, 30]. The third quantity, derived from the
            two given, must be within its range too (:data:`~.limits.PULSE_LIMITS`).
        **shape_params: ``triangle``: ``peak_fraction`` (time of the peak over the
            duration, default 0.5); ``trapezoid``: ``rise_fraction`` and
            ``fall_fraction`` (required, each in [0, 1], sum <= 1; the plateau is the rest).

    Raises:
        ScenarioError: unknown shape or parameter, not exactly two of the three
            specifiers, or a value out of range.
    """
    if shape not in _SHAPES:
        raise ScenarioError(
            f"pulse shape {shape!r} is not known; allowed: {', '.join(sorted(_SHAPES))}"
        )
    owner = f"pulse {shape!r}"
    given = {
        k: v
        for k, v in (("peak_g", peak_g), ("duration", duration), ("delta_v", delta_v))
        if v is not None
    }
    if len(given) != 2:
        raise ScenarioError(
            f"{owner}: give exactly two of peak_g, duration, delta_v; got "
            f"{', '.join(given) if given else 'none'}"
        )
    values = {k: check_number(owner, k, v, PULSE_SPANS[k]) for k, v in given.items()}
    check_physical(owner, **values)
    spec = _SHAPES[shape]
    unknown = sorted(set(shape_params) - set(spec.params))
    if unknown:
        allowed = ", ".join(spec.params) if spec.params else "none"
        raise ScenarioError(
            f"{owner}: unknown parameter(s) {', '.join(unknown)}; allowed: {allowed}"
        )
    params = {**{k: v for k, v in spec.params.items() if v is not None}, **shape_params}
    missing = [k for k in spec.params if k not in params]
    if missing:
        raise ScenarioError(f"{owner}: missing parameter(s) {', '.join(missing)}")
    for key in params:
        params[key] = check_number(owner, key, params[key], FRACTION)
    if shape == "trapezoid" and params["rise_fraction"] + params["fall_fraction"] > 1.0:
        raise ScenarioError(
            f"{owner}: rise_fraction + fall_fraction = "
            f"{params['rise_fraction'] + params['fall_fraction']!r}; allowed: <= 1"
        )
    k = spec.form_factor(params)
    peak = values["peak_g"] * G if "peak_g" in values else None
    if peak is not None and "duration" in values:
        dur = values["duration"]
    elif peak is not None:
        dur = values["delta_v"] / (k * peak)
    else:
        dur = values["duration"]
        peak = values["delta_v"] / (k * dur)
    derived = {"peak_g": peak / G, "duration": dur, "delta_v": k * peak * dur}
    (key,) = set(derived) - set(values)
    given_text = ", ".join(f"{name} = {value:g}" for name, value in values.items())
    check_physical(f"{owner} with {given_text}", **{key: derived[key]})
    return spec.build(peak, dur, params)
