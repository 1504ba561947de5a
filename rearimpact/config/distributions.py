"""The distribution of a study parameter, as a study file gives it.

A parameter of an ``lhs`` or ``sensitivity`` design (:mod:`rearimpact.config.study`) is
either ``[low, high]`` (uniform) or an inline table naming its distribution::

    "seat.backset" = [0.10, 0.18]                                          # uniform
    "seat.backset" = { distribution = "uniform", bounds = [0.10, 0.18] }   # the same
    "posture.head_level" = { distribution = "normal", mean = 0.77, sd = 0.08,
                             bounds = [0.5, 1.0] }                         # truncated
    "pulse.duration" = { distribution = "triangular", bounds = [0.08, 0.14], mode = 0.1 }

A normal distribution is truncated to ``bounds`` when they are given; without them it is
sampled between its 0.1 % and 99.9 % quantiles (mean ± 3.09 sd), so that the cube corners
of a Morris design (quantile 0 and 1) stay finite. A design draws points in the unit cube
(quantiles); :meth:`Distribution.ppf` maps them to parameter values.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from rearimpact.checks import Span, check_number
from rearimpact.toml_reader import Table, is_number

DISTRIBUTIONS = ("uniform", "normal", "triangular")
UNBOUNDED_TAIL = 1e-3
"""Probability left out at each end of a normal distribution without bounds [-]."""


@dataclass(frozen=True)
class Distribution:
    """A parameter's distribution.

    Attributes:
        kind: ``uniform``, ``normal`` or ``triangular``.
        low: lower bound (-inf for a normal without bounds), in the parameter's unit.
        high: upper bound (+inf for a normal without bounds).
        mean: normal mean (NaN otherwise).
        sd: normal standard deviation (NaN otherwise).
        mode: triangular mode (NaN otherwise).
    """

    kind: str
    low: float
    high: float
    mean: float = math.nan
    sd: float = math.nan
    mode: float = math.nan

    def ppf(self, u: np.ndarray) -> np.ndarray:
        """Return the values at quantiles ``u`` in [0, 1] (the inverse of the CDF)."""
        u = np.asarray(u, dtype=float)
        if self.kind == "uniform":
            return self.low + u * (self.high - self.low)
        from scipy import stats  # here: scipy.stats takes about 0.3 s to import

        if self.kind == "triangular":
            width = self.high - self.low
            return stats.triang((self.mode - self.low) / width, self.low, width).ppf(u)
        if math.isinf(self.low):
            u = UNBOUNDED_TAIL + u * (1.0 - 2.0 * UNBOUNDED_TAIL)
        a, b = (self.low - self.mean) / self.sd, (self.high - self.mean) / self.sd
        return stats.truncnorm(a, b, self.mean, self.sd).ppf(u)

    def describe(self) -> str:
        """One line for tables and plots, e.g. ``normal(0.77, 0.08) in [0.5, 1]``."""
        bounds = f"[{self.low:g}, {self.high:g}]"
        if self.kind == "normal":
            inside = "" if math.isinf(self.low) else f" in {bounds}"
            return f"normal({self.mean:g}, {self.sd:g}){inside}"
        if self.kind == "triangular":
            return f"triangular {bounds} mode {self.mode:g}"
        return f"uniform {bounds}"


def is_distribution_table(value: Any) -> bool:
    """True for an inline table naming a distribution (a parameter, not a table of keys)."""
    return isinstance(value, dict) and "distribution" in value


def _bounds(table: Table, required: bool) -> tuple[float, float]:
    span = table.raw("bounds") if required else table.raw("bounds", None)
    if span is None:
        return -math.inf, math.inf
    ok = isinstance(span, list) and len(span) == 2 and all(map(is_number, span))
    if not ok or not span[0] < span[1]:
        raise table.fail(
            "bounds",
            span,
            "allowed: [low, high], two finite numbers with "
            "low < high (an empty range varies nothing)",
        )
    return float(span[0]), float(span[1])


def _number(table: Table, key: str, span: Span) -> float:
    """Read the number ``key`` of ``table`` in ``span``, refused naming file and key."""
    value = table.raw(key)
    with table.fields():
        return check_number("distribution", key, value, span)


def read_distribution(table: Table, key: str, spec: Any) -> Distribution:
    """Return the distribution ``spec`` gives for the parameter ``key`` of ``table``.

    Raises:
        ScenarioError: naming the file, the key, the bad value and what is allowed: an
            unknown distribution, an empty range, sd <= 0, a mean or mode outside the bounds.
    """
    if isinstance(spec, list):
        ok = len(spec) == 2 and all(map(is_number, spec)) and spec[0] < spec[1]
        if not ok:
            raise table.fail(
                key,
                spec,
                "allowed: [low, high], two finite numbers with "
                "low < high (an empty range varies nothing), or a table "
                f"with distribution = one of {', '.join(DISTRIBUTIONS)}",
            )
        return Distribution("uniform", float(spec[0]), float(spec[1]))
    if not is_distribution_table(spec):
        raise table.fail(
            key,
            spec,
            "allowed: [low, high] or a table with distribution = "
            f"one of {', '.join(DISTRIBUTIONS)}",
        )
    sub = Table(table.path, table.key(key), spec)
    kind = sub.string("distribution", choices=DISTRIBUTIONS)
    low, high = _bounds(sub, required=kind != "normal")
    if kind == "uniform":
        out = Distribution(kind, low, high)
    elif kind == "triangular":
        out = Distribution(kind, low, high, mode=_number(sub, "mode", Span(low, high)))
    else:
        mean = _number(sub, "mean", Span(low, high))
        out = Distribution(kind, low, high, mean, _number(sub, "sd", Span(0.0, lo_open=True)))
    sub.done()
    return out
