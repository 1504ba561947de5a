"""Sled (vehicle) acceleration pulses of a rear impact.

A pulse is the acceleration ``a(t)`` [m/s²] of the vehicle frame B1 along +x (forward: a
rear impact pushes the struck car forward). It is zero for ``t < 0`` and after
:attr:`Pulse.duration`. Every pulse gives its velocity change :attr:`Pulse.delta_v` exactly
and the vehicle's velocity and displacement in closed form, so that the simulator can add
the sled motion back to occupant motion relative to B1.

Shapes: :class:`HalfSine`, :class:`Triangle`, :class:`Trapezoid` (piecewise linear) and
:class:`Tabulated` (linear interpolation of samples, from arrays or a CSV file).
:func:`make_pulse` builds an analytic shape from any two of peak [g], duration [s] and
ΔV [m/s].

Physical ranges (:data:`PULSE_LIMITS`), checked for every pulse on the values given and
on the ones derived from them (a ΔV and a peak give the duration):

- peak acceleration: 0 < peak <= 100 g. Vehicle crash pulses, rear and frontal, peak
  below about 50 g; beyond 100 g the occupant model (joint and contact laws fitted to
  4-10 g sled tests) is far outside anything it represents. A tabulated pulse may dip
  below zero (rebound, ringing of a measured sled pulse); its largest magnitude is
  bounded.
- duration: 1 ms <= duration <= 1 s. Crash pulses last 50-200 ms; a pulse under 1 ms is
  a blow the 0.1-0.4 ms integrator steps do not resolve, one over 1 s is braking, not an
  impact.
- ΔV: 0 < ΔV <= 30 m/s (108 km/h), along +x. Rear-impact ΔV rarely exceeds 15 m/s;
  30 m/s covers any survivable car crash. A tabulated pulse whose net ΔV is negative
  decelerates the vehicle, a frontal impact: the model has no restraint in front of the
  occupant (no steering wheel, dashboard or shoulder belt, only a lap belt), so it is
  refused (ΔV = 0, an all-zero table, is allowed).

Standard whiplash sled pulses (:func:`euroncap_low`, :func:`euroncap_medium`,
:func:`euroncap_high`) come with a corridor (lower and upper acceleration bounds versus
time) and :func:`in_corridor` checks a pulse against one. Several of their numbers could
not be confirmed from a published source; see each function.
"""

from __future__ import annotations

import csv
import math
from abc import ABC, abstractmethod
from bisect import bisect_right
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import ClassVar, NamedTuple

import numpy as np

from rearimpact.checks import Span, check_fields, check_number
from rearimpact.constants import G
from rearimpact.exceptions import ScenarioError
from rearimpact.toml_reader import BOM, is_file, printable, show

KMH = 1.0 / 3.6  # one km/h [m/s]
DATA_DIR = Path(__file__).resolve().parents[1] / "data" / "pulses"


class Limit(NamedTuple):
    """Allowed values of a pulse quantity: ``lo <= x <= hi`` (``lo < x`` if ``lo_open``)."""

    lo: float
    hi: float
    unit: str
    lo_open: bool = False

    def span(self, closed: bool = False) -> str:
        """The interval as text, e.g. ``(0, 100] g`` (``[0, 100] g`` if ``closed``)."""
        left = "(" if self.lo_open and not closed else "["
        return f"{left}{self.lo:g}, {self.hi:g}] {self.unit}"


PULSE_LIMITS: dict[str, Limit] = {
    "peak_g": Limit(0.0, 100.0, "g", lo_open=True),
    "duration": Limit(1e-3, 1.0, "s"),
    "delta_v": Limit(0.0, 30.0, "m/s", lo_open=True),
}
"""Physical range of each pulse quantity (see the module docstring for why)."""
PULSE_SPANS = {key: Span(lim.lo, lim.hi, lim.unit, lo_open=lim.lo_open)
               for key, lim in PULSE_LIMITS.items()}
