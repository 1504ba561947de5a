"""Physical limits of a pulse, and the checks of its values and of sampled series.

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

A sampled series (a pulse table, a corridor) has at least two rows of finite numbers
whose times rise by at least :data:`MIN_TIME_STEP` (:func:`check_series`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from rearimpact.checks import Span
from rearimpact.constants import G
from rearimpact.exceptions import ScenarioError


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
PULSE_SPANS = {
    key: Span(lim.lo, lim.hi, lim.unit, lo_open=lim.lo_open) for key, lim in PULSE_LIMITS.items()
}
""":data:`PULSE_LIMITS` as the spans :func:`~rearimpact.pulses.analytic.make_pulse` checks the
two given quantities in."""
MIN_TIME_STEP = 1e-6
"""Smallest step between the times of a sampled pulse or corridor [s]."""
TIME_STEP_FLOOR = MIN_TIME_STEP * (1.0 - 1e-6)
"""The step the check compares with [s]: :data:`MIN_TIME_STEP` less the rounding of times
written in decimal (``4e-06 - 3e-06`` is 9.999999999999997e-07 in binary)."""


def check_physical(owner: str, **values: float) -> None:
    """Raise unless each of peak_g [g], duration [s], delta_v [m/s] given is within its limit.

    The lower ends are closed here: a derived quantity (or a tabulated pulse) may be zero.
    """
    for key, value in values.items():
        limit = PULSE_LIMITS[key]
        if not (math.isfinite(value) and limit.lo <= value <= limit.hi):
            frontal = (
                " (a net deceleration: a frontal impact, which the model does not cover)"
                if key == "delta_v" and value < 0
                else ""
            )
            raise ScenarioError(
                f"{owner}: {key} = {value:.4g} {limit.unit}{frontal}; "
                f"allowed: {limit.span(closed=True)}"
            )


def check_series(where: str, columns: dict[str, np.ndarray], labels: Sequence[str]) -> None:
    """Check a sampled series: >= 2 rows, finite values, ``time_s`` increasing by >= 1 µs.

    The 1 µs floor (1 MHz sampling; crash data is sampled at 10-100 kHz) keeps the slopes
    between samples finite: 100 g over a denormal time step would overflow.
    """
    time = columns["time_s"]
    if time.ndim != 1 or any(c.shape != time.shape for c in columns.values()):
        shapes = ", ".join(f"{k} {c.shape}" for k, c in columns.items())
        raise ScenarioError(
            f"{where}: column shapes = {shapes}; allowed: 1-D columns of equal length"
        )
    if time.size < 2:
        raise ScenarioError(f"{where}: has {time.size} row(s); allowed: at least 2 rows")
    for name, values in columns.items():
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            i = bad[0]
            raise ScenarioError(
                f"{where}: {labels[i]}: {name} = {float(values[i])!r}; allowed: a finite number"
            )
    steps = np.flatnonzero(~(np.diff(time) >= TIME_STEP_FLOOR))
    if steps.size:
        i = steps[0] + 1
        raise ScenarioError(
            _step_message(f"{where}: {labels[i]}", float(time[i]), float(time[i - 1]))
        )


def check_peak(where: str, name: str, values: np.ndarray, labels: Sequence[str], unit: str) -> None:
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


def check_cell(
    where: str, name: str, value: float, before: list[float], peaks: dict[str, tuple[float, str]]
) -> None:
    """Check one cell as it is read: the rules of :func:`check_series` and :func:`check_peak`."""
    if not math.isfinite(value):
        raise ScenarioError(f"{where}: {name} = {value!r}; allowed: a finite number")
    if name == "time_s" and before and not value - before[-1] >= TIME_STEP_FLOOR:
        raise ScenarioError(_step_message(where, value, before[-1]))
    if name in peaks and abs(value) > peaks[name][0]:
        limit, unit = peaks[name]
        raise ScenarioError(
            f"{where}: {name} = {value!r}; allowed: a magnitude <= {limit:g} {unit}"
        )


def _step_message(where: str, time: float, previous: float) -> str:
    return (
        f"{where}: time_s = {time!r} is not greater than the previous time "
        f"{previous!r} by {MIN_TIME_STEP:g} s or more; allowed: strictly increasing "
        f"times, at least {MIN_TIME_STEP:g} s apart"
    )
