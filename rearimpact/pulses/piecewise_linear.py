"""Pulses linear between knots, integrated exactly: :class:`PiecewiseLinear`.

The base of :class:`~rearimpact.pulses.analytic.Triangle`,
:class:`~rearimpact.pulses.analytic.Trapezoid` and
:class:`~rearimpact.pulses.tabulated.Tabulated`: a subclass gives its knots, this class the
acceleration, the velocity (piecewise quadratic) and the displacement (piecewise cubic).
"""

from __future__ import annotations

from abc import abstractmethod
from bisect import bisect_right
from functools import cached_property
from typing import NamedTuple

import numpy as np

from rearimpact.pulses.pulse import Pulse, as_output


class Knots(NamedTuple):
    """The knots of a piecewise-linear pulse and the exact integrals at them.

    ``t`` [s], ``a`` [m/s²], ``v`` [m/s] and ``x`` [m] at each knot, ``slope`` [m/s³] of
    each segment, and ``t``, ``a`` and ``slope`` as lists for the scalar evaluation.
    """

    t: np.ndarray
    a: np.ndarray
    v: np.ndarray
    x: np.ndarray
    slope: np.ndarray
    t_list: list[float]
    a_list: list[float]
    slope_list: list[float]


def _integrate_knots(t: np.ndarray, a: np.ndarray) -> Knots:
    h = np.diff(t)
    slope = np.diff(a) / h
    v = np.concatenate(([0.0], np.cumsum(0.5 * h * (a[:-1] + a[1:]))))
    dx = v[:-1] * h + 0.5 * a[:-1] * h**2 + slope * h**3 / 6.0
    x = np.concatenate(([0.0], np.cumsum(dx)))
    return Knots(t, a, v, x, slope, t.tolist(), a.tolist(), slope.tolist())


class PiecewiseLinear(Pulse):
    """A pulse linear between knots (t_i, a_i), zero before t_0 and after t_n.

    Velocity (piecewise quadratic) and displacement (piecewise cubic) are exact.
    """

    @abstractmethod
    def _knot_values(self) -> tuple[np.ndarray, np.ndarray]:
        """Return knot times [s] (strictly increasing, first >= 0) and accelerations [m/s²]."""

    @cached_property
    def knots(self) -> Knots:
        """The knots of :meth:`_knot_values` and the integrals at them (computed once)."""
        return _integrate_knots(*self._knot_values())

    @property
    def duration(self) -> float:
        """Time of the last knot [s]."""
        return self.knots.t_list[-1]

    @property
    def delta_v(self) -> float:
        """Exact integral of the acceleration [m/s]."""
        return float(self.knots.v[-1])

    @property
    def peak(self) -> float:
        """Largest knot acceleration [m/s²]."""
        return float(self.knots.a.max())

    @property
    def extreme(self) -> float:
        """Knot acceleration of largest magnitude, with its sign [m/s²]."""
        a = self.knots.a
        return float(a[np.argmax(np.abs(a))])

    def acceleration(self, t: float) -> float:
        """Return the vehicle acceleration [m/s²] at time ``t`` [s]."""
        k = self.knots
        times = k.t_list
        if t < times[0] or t > times[-1]:
            return 0.0
        i = bisect_right(times, t) - 1
        if i == len(times) - 1:
            return k.a_list[-1]
        return k.a_list[i] + k.slope_list[i] * (t - times[i])

    def _segments(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        k = self.knots
        i = np.clip(np.searchsorted(k.t, t, side="right") - 1, 0, len(k.t) - 2)
        tau = t - k.t[i]
        return i, tau, t < k.t[0], t > k.t[-1]

    def acceleration_array(self, t: np.ndarray) -> np.ndarray:
        """Return the vehicle acceleration [m/s²] at each time of ``t`` [s]."""
        t = np.asarray(t, dtype=float)
        k = self.knots
        i, tau, before, after = self._segments(t)
        return np.where(before | after, 0.0, k.a[i] + k.slope[i] * tau)

    def velocity(self, t: float | np.ndarray) -> float | np.ndarray:
        """Return the vehicle velocity [m/s] (exact)."""
        t = np.asarray(t, dtype=float)
        k = self.knots
        i, tau, before, _ = self._segments(np.minimum(t, k.t[-1]))
        v = k.v[i] + k.a[i] * tau + 0.5 * k.slope[i] * tau**2
        return as_output(np.where(before, 0.0, v))

    def displacement(self, t: float | np.ndarray) -> float | np.ndarray:
        """Return the vehicle displacement [m] (exact); after the pulse it grows at ΔV."""
        t = np.asarray(t, dtype=float)
        k = self.knots
        i, tau, before, _ = self._segments(np.minimum(t, k.t[-1]))
        x = k.x[i] + k.v[i] * tau + 0.5 * k.a[i] * tau**2 + k.slope[i] * tau**3 / 6.0
        x = x + k.v[-1] * np.maximum(t - k.t[-1], 0.0)
        return as_output(np.where(before, 0.0, x))