""":data:`PULSE_LIMITS` as the spans :func:`make_pulse` checks the two given quantities in."""
MIN_TIME_STEP = 1e-6
"""Smallest step between the times of a sampled pulse or corridor [s]."""
TIME_STEP_FLOOR = MIN_TIME_STEP * (1.0 - 1e-6)
"""The step the check compares with [s]: :data:`MIN_TIME_STEP` less the rounding of times
written in decimal (``4e-06 - 3e-06`` is 9.999999999999997e-07 in binary)."""


def _check_physical(owner: str, **values: float) -> None:
    """Raise unless each of peak_g [g], duration [s], delta_v [m/s] given is within its limit.

    The lower ends are closed here: a derived quantity (or a tabulated pulse) may be zero.
    """
    for key, value in values.items():
        limit = PULSE_LIMITS[key]
        if not (math.isfinite(value) and limit.lo <= value <= limit.hi):
            frontal = (" (a net deceleration: a frontal impact, which the model does not cover)"
                       if key == "delta_v" and value < 0 else "")
            raise ScenarioError(
                f"{owner}: {key} = {value:.4g} {limit.unit} is not allowed{frontal}; "
                f"allowed: {limit.span(closed=True)}"
            )


PEAK = Span(0.0, lo_open=True, unit="m/s²")
"""Allowed peak acceleration of an analytic pulse (its g range is :data:`PULSE_LIMITS`)."""
LENGTH = Span(0.0, lo_open=True, unit="s")
"""Allowed length of an analytic pulse (its physical range is :data:`PULSE_LIMITS`)."""
PHASE = Span(0.0, unit="s")
"""Allowed length of one phase of a trapezoid (rise, plateau or fall)."""
FRACTION = Span(0.0, 1.0)
"""Allowed shape fraction (peak, rise or fall) of the pulse length [-]."""


def _as_output(result: np.ndarray) -> float | np.ndarray:
    return float(result) if result.ndim == 0 else result


@dataclass(frozen=True)
class Pulse(ABC):
    """Vehicle acceleration along +x [m/s²], zero before ``t = 0`` and after the pulse ends."""

    shape: ClassVar[str]

    @property
    @abstractmethod
    def duration(self) -> float:
        """Time [s] after which the acceleration is zero."""

    @property
    @abstractmethod
    def delta_v(self) -> float:
        """Velocity change of the vehicle over the whole pulse [m/s] (exact)."""

    @property
    @abstractmethod
    def peak(self) -> float:
        """Largest acceleration of the pulse [m/s²]."""

    @property
    def extreme(self) -> float:
        """Signed acceleration of largest magnitude [m/s²] (negative: the vehicle slows)."""
        return self.peak

    @abstractmethod
    def acceleration(self, t: float) -> float:
        """Return the vehicle acceleration [m/s²] at time ``t`` [s] (scalar, fast)."""

    @abstractmethod
    def acceleration_array(self, t: np.ndarray) -> np.ndarray:
        """Return the vehicle acceleration [m/s²] at each time of ``t`` [s]."""

    @abstractmethod
    def velocity(self, t: float | np.ndarray) -> float | np.ndarray:
        """Return the vehicle velocity [m/s] at ``t`` [s], starting from rest at ``t = 0``."""

    @abstractmethod
    def displacement(self, t: float | np.ndarray) -> float | np.ndarray:
        """Return the vehicle displacement [m] along +x at ``t`` [s], zero at ``t = 0``."""

    def describe(self) -> str:
        """Return one line: shape, signed peak [g], duration [ms] and ΔV [m/s] and [km/h]."""
        dv = self.delta_v
        return (
            f"{self.shape}: peak {self.extreme / G:.2f} g, duration {self.duration * 1e3:.1f} ms, "
            f"delta-V {dv:.2f} m/s ({dv / KMH:.1f} km/h)"
        )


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
        _check_physical("HalfSine", peak_g=self.peak / G, duration=self.duration,
                        delta_v=self.delta_v)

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
        return _as_output(self.peak_accel * big_t / np.pi * (1.0 - np.cos(np.pi * tau / big_t)))

    def displacement(self, t: float | np.ndarray) -> float | np.ndarray:
        """Return the vehicle displacement [m]; after the pulse it grows at ΔV."""
        big_t = self.pulse_duration
        t = np.asarray(t, dtype=float)
        tau = np.clip(t, 0.0, big_t)
        w = np.pi / big_t
        inside = self.peak_accel / w * (tau - np.sin(w * tau) / w)
        return _as_output(inside + self.delta_v * np.maximum(t - big_t, 0.0))


