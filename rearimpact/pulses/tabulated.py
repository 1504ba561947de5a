"""A pulse given as samples, from arrays or a CSV file: :class:`Tabulated`."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import numpy as np

from rearimpact.constants import G
from rearimpact.exceptions import ScenarioError
from rearimpact.pulses.csv_file import read_csv
from rearimpact.pulses.limits import PULSE_LIMITS, check_peak, check_physical, check_series
from rearimpact.pulses.piecewise_linear import PiecewiseLinear

TIME_UNITS = {"s": 1.0, "ms": 1e-3}
"""Time units a pulse table may state, and their size [s]."""
ACCEL_UNITS = {"g": G, "m/s^2": 1.0, "mm/ms^2": 1000.0}
"""Acceleration units a pulse table may state, and their size [m/s²]."""


@dataclass(frozen=True, eq=False)
class Tabulated(PiecewiseLinear):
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
        check_series(where, {"time_s": time, "accel": accel}, labels)
        if time[0] < 0.0:
            raise ScenarioError(
                f"{where}: first time_s = {float(time[0])!r}; allowed: >= 0 [s] (the pulse "
                "starts at t = 0: shift the table)"
            )
        check_physical(where, duration=float(time[-1]))
        check_peak(where, "accel", accel, labels, "m/s²")
        time.flags.writeable = False
        accel.flags.writeable = False
        object.__setattr__(self, "time", time)
        object.__setattr__(self, "accel", accel)
        check_physical(where, delta_v=self.delta_v)

    @classmethod
    def from_csv(
        cls,
        path: str | Path,
        columns: tuple[str, str] | None = None,
        units: tuple[str, str] | None = None,
    ) -> Tabulated:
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
            read, _ = read_csv(path, tuple(columns))
            return cls(
                read[columns[0]] * TIME_UNITS[time_unit],
                read[columns[1]] * ACCEL_UNITS[accel_unit],
                source=str(path),
            )
        hi_g = PULSE_LIMITS["peak_g"].hi
        columns, labels = read_csv(
            path,
            ("time_s",),
            ("accel_g", "accel_m_s2"),
            {"accel_g": (hi_g, "g"), "accel_m_s2": (hi_g * G, f"m/s² ({hi_g:g} g)")},
        )
        check_series(f"pulse file {path}", columns, labels)
        name = "accel_g" if "accel_g" in columns else "accel_m_s2"
        check_peak(
            f"pulse file {path}", name, columns[name], labels, "g" if name == "accel_g" else "m/s²"
        )
        accel = columns["accel_g"] * G if "accel_g" in columns else columns["accel_m_s2"]
        return cls(columns["time_s"], accel, source=str(path))

    def _knot_values(self) -> tuple[np.ndarray, np.ndarray]:
        return self.time, self.accel
