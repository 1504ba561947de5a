"""Comparison of model channels with digitised experimental curves (Figs 6-11).

The experimental curves of Viano (1992), which Huang (1998) compares against in
Figs 6-11, are not public in digital form. A user who digitises one drops a CSV file into
``data/validation/``::

    # source: Viano 1992, SAE 922521
    # figure: Huang 1998 Fig 7
    # scenario: viano_22deg
    # channel: chest_rotation_deg
    # units: deg
    # digitiser: name, tool and date
    time_s,value
    0.000,0.0
    ...

and each curve is scored against the model: the ISO/TS 18571 objective rating
(:func:`rearimpact.validation.scoring.iso18571_rating`; ``None`` without the optional
``objective-rating-metrics``), and the errors of the peak value and of its time.
Experiments with corridors and a scenario of their own belong in the validation catalogue
instead (:mod:`rearimpact.validation.experiment`, ``rearimpact validate``).
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rearimpact.exceptions import ChannelError
from rearimpact.toml_reader import decode_text, read_bytes
from rearimpact.validation.scoring import RATING_DT, iso18571_rating

HEADER_KEYS = ("source", "figure", "scenario", "channel", "units", "digitiser")


@dataclass(frozen=True)
class ValidationCurve:
    """A digitised experimental curve and its provenance.

    Attributes:
        path: the CSV file.
        header: the provenance keys of :data:`HEADER_KEYS`.
        time: (n,) increasing times [s].
        value: (n,) values in ``header["units"]``.
    """

    path: Path
    header: dict[str, str]
    time: np.ndarray
    value: np.ndarray

    @property
    def scenario(self) -> str:
        """Scenario name the curve belongs to."""
        return self.header["scenario"]

    @property
    def channel(self) -> str:
        """Model channel it is compared with."""
        return self.header["channel"]


def read_curve(path: Path) -> ValidationCurve:
    """Read and validate one validation CSV (format in the module docstring)."""
    header: dict[str, str] = {}
    lines = decode_text(path, read_bytes(path)).splitlines()
    body_start = 0
    for k, line in enumerate(lines):
        if not line.startswith("#"):
            body_start = k
            break
        key, _, value = line[1:].partition(":")
        header[key.strip()] = value.strip()
    missing = [k for k in HEADER_KEYS if not header.get(k)]
    if missing:
        raise ChannelError(
            f"{path}: header lacks {missing}; every curve needs "
            f"'# key: value' lines for {', '.join(HEADER_KEYS)}"
        )
    reader = csv.reader(lines[body_start:])
    try:
        columns = next(reader, None)
    except csv.Error as exc:
        raise ChannelError(f"{path}: the header row is not CSV ({exc})") from None
    if columns != ["time_s", "value"]:
        raise ChannelError(f"{path}: columns {columns}; expected time_s,value")
    try:
        rows = list(reader)
        data = np.array([[float(a), float(b)] for a, b in rows])
    except (ValueError, csv.Error) as exc:
        raise ChannelError(f"{path}: a row is not two numbers ({exc})") from None
    if len(data) < 2 or not np.all(np.isfinite(data)) or np.any(np.diff(data[:, 0]) <= 0):
        raise ChannelError(f"{path}: needs at least 2 finite rows with strictly increasing time_s")
    return ValidationCurve(path, header, data[:, 0], data[:, 1])


def read_curves(directory: Path) -> list[ValidationCurve]:
    """Read every ``*.csv`` in ``directory`` (none if it does not exist)."""
    return [read_curve(p) for p in sorted(Path(directory).glob("*.csv"))]


@dataclass(frozen=True)
class Comparison:
    """Scores of one model curve against one experimental curve.

    Attributes:
        rating: ISO/TS 18571 overall rating in [0, 1] (1 = identical), ``None`` when the
            optional ``objective-rating-metrics`` package is not installed.
        peak_error: model peak minus experimental peak, in the channel's unit.
        peak_time_error: model time of peak minus experimental time of peak [s].
    """

    rating: float | None
    peak_error: float
    peak_time_error: float


def compare(curve: ValidationCurve, time: np.ndarray, model: np.ndarray) -> Comparison:
    """Score a model channel ``model`` sampled at ``time`` [s] against ``curve``.

    The rating uses the time span both cover.
    """
    start, end = max(curve.time[0], time[0]), min(curve.time[-1], time[-1])
    if end - start < 10 * RATING_DT:
        raise ChannelError(
            f"{curve.path}: overlaps the model run only from {start:.4f} s to "
            f"{end:.4f} s; it needs at least {10 * RATING_DT:.4f} s"
        )
    grid = np.arange(start, end + 0.5 * RATING_DT, RATING_DT)
    exp = np.interp(grid, curve.time, curve.value)
    sim = np.interp(grid, time, model)
    ke, km = int(np.argmax(exp)), int(np.argmax(sim))
    return Comparison(
        iso18571_rating(grid, exp, sim), float(sim[km] - exp[ke]), float(grid[km] - grid[ke])
    )