class _Knots(NamedTuple):
    t: np.ndarray
    a: np.ndarray
    v: np.ndarray
    x: np.ndarray
    slope: np.ndarray
    t_list: list[float]
    a_list: list[float]
    slope_list: list[float]


def _integrate_knots(t: np.ndarray, a: np.ndarray) -> _Knots:
    h = np.diff(t)
    slope = np.diff(a) / h
    v = np.concatenate(([0.0], np.cumsum(0.5 * h * (a[:-1] + a[1:]))))
    dx = v[:-1] * h + 0.5 * a[:-1] * h**2 + slope * h**3 / 6.0
    x = np.concatenate(([0.0], np.cumsum(dx)))
    return _Knots(t, a, v, x, slope, t.tolist(), a.tolist(), slope.tolist())


class _PiecewiseLinear(Pulse):
    """A pulse linear between knots (t_i, a_i), zero before t_0 and after t_n.

    Velocity (piecewise quadratic) and displacement (piecewise cubic) are exact.
    """

    @abstractmethod
    def _knot_values(self) -> tuple[np.ndarray, np.ndarray]:
        """Return knot times [s] (strictly increasing, first >= 0) and accelerations [m/s²]."""

    @cached_property
    def _knots(self) -> _Knots:
        return _integrate_knots(*self._knot_values())

    @property
    def duration(self) -> float:
        """Time of the last knot [s]."""
        return self._knots.t_list[-1]

    @property
    def delta_v(self) -> float:
        """Exact integral of the acceleration [m/s]."""
        return float(self._knots.v[-1])

    @property
    def peak(self) -> float:
        """Largest knot acceleration [m/s²]."""
        return float(self._knots.a.max())

    @property
    def extreme(self) -> float:
        """Knot acceleration of largest magnitude, with its sign [m/s²]."""
        a = self._knots.a
        return float(a[np.argmax(np.abs(a))])

    def acceleration(self, t: float) -> float:
        """Return the vehicle acceleration [m/s²] at time ``t`` [s]."""
        k = self._knots
        times = k.t_list
        if t < times[0] or t > times[-1]:
            return 0.0
        i = bisect_right(times, t) - 1
        if i == len(times) - 1:
            return k.a_list[-1]
        return k.a_list[i] + k.slope_list[i] * (t - times[i])

    def _segments(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        k = self._knots
        i = np.clip(np.searchsorted(k.t, t, side="right") - 1, 0, len(k.t) - 2)
        tau = t - k.t[i]
        return i, tau, t < k.t[0], t > k.t[-1]

    def acceleration_array(self, t: np.ndarray) -> np.ndarray:
        """Return the vehicle acceleration [m/s²] at each time of ``t`` [s]."""
        t = np.asarray(t, dtype=float)
        k = self._knots
        i, tau, before, after = self._segments(t)
        return np.where(before | after, 0.0, k.a[i] + k.slope[i] * tau)

    def velocity(self, t: float | np.ndarray) -> float | np.ndarray:
        """Return the vehicle velocity [m/s] (exact)."""
        t = np.asarray(t, dtype=float)
        k = self._knots
        i, tau, before, _ = self._segments(np.minimum(t, k.t[-1]))
        v = k.v[i] + k.a[i] * tau + 0.5 * k.slope[i] * tau**2
        return _as_output(np.where(before, 0.0, v))

    def displacement(self, t: float | np.ndarray) -> float | np.ndarray:
        """Return the vehicle displacement [m] (exact); after the pulse it grows at ΔV."""
        t = np.asarray(t, dtype=float)
        k = self._knots
        i, tau, before, _ = self._segments(np.minimum(t, k.t[-1]))
        x = k.x[i] + k.v[i] * tau + 0.5 * k.a[i] * tau**2 + k.slope[i] * tau**3 / 6.0
        x = x + k.v[-1] * np.maximum(t - k.t[-1], 0.0)
        return _as_output(np.where(before, 0.0, x))


@dataclass(frozen=True)
class Triangle(_PiecewiseLinear):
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
        check_fields(self, "Triangle", {"peak_accel": PEAK, "pulse_duration": LENGTH,
                                        "peak_fraction": FRACTION})
        _check_physical("Triangle", peak_g=self.peak_accel / G, duration=self.pulse_duration)
        _check_physical("Triangle", delta_v=self.delta_v)

    def _knot_values(self) -> tuple[np.ndarray, np.ndarray]:
        big_t, a, f = self.pulse_duration, self.peak_accel, self.peak_fraction
        if f == 0.0:
            return np.array([0.0, big_t]), np.array([a, 0.0])
        if f == 1.0:
            return np.array([0.0, big_t]), np.array([0.0, a])
        return np.array([0.0, f * big_t, big_t]), np.array([0.0, a, 0.0])


@dataclass(frozen=True)
class Trapezoid(_PiecewiseLinear):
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
        check_fields(self, "Trapezoid", {"peak_accel": PEAK, "rise": PHASE, "plateau": PHASE,
                                         "fall": PHASE})
        if self.rise + self.plateau + self.fall <= 0.0:
            raise ScenarioError(
                "Trapezoid: rise + plateau + fall = 0; allowed: > 0 [s]"
            )
        _check_physical("Trapezoid", peak_g=self.peak_accel / G,
                        duration=self.rise + self.plateau + self.fall)
        _check_physical("Trapezoid", delta_v=self.delta_v)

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


def _check_series(where: str, columns: dict[str, np.ndarray], labels: Sequence[str]) -> None:
    """Check a sampled series: >= 2 rows, finite values, ``time_s`` increasing by >= 1 µs.

    The 1 µs floor (1 MHz sampling; crash data is sampled at 10-100 kHz) keeps the slopes
    between samples finite: 100 g over a denormal time step would overflow.
    """
    time = columns["time_s"]
    if time.ndim != 1 or any(c.shape != time.shape for c in columns.values()):
        shapes = ", ".join(f"{k} {c.shape}" for k, c in columns.items())
        raise ScenarioError(f"{where}: columns must be 1-D and of equal length; got {shapes}")
    if time.size < 2:
        raise ScenarioError(f"{where}: has {time.size} row(s); at least 2 are needed")
    for name, values in columns.items():
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            i = bad[0]
            raise ScenarioError(
                f"{where}: {labels[i]}: {name} = {float(values[i])!r} is not a finite number"
            )
    steps = np.flatnonzero(~(np.diff(time) >= TIME_STEP_FLOOR))
    if steps.size:
        i = steps[0] + 1
        raise ScenarioError(_step_message(f"{where}: {labels[i]}", float(time[i]),
                                          float(time[i - 1])))


def _check_peak(
    where: str, name: str, values: np.ndarray, labels: Sequence[str], unit: str
) -> None:
    """Raise unless every sample's magnitude is within the peak limit (``unit``: g or m/s²)."""
    hi_g = PULSE_LIMITS["peak_g"].hi
    hi = hi_g if unit == "g" else hi_g * G
    bad = np.flatnonzero(np.abs(values) > hi)
    if bad.size:
        i = bad[0]
        in_g = "" if unit == "g" else f" ({hi_g:g} g)"
        raise ScenarioError(
            f"{where}: {labels[i]}: {name} = {float(values[i])!r}; allowed: "
            f"a magnitude <= {hi:g} {unit}{in_g}"
        )


def _read_csv(
    path: str | Path, required: tuple[str, ...], one_of: tuple[str, ...] = (),
    peaks: dict[str, tuple[float, str]] | None = None,
) -> tuple[dict[str, np.ndarray], list[str]]:
    """Read numeric columns of a CSV file with a header row; lines starting '#' are comments.

    The file is UTF-8 (a byte-order mark is accepted); each line is one row (a quoted
    field does not span lines); a field holds at most :func:`csv.field_size_limit`
    characters (131 072). The file is read a line at a time and each row is checked as it
    is read (a number in each column, finite, ``time_s`` rising by :data:`MIN_TIME_STEP`,
    the magnitude limits of ``peaks``), so a bad line is reported without reading on.

    Args:
        path: the file.
        required: the columns it must have.
        one_of: columns of which it must have exactly one (none: no such rule).
        peaks: for some columns, the largest magnitude allowed and its unit.

    Returns:
        The columns in ``required`` and the single present column of ``one_of`` (if
        given), and a "line N" label per data row. Other columns are ignored.
    """
    path = Path(path)
    if not is_file(path):
        raise ScenarioError(f"pulse file {printable(path)}: does not exist or is not a file")
    try:
        with path.open("rb") as handle:
            return _read_rows(path, handle, required, one_of, peaks or {})
    except OSError as exc:
        raise ScenarioError(f"pulse file {path}: cannot read ({exc.strerror or exc})") from None


def _read_rows(path: Path, handle, required: tuple[str, ...], one_of: tuple[str, ...],
               peaks: dict[str, tuple[float, str]]) -> tuple[dict[str, np.ndarray], list[str]]:
    """The body of :func:`_read_csv`, on an open binary file."""
    names: list[str] = []
    index: dict[str, int] = {}
    values: dict[str, list[float]] = {}
    labels: list[str] = []
    for n, line in _lines(path, handle):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        try:
            row = next(csv.reader([line]))
        except csv.Error as exc:
            raise ScenarioError(f"pulse file {path}: line {n}: not a CSV row ({exc})") from None
        if not names:
            names, index = _header(path, row, required, one_of)
            values = {name: [] for name in names}
            continue
        for name in names:
            col = index[name]
            cell = row[col].strip() if col < len(row) else ""
            try:
                number = float(cell)
            except ValueError:
                raise ScenarioError(
                    f"pulse file {path}: line {n}: column {name} = {show(cell)} is not a number"
                ) from None
            _check_cell(f"pulse file {path}: line {n}", name, number, values[name], peaks)
            values[name].append(number)
        labels.append(f"line {n}")
    if not names:
        raise ScenarioError(
            f"pulse file {path}: has no header row; expected columns {required + one_of}"
        )
    return {name: np.array(v, dtype=float) for name, v in values.items()}, labels


def _lines(path: Path, handle) -> Iterator[tuple[int, str]]:
    """Yield the numbered text lines of a binary file.

    LF, CR LF or a lone CR ends a line; a leading byte-order mark is dropped.

    Raises:
        ScenarioError: a line is not UTF-8, naming it and the byte.
    """
    n = 0
    for raw in handle:
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError as exc:
            line = n + 1 + raw.count(b"\r", 0, exc.start)
            raise ScenarioError(f"{path}: line {line}: byte 0x{raw[exc.start]:02x} is not "
                                "UTF-8 text; allowed: a UTF-8 file") from None
        if n == 0:
            text = text.removeprefix(BOM)
        for part in text.replace("\r\n", "\n").split("\r"):
            if part:
                n += 1
                yield n, part


def _header(path: Path, row: list[str], required: tuple[str, ...],
            one_of: tuple[str, ...]) -> tuple[list[str], dict[str, int]]:
    """Return the columns read and their positions in the header ``row``, or raise."""
    header = [name.strip() for name in row]
    allowed = ", ".join(required) + (f" and one of {', '.join(one_of)}" if one_of else "")
    missing = [name for name in required if name not in header]
    present = [name for name in one_of if name in header]
    if missing or (one_of and len(present) != 1):
        raise ScenarioError(
            f"pulse file {path}: header has columns {show(header)}; it needs {allowed}"
        )
    names = list(required) + present
    return names, {name: header.index(name) for name in names}


def _check_cell(where: str, name: str, value: float, before: list[float],
                peaks: dict[str, tuple[float, str]]) -> None:
    """Check one cell as it is read: the rules of :func:`_check_series` and :func:`_check_peak`."""
    if not math.isfinite(value):
        raise ScenarioError(f"{where}: {name} = {value!r} is not a finite number")
    if name == "time_s" and before and not value - before[-1] >= TIME_STEP_FLOOR:
        raise ScenarioError(_step_message(where, value, before[-1]))
    if name in peaks and abs(value) > peaks[name][0]:
        limit, unit = peaks[name]
        raise ScenarioError(f"{where}: {name} = {value!r}; allowed: a "
                            f"magnitude <= {limit:g} {unit}")


def _step_message(where: str, time: float, previous: float) -> str:
    return (f"{where}: time_s = {time!r} is not greater than the previous time "
            f"{previous!r} by {MIN_TIME_STEP:g} s or more; allowed: strictly increasing "
            f"times, at least {MIN_TIME_STEP:g} s apart")


TIME_UNITS = {"s": 1.0, "ms": 1e-3}
"""Time units a pulse table may state, and their size [s]."""
ACCEL_UNITS = {"g": G, "m/s^2": 1.0, "mm/ms^2": 1000.0}
"""Acceleration units a pulse table may state, and their size [m/s²]."""


@dataclass(frozen=True, eq=False)
class Tabulated(_PiecewiseLinear):
    """Samples of the acceleration, linearly interpolated; zero outside the sampled span.

    Attributes:
        time: (n,) sample times [s], strictly increasing, first >= 0, last <= 1 s, n >= 2.
        accel: (n,) vehicle acceleration at those times [m/s²], each of magnitude <= 100 g;
            the net ΔV must be in [0, 30] m/s (see :data:`PULSE_LIMITS`).
        source: where the samples came from (a file name), used in error messages.
    """

    shape: ClassVar[str] = "tabulated"
    time: np.ndarray
    accel: np.ndarray
    source: str = "arrays"

    def __post_init__(self) -> None:
        time = np.array(self.time, dtype=float)
        accel = np.array(self.accel, dtype=float)
        where = f"pulse table {self.source}"
        labels = [f"index {i}" for i in range(time.size)]
        _check_series(where, {"time_s": time, "accel": accel}, labels)
        if time[0] < 0.0:
            raise ScenarioError(
                f"{where}: first time_s = {float(time[0])!r} is not allowed; the pulse starts at "
                "t >= 0, so shift the table"
            )
        _check_physical(where, duration=float(time[-1]))
        _check_peak(where, "accel", accel, labels, "m/s²")
        time.flags.writeable = False
        accel.flags.writeable = False
        object.__setattr__(self, "time", time)
        object.__setattr__(self, "accel", accel)
        _check_physical(where, delta_v=self.delta_v)

    @classmethod
    def from_csv(cls, path: str | Path, columns: tuple[str, str] | None = None,
                 units: tuple[str, str] | None = None) -> Tabulated:
        """Load a pulse from a CSV file.

        Format: optional comment lines starting with ``#`` (provenance), then a header
        row naming ``time_s`` [s] and exactly one of ``accel_g`` [g] or ``accel_m_s2``
        [m/s²]; one sample per row; other columns are ignored. Times must be strictly
        increasing and start at >= 0; at least 2 rows; the ranges of :data:`PULSE_LIMITS`.

        Args:
            path: the file.
            columns: the time and acceleration column names, for a file whose header
                names them otherwise (a laboratory's file kept unchanged); then ``units``
                gives their units, as the file states them: time one of
                :data:`TIME_UNITS`, acceleration one of :data:`ACCEL_UNITS`.
            units: the units of ``columns``.
        """
        if columns is not None:
            time_unit, accel_unit = units
            read, _ = _read_csv(path, tuple(columns))
            return cls(read[columns[0]] * TIME_UNITS[time_unit],
                       read[columns[1]] * ACCEL_UNITS[accel_unit], source=str(path))
        hi_g = PULSE_LIMITS["peak_g"].hi
        columns, labels = _read_csv(path, ("time_s",), ("accel_g", "accel_m_s2"),
                                    {"accel_g": (hi_g, "g"),
                                     "accel_m_s2": (hi_g * G, f"m/s² ({hi_g:g} g)")})
        _check_series(f"pulse file {path}", columns, labels)
        name = "accel_g" if "accel_g" in columns else "accel_m_s2"
        _check_peak(f"pulse file {path}", name, columns[name], labels,
                    "g" if name == "accel_g" else "m/s²")
        accel = columns["accel_g"] * G if "accel_g" in columns else columns["accel_m_s2"]
        return cls(columns["time_s"], accel, source=str(path))

    def _knot_values(self) -> tuple[np.ndarray, np.ndarray]:
        return self.time, self.accel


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
            two given, must be within its range too (:data:`PULSE_LIMITS`).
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
    _check_physical(owner, **values)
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
    _check_physical(f"{owner} with {given_text}", **{key: derived[key]})
    return spec.build(peak, dur, params)


@dataclass(frozen=True, eq=False)
class Corridor:
    """Lower and upper bounds of the sled acceleration versus time.

    Between knots the bounds are linear; outside ``[time[0], time[-1]]`` there is no bound.

    Attributes:
        time: (n,) knot times [s], strictly increasing.
        lower: (n,) lower bound [m/s²].
        upper: (n,) upper bound [m/s²], >= lower.
        source: provenance of the numbers.
    """

    time: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    source: str = ""

    def __post_init__(self) -> None:
        cols = {
            name: np.array(getattr(self, name), dtype=float) for name in ("time", "lower", "upper")
        }
        where = f"corridor {self.source or '(arrays)'}"
        labels = [f"index {i}" for i in range(cols["time"].size)]
        _check_series(
            where, {"time_s": cols["time"], "lower": cols["lower"], "upper": cols["upper"]}, labels
        )
        crossed = np.flatnonzero(cols["lower"] > cols["upper"])
        if crossed.size:
            i = crossed[0]
            raise ScenarioError(
                f"{where}: {labels[i]}: lower {float(cols['lower'][i])!r} > "
                f"upper {float(cols['upper'][i])!r}; lower must be <= upper"
            )
        for name, values in cols.items():
            values.flags.writeable = False
            object.__setattr__(self, name, values)

    @classmethod
    def from_csv(cls, path: str | Path, source: str = "") -> Corridor:
        """Load a corridor from a CSV file with columns ``time_s``, ``lower_g``, ``upper_g``.

        Comment lines start with ``#``; ``source`` defaults to the file name.
        """
        cols, labels = _read_csv(path, ("time_s", "lower_g", "upper_g"))
        _check_series(f"pulse file {path}", cols, labels)
        return cls(cols["time_s"], cols["lower_g"] * G, cols["upper_g"] * G, source or str(path))


def in_corridor(pulse: Pulse, corridor: Corridor, *, step: float = 1e-4) -> bool:
    """Return whether the pulse lies within the corridor over the corridor's time span.

    The pulse is checked at the corridor knots, at its own knots if it is piecewise linear
    (then the check is exact), and every ``step`` [s] across the span.
    """
    t0, t1 = float(corridor.time[0]), float(corridor.time[-1])
    n = max(math.ceil((t1 - t0) / step), 1)
    t = np.union1d(corridor.time, np.linspace(t0, t1, n + 1))
    if isinstance(pulse, _PiecewiseLinear):
        knots = pulse._knots.t
        t = np.union1d(t, knots[(knots >= t0) & (knots <= t1)])
    a = pulse.acceleration_array(t)
    lower = np.interp(t, corridor.time, corridor.lower)
    upper = np.interp(t, corridor.time, corridor.upper)
    slack = 1e-9 * G
    return bool(np.all(a >= lower - slack) and np.all(a <= upper + slack))


@dataclass(frozen=True)
class StandardPulse:
    """A named test pulse: nominal shape, acceptance corridor and required ΔV.

    Attributes:
        name: registry name, e.g. ``"euroncap_medium"``.
        nominal: the nominal pulse used in simulations.
        corridor: acceptance corridor of the sled acceleration.
        delta_v: required velocity change [m/s].
        delta_v_tolerance: accepted deviation of ΔV [m/s].
        source: references and which numbers are unconfirmed.
    """

    name: str
    nominal: Pulse
    corridor: Corridor = field(compare=False)
    delta_v: float
    delta_v_tolerance: float
    source: str


_SOURCES = (
    "Euro NCAP, The Dynamic Assessment of Car Seats for Neck Injury Protection, Testing "
    "Protocol v3.2 (2014) [not read: text not found]; pulse definition history in Euro NCAP "
    "GTR7-06-08 'Medium Severity Whiplash Pulse' (2011, UNECE GTR7 informal group); "
    "16 km/h (IIHS, Euro NCAP) and 24 km/h (Euro NCAP) severities per the Traffic Injury "
    "Prevention sled study indexed at wbldb.lievers.net/10338982."
)


def _standard(name: str, nominal: Pulse, delta_v: float, note: str) -> StandardPulse:
    corridor = Corridor.from_csv(DATA_DIR / f"{name}_corridor.csv")
    return StandardPulse(name, nominal, corridor, delta_v, 1.0 * KMH, f"{note} {_SOURCES}")


def euroncap_low() -> StandardPulse:
    """Euro NCAP low-severity whiplash pulse.

    Nominal: trapezoid, ΔV 16 km/h (unconfirmed for this pulse), mean acceleration 4.5 g
    (unconfirmed), plateau 6 g (unconfirmed) with rise and fall each 1/4 of the duration
    (unconfirmed): duration 100.7 ms. ΔV tolerance ±1 km/h (unconfirmed). Corridor:
    provisional, constructed as the nominal ±1 g with ±3 ms timing slack, not the
    published one (unconfirmed).
    """
    nominal = make_pulse(
        "trapezoid", peak_g=6.0, delta_v=16.0 * KMH, rise_fraction=0.25, fall_fraction=0.25
    )
    return _standard(
        "euroncap_low",
        nominal,
        16.0 * KMH,
        "Nominal shape, peak, ΔV tolerance and corridor unconfirmed.",
    )


def euroncap_medium() -> StandardPulse:
    """Euro NCAP medium-severity pulse (= IIHS / RCAR-IIWPG 16 km/h seat test).

    Nominal: triangle, ΔV 16 km/h, peak 10 g (the "16 km/h 10 g pulse" of GTR7-06-14),
    giving a duration of 90.6 ms and a mean of 5 g. Peak at mid-duration (unconfirmed:
    the IIWPG definition has gates at the start, peak and end whose times were not found).
    ΔV tolerance ±1 km/h (unconfirmed). Corridor: provisional, constructed as the nominal
    ±1 g with ±3 ms timing slack, not the published one (unconfirmed).
    """
    nominal = make_pulse("triangle", peak_g=10.0, delta_v=16.0 * KMH)
    return _standard(
        "euroncap_medium",
        nominal,
        16.0 * KMH,
        "Peak time, ΔV tolerance and corridor unconfirmed.",
    )


def euroncap_high() -> StandardPulse:
    """Euro NCAP high-severity whiplash pulse.

    Nominal: trapezoid, ΔV 24 km/h, mean acceleration 6.5 g (unconfirmed), rise and fall
    each 1/4 of the duration (unconfirmed): plateau 8.67 g, duration 104.6 ms. ΔV tolerance
    ±1 km/h (unconfirmed). Corridor: provisional, constructed as the nominal ±1 g with
    ±3 ms timing slack, not the published one (unconfirmed).
    """
    dv = 24.0 * KMH
    duration = dv / (6.5 * G)
    nominal = make_pulse(
        "trapezoid", duration=duration, delta_v=dv, rise_fraction=0.25, fall_fraction=0.25
    )
    return _standard(
        "euroncap_high",
        nominal,
        dv,
        "Nominal shape, mean acceleration, ΔV tolerance and corridor unconfirmed.",
    )


STANDARD_PULSES: dict[str, Callable[[], StandardPulse]] = {
    "euroncap_high": euroncap_high,
    "euroncap_low": euroncap_low,
    "euroncap_medium": euroncap_medium,
}


def standard_pulse(name: str) -> StandardPulse:
    """Return the standard pulse registered under ``name``.

    Raises:
        ScenarioError: unknown name; the message lists the known ones.
    """
    if name not in STANDARD_PULSES:
        raise ScenarioError(
            f"standard pulse {name!r} is not known; allowed: {', '.join(STANDARD_PULSES)}"
        )
    return STANDARD_PULSES[name]()
