"""Objective scores of a model curve: ISO/TS 18571 and the share inside a corridor.

The ISO/TS 18571 rating is the OpenVT implementation (PyPI ``objective-rating-metrics``,
an optional dependency: without it the ratings are ``None``) with its default parameters,
on the 10 kHz grid it requires (:data:`RATING_DT`), as the SAFER HBM validation scripts
use it. :func:`score` compares a model channel with a corridor
(:class:`~rearimpact.validation.corridor.Corridor`): the share of the scoring window
inside the bounds, the ISO/TS 18571 overall rating and its four parts against the
corridor midline, and the error of the peak and of its time.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rearimpact.exceptions import ChannelError
from rearimpact.validation.corridor import Corridor

RATING_DT = 1e-4
"""Sampling step the ISO/TS 18571 implementation requires (10 kHz) [s]."""
ISO_PARTS = ("corridor", "phase", "magnitude", "slope")
"""The four parts of the ISO/TS 18571 rating (weights 0.4, 0.2, 0.2, 0.2)."""


@dataclass(frozen=True)
class IsoRating:
    """ISO/TS 18571 overall rating and its parts, each in [0, 1] (1 = identical)."""

    overall: float
    corridor: float
    phase: float
    magnitude: float
    slope: float


GRID_ROUNDING = 1e-6
"""Share of :data:`RATING_DT` within which a time counts as on the grid (float rounding)."""


def rating_grid(start: float, end: float) -> np.ndarray:
    """Return the multiples of :data:`RATING_DT` (10 kHz) from ``start`` to ``end`` [s].

    The grid is absolute, as in the SAFER HBM scripts: a time within
    :data:`GRID_ROUNDING` of a multiple is that multiple, so a window ending at 259.3 ms
    ends at 259.3 ms and not one step before.
    """
    first = int(np.ceil(start / RATING_DT - GRID_ROUNDING))
    last = int(np.floor(end / RATING_DT + GRID_ROUNDING))
    return RATING_DT * np.arange(first, last + 1)


def iso18571(
    time: np.ndarray,
    reference: np.ndarray,
    comparison: np.ndarray,
) -> IsoRating | None:
    """ISO/TS 18571 rating of ``comparison`` against ``reference``, both on ``time`` [s].

    Both curves are resampled linearly to the 10 kHz grid over ``time``'s span. Returns
    ``None`` if ``objective-rating-metrics`` is not installed.
    """
    try:
        from objective_rating_metrics.rating import ISO18571
    except ImportError:
        return None
    grid = rating_grid(time[0], time[-1])
    rating = ISO18571(
        np.column_stack([grid, np.interp(grid, time, reference)]),
        np.column_stack([grid, np.interp(grid, time, comparison)]),
        dt=RATING_DT,
    )
    return IsoRating(
        float(rating.overall_rating()),
        float(rating.corridor_rating()),
        float(rating.phase_rating()),
        float(rating.magnitude_rating()),
        float(rating.slope_rating()),
    )


def iso18571_rating(
    time: np.ndarray,
    reference: np.ndarray,
    comparison: np.ndarray,
) -> float | None:
    """The overall ISO/TS 18571 rating of :func:`iso18571` (``None`` without the package)."""
    rating = iso18571(time, reference, comparison)
    return None if rating is None else rating.overall


@dataclass(frozen=True)
class Score:
    """A model curve against a corridor.

    Attributes:
        start: start of the scoring window [s]: the corridor's span within the run.
        end: its end [s].
        inside: share of the window's 10 kHz samples between the bounds, in [0, 1].
        iso: ISO/TS 18571 against the corridor midline (``None`` without the package).
        peak_model: the model's extreme value in the window, on the side of the
            midline's extreme (its largest magnitude), in the curve's unit.
        peak_corridor: the midline's extreme value (its largest magnitude) in the window
            before the outline's closing side (:attr:`Corridor.closing_start`), where the
            midline is the middle of the two published bounds.
        peak_error: ``peak_model - peak_corridor``.
        peak_time_error: time of the model's extreme minus that of the midline's [s].
    """

    start: float
    end: float
    inside: float
    iso: IsoRating | None
    peak_model: float
    peak_corridor: float
    peak_error: float
    peak_time_error: float


MIN_WINDOW = 10 * RATING_DT
"""Shortest scoring window [s]."""


def score(corridor: Corridor, time: np.ndarray, model: np.ndarray) -> Score:
    """Score a model channel ``model`` sampled at ``time`` [s] against ``corridor``.

    The window is the corridor's span (where both bounds are given) within the run.

    Raises:
        ChannelError: the window is shorter than :data:`MIN_WINDOW`.
    """
    start, end = max(corridor.start, time[0]), min(corridor.end, time[-1])
    if not end - start >= MIN_WINDOW:
        raise ChannelError(
            f"{corridor.name}: the corridor ({corridor.start:.4g}-"
            f"{corridor.end:.4g} s) overlaps the run ({time[0]:.4g}-"
            f"{time[-1]:.4g} s) by less than {MIN_WINDOW:g} s"
        )
    grid = rating_grid(start, end)
    lower, upper, mid = corridor.at(grid)
    values = np.interp(grid, time, model)
    before_closing = grid <= corridor.closing_start + GRID_ROUNDING * RATING_DT
    k_mid = int(np.argmax(np.where(before_closing, np.abs(mid), -np.inf)))
    sign = 1.0 if mid[k_mid] >= 0 else -1.0
    k_model = int(np.argmax(sign * values))
    return Score(
        float(grid[0]),
        float(grid[-1]),
        float(np.mean((values >= lower) & (values <= upper))),
        iso18571(grid, mid, values),
        float(values[k_model]),
        float(mid[k_mid]),
        float(values[k_model] - mid[k_mid]),
        float(grid[k_model] - grid[k_mid]),
    )
