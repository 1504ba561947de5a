"""Response corridors: two bounds of an experimental response over time.

A corridor is read from a file as published with it (``format = "outline"`` of an
experiment curve, :mod:`rearimpact.validation.experiment`): a closed outline, as the SAFER
HBM validation repository stores Stemper (2004) — semicolon-separated columns, a few
header rows naming each column (source, quantity, kind) and then the axis (``X`` time,
``Y`` value), the outline running forward in time along one bound and back along the
other. :func:`read_outline` splits it at its largest time ("split at largest X", as the
SAFER HBM scripts do): the point of largest time ends both bounds, the first running
forward to it and the second, read backwards, ending in it. The second bound's last
segment is then the outline's closing side; :attr:`Corridor.closing_start` is where it
begins, and the midline's peak is taken before it (:mod:`rearimpact.validation.scoring`).

Each bound's time must increase. A step back in time of at most :data:`TIME_NOISE` is
digitising noise (the 1.8 m/s retraction outline of Stemper closes with one: 0.2593 then
0.2574 ms) and the point that steps back is dropped; a larger one is refused.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rearimpact.exceptions import ChannelError
from rearimpact.toml_reader import decode_text, is_file, read_bytes

TIME_NOISE = 1e-5
"""Largest step back in time within a bound taken as digitising noise [s] (0.01 ms, a
tenth of the 0.1 ms scoring grid)."""


@dataclass(frozen=True)
class Corridor:
    """Two bounds of a response, in SI time [s] and the curve's unit.

    Attributes:
        name: what it is, for messages and figures (file and columns).
        bounds: ``((time, value), (time, value))``, each time strictly increasing [s].
    """

    name: str
    bounds: tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]

    @property
    def start(self) -> float:
        """Start of the span where both bounds are given [s]."""
        return float(max(t[0] for t, _ in self.bounds))

    @property
    def end(self) -> float:
        """End of that span [s]."""
        return float(min(t[-1] for t, _ in self.bounds))

    @property
    def closing_start(self) -> float:
        """Start of the closing side: the second bound's last point before the end [s]."""
        return float(self.bounds[1][0][-2])

    def at(self, time: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return the lower bound, the upper bound and the midline at ``time`` [s]."""
        (ta, ya), (tb, yb) = self.bounds
        a, b = np.interp(time, ta, ya), np.interp(time, tb, yb)
        return np.minimum(a, b), np.maximum(a, b), 0.5 * (a + b)


def _increasing(where: str, time: np.ndarray, value: np.ndarray):
    """Return a bound with its noise steps dropped (see the module docstring).

    Raises:
        ChannelError: a step back in time larger than :data:`TIME_NOISE`.
    """
    keep = [0]
    for k in range(1, len(time)):
        step = time[k] - time[keep[-1]]
        if step > 0:
            keep.append(k)
        elif step < -TIME_NOISE:
            raise ChannelError(
                f"{where}: time goes back from {time[keep[-1]]:.6g} s to "
                f"{time[k]:.6g} s at point {k + 1} of the bound; allowed: "
                f"increasing time (steps back of at most {TIME_NOISE:g} s "
                "are dropped as digitising noise)"
            )
    if len(keep) < 2:
        raise ChannelError(
            f"{where}: a bound has fewer than 2 points; allowed: a closed "
            "outline of at least 4 points"
        )
    return time[keep], value[keep]


def read_outline(
    path: Path, select: tuple[str, ...], time_scale: float, value_scale: float = 1.0
) -> Corridor:
    """Read a corridor given as a closed outline (module docstring).

    Args:
        path: the semicolon-separated file.
        select: the header cells that name the curve's two columns, row by row (e.g.
            ``("Stemper", "HT1", "angle")``); the row after them is the axis, ``X`` then
            ``Y``.
        time_scale: size of the file's time unit [s] (1e-3 for ms).
        value_scale: factor from the file's value unit to the curve's unit.

    Raises:
        ChannelError: the file is missing, no column pair or several match ``select``, a
            cell is not a number, or a bound's time does not increase.
    """
    if not is_file(path):
        raise ChannelError(f"corridor file {path}: does not exist or is not a file")
    rows = list(csv.reader(io.StringIO(decode_text(path, read_bytes(path))), delimiter=";"))
    depth = len(select)
    if len(rows) <= depth + 1:
        raise ChannelError(
            f"corridor file {path}: has {len(rows)} rows; allowed: {depth + 1} "
            "header rows, then the outline"
        )
    header, body = rows[: depth + 1], rows[depth + 1 :]
    width = min(len(r) for r in header)
    starts = [
        k
        for k in range(width - 1)
        if all(header[r][k].strip() == select[r] for r in range(depth))
        and header[depth][k].strip() == "X"
        and header[depth][k + 1].strip() == "Y"
    ]
    if len(starts) != 1:
        raise ChannelError(
            f"corridor file {path}: {len(starts)} column pairs (X, Y) have the "
            f"header {list(select)}; allowed: exactly one"
        )
    where = f"corridor file {path}, columns {list(select)}"
    columns = []
    for k in (starts[0], starts[0] + 1):
        cells = [row[k].strip() if k < len(row) else "" for row in body]
        while cells and not cells[-1]:
            cells.pop()
        try:
            columns.append(np.array([float(c) for c in cells]))
        except ValueError:
            bad = next(c for c in cells if not _is_float(c))
            raise ChannelError(
                f"{where}: cell {bad!r} is not a number; allowed: numbers, "
                "the column ending in empty cells"
            ) from None
    x, y = columns
    if len(x) != len(y) or len(x) < 4 or not np.all(np.isfinite(x) & np.isfinite(y)):
        raise ChannelError(
            f"{where}: {len(x)} times and {len(y)} values; allowed: as many "
            "finite times as values, at least 4"
        )
    turn = int(np.argmax(x))
    x, y = x * time_scale, y * value_scale
    forward = _increasing(where, x[: turn + 1], y[: turn + 1])
    back = _increasing(where, x[turn:][::-1], y[turn:][::-1])
    return Corridor(f"{path.name} {'/'.join(select)}", (forward, back))


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True
