"""T1 criterion: the peak forward x-acceleration of T1 (Euro NCAP whiplash).

T1 is the ``lower_neck`` joint centre (:func:`rearimpact.analysis.injury.criteria_channels`);
its x-acceleration along the vehicle's x axis is filtered CFC 60 and searched over the
whiplash window W.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from rearimpact.analysis.criteria.registry import (
    WHIPLASH,
    Criterion,
    CriterionValue,
    Inputs,
)
from rearimpact.analysis.criteria.series import Window, peak
from rearimpact.constants import G

__all__ = ["t1_acceleration_peak"]


def t1_acceleration_peak(
    t: np.ndarray, a_t1_x: np.ndarray, window: Window = None
) -> tuple[float, float]:
    """Return the peak forward x-acceleration of T1 (Euro NCAP whiplash, CFC 60).

    Args:
        t: uniform time base [s].
        a_t1_x: T1 x-acceleration, vehicle frame, forward positive [m/s²].
        window: ``(start, end)`` [s]; Euro NCAP uses ``(0, T-HRC(end))``. Default: all.

    Returns:
        ``(value [m/s²], time [s])``.
    """
    return peak(t, a_t1_x, window)


def _t1_acceleration(c: Criterion, run: Inputs) -> Iterator[CriterionValue]:
    (name,) = c.channels
    value, at = peak(run.t, c.filtered(run, name), c.span(run))
    yield c.value(run, value / G, at)


CRITERIA = (
    Criterion(
        "T1 x-acceleration",
        "g",
        ("t1_ax_vehicle_m_s2",),
        60,
        WHIPLASH,
        _t1_acceleration,
        "Euro NCAP whiplash",
    ),
)
"""The criteria of this family, in the order a run lists them."""
