"""Acceptance corridors of the sled acceleration, and the check of a pulse against one."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rearimpact.checks import bad_value
from rearimpact.constants import G
from rearimpact.exceptions import ScenarioError
from rearimpact.pulses.csv_file import read_csv
from rearimpact.pulses.limits import check_series
from rearimpact.pulses.piecewise_linear import PiecewiseLinear
from rearimpact.pulses.pulse import Pulse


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
        check_series(
            where, {"time_s": cols["time"], "lower": cols["lower"], "upper": cols["upper"]}, labels
        )
        crossed = np.flatnonzero(cols["lower"] > cols["upper"])
        if crossed.size:
            i = crossed[0]
            raise ScenarioError(
                f"{where}: {labels[i]}: "
                + bad_value(
                    "lower",
                    float(cols["lower"][i]),
                    f"at most upper = {float(cols['upper'][i])!r}",
                )
            )
        for name, values in cols.items():
            values.flags.writeable = False
            object.__setattr__(self, name, values)

    @classmethod
    def from_csv(cls, path: str | Path, source: str = "") -> Corridor:
        """Load a corridor from a CSV file with columns ``time_s``, ``lower_g``, ``upper_g``.

        Comment lines start with ``#``; ``source`` defaults to the file name.
        """
        cols, labels = read_csv(path, ("time_s", "lower_g", "upper_g"))
        check_series(f"pulse file {path}", cols, labels)
        return cls(cols["time_s"], cols["lower_g"] * G, cols["upper_g"] * G, source or str(path))


def in_corridor(pulse: Pulse, corridor: Corridor, *, step: float = 1e-4) -> bool:
    """Return whether the pulse lies within the corridor over the corridor's time span.

    The pulse is checked at the corridor knots, at its own knots if it is piecewise linear
    (then the check is exact), and every ``step`` [s] across the span.
    """
    t0, t1 = float(corridor.time[0]), float(corridor.time[-1])
    n = max(math.ceil((t1 - t0) / step), 1)
    t = np.union1d(corridor.time, np.linspace(t0, t1, n + 1))
    if isinstance(pulse, PiecewiseLinear):
        knots = pulse.knots.t
        t = np.union1d(t, knots[(knots >= t0) & (knots <= t1)])
    a = pulse.acceleration_array(t)
    lower = np.interp(t, corridor.time, corridor.lower)
    upper = np.interp(t, corridor.time, corridor.upper)
    slack = 1e-9 * G
    return bool(np.all(a >= lower - slack) and np.all(a <= upper + slack))
