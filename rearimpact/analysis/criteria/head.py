"""Head criteria: HIC15 and HIC36, head-to-torso rotation, head rebound velocity.

Formulas of sampled time histories (conventions and errors:
:mod:`rearimpact.analysis.criteria.series`), and their registration: HIC from the
resultant of the head CG accelerations in head axes (CFC 1000, record); the
head-to-torso rotation from ``head_chest_rotation_deg`` and the rebound velocity from the
head's exact kinematics (no filter, record).
"""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np

from rearimpact.analysis.criteria.registry import (
    RECORD,
    Criterion,
    CriterionValue,
    Inputs,
)
from rearimpact.analysis.criteria.series import (
    TIME_RTOL,
    Window,
    argmax_in,
    checked_channels,
    cumulative_trapezoid,
    step,
    window_mask,
)
from rearimpact.constants import G
from rearimpact.exceptions import ChannelError
from rearimpact.model.roles import Roles

__all__ = [
    "HEAD_LINK",
    "head_rebound_velocity",
    "head_torso_rotation_peak",
    "hic",
]

HEAD_LINK = "head"
"""Link role of the head."""


def hic(t: np.ndarray, a_resultant_g: np.ndarray, max_window: float) -> tuple[float, float, float]:
    """Return the Head Injury Criterion and its interval (FMVSS 208 S6.2).

    ``HIC = max over t1 < t2, t2 - t1 <= max_window of
    (t2 - t1) [1 / (t2 - t1) * integral of a from t1 to t2]^2.5``, with ``a`` the
    resultant head acceleration in g (head axes filtered with CFC 1000) and times in
    seconds. Interval ends are samples and the integral is trapezoidal; the search costs
    one vectorised pass over the record per window length, O(n w / dt).

    Args:
        t: uniform time base [s].
        a_resultant_g: resultant head acceleration, >= 0 [g].
        max_window: longest interval: 0.015 for HIC15, 0.036 for HIC36 [s]; the record
            must be at least this long.

    Returns:
        ``(HIC, t1 [s], t2 [s])``.
    """
    t, (a,) = checked_channels(t, a_resultant_g=a_resultant_g)
    if not (math.isfinite(max_window) and max_window > 0.0):
        raise ChannelError(f"hic: max_window = {max_window!r}; allowed: a finite number > 0 [s]")
    dt = step(t)
    duration = t[-1] - t[0]
    if duration < max_window * (1.0 - TIME_RTOL):
        raise ChannelError(
            f"hic: the record spans {duration:.6g} s, shorter than max_window = {max_window:.6g} s"
        )
    if max_window < dt * (1.0 - TIME_RTOL):
        raise ChannelError(
            f"hic: max_window = {max_window:.6g} s is shorter than the sample interval {dt:.6g} s"
        )
    if (a < 0.0).any():
        index = int(np.argmax(a < 0.0))
        raise ChannelError(
            f"hic: a_resultant_g[{index}] = {a[index]:.6g} g is negative; a resultant is >= 0"
        )
    cumulative = cumulative_trapezoid(a, dt)
    best, best_start, best_lag = -1.0, 0, 1
    longest = min(t.size - 1, math.floor(max_window / dt * (1.0 + TIME_RTOL)))
    for lag in range(1, longest + 1):
        span = lag * dt
        values = span * ((cumulative[lag:] - cumulative[:-lag]) / span) ** 2.5
        start = int(np.argmax(values))
        if values[start] > best:
            best, best_start, best_lag = float(values[start]), start, lag
    return best, float(t[best_start]), float(t[best_start + best_lag])


def head_torso_rotation_peak(
    t: np.ndarray, head_angle: np.ndarray, torso_angle: np.ndarray, window: Window = None
) -> tuple[float, float]:
    """Return the peak rearward rotation of the head relative to the torso.

    ``rotation(t) = (head(t) - torso(t)) - (head(t0) - torso(t0))``, i.e. measured from
    the initial head-to-torso angle at the window start ``t0``, as the FMVSS 202a dynamic
    option does (limit 12° for the Hybrid III 50th male).

    Args:
        t: uniform time base [s].
        head_angle: head pitch in the sagittal plane, rearward (extension) positive [rad].
        torso_angle: torso pitch, same axis and sign [rad].
        window: ``(start, end)`` [s]; default all of the record.

    Returns:
        ``(peak rotation [rad], time [s])``; negative if the head only flexes.
    """
    t, (head, torso) = checked_channels(t, head_angle=head_angle, torso_angle=torso_angle)
    mask = window_mask(t, window, None)
    relative = head - torso
    return argmax_in(t, relative - relative[np.argmax(mask)], mask)


def head_rebound_velocity(
    t: np.ndarray, x_head: np.ndarray, v_head_x: np.ndarray | None = None
) -> tuple[float, float]:
    """Return the peak forward head velocity after the rearmost head excursion.

    The rearmost excursion is the minimum of ``x_head``; the rebound velocity is the
    largest ``v_head_x`` from then to the end of the record.

    Args:
        t: uniform time base [s].
        x_head: head centre-of-gravity x-position relative to the vehicle, forward [m].
        v_head_x: head x-velocity relative to the vehicle [m/s]; default the
            second-order central difference of ``x_head``.

    Returns:
        ``(rebound velocity [m/s], time [s])``.

    Raises:
        ChannelError: the rearmost excursion is the last sample (no rebound recorded).
    """
    if v_head_x is None:
        t, (x,) = checked_channels(t, x_head=x_head)
        v = np.gradient(x, step(t), edge_order=2)
    else:
        t, (x, v) = checked_channels(t, x_head=x_head, v_head_x=v_head_x)
    rearmost = int(np.argmin(x))
    if rearmost == t.size - 1:
        raise ChannelError(
            f"head_rebound_velocity: the head is still moving rearward at the end of the "
            f"record (t = {t[-1]:.6g} s); no rebound to measure"
        )
    mask = np.arange(t.size) >= rearmost
    return argmax_in(t, v, mask)


def _hic(c: Criterion, run: Inputs, span: float) -> Iterator[CriterionValue]:
    axes = np.column_stack([c.filtered(run, name) for name in c.channels])
    value, t1, t2 = hic(run.t, np.linalg.norm(axes, axis=1) / G, span)
    yield c.value(run, value, t1, note=c.note.format(t1=t1 * 1e3, t2=t2 * 1e3))


def _hic15(c: Criterion, run: Inputs) -> Iterator[CriterionValue]:
    return _hic(c, run, 0.015)


def _hic36(c: Criterion, run: Inputs) -> Iterator[CriterionValue]:
    return _hic(c, run, 0.036)


def _head_torso_rotation(c: Criterion, run: Inputs) -> Iterator[CriterionValue]:
    (name,) = c.channels
    if name not in run.result.channels:
        raise ChannelError(f"the result has no channel '{name}'")
    rel = np.radians(run.result.channels[name])
    value, at = head_torso_rotation_peak(run.t, rel, np.zeros_like(rel))
    yield c.value(run, math.degrees(value), at)


def _head_rebound(c: Criterion, run: Inputs) -> Iterator[CriterionValue]:
    result = run.result
    names, head = list(result.body_names), Roles.from_metadata(result.metadata).link(HEAD_LINK)
    if head not in names:
        raise ChannelError(f"the result has no body '{head}' (role '{HEAD_LINK}')")
    b = names.index(head)
    value, at = head_rebound_velocity(
        run.t, result.com_position[:, b, 0], result.com_velocity[:, b, 0]
    )
    yield c.value(run, value, at)


_HEAD_AXES = ("head_cg_ax_m_s2", "head_cg_ay_m_s2", "head_cg_az_m_s2")
CRITERIA = (
    Criterion(
        "HIC15",
        "",
        _HEAD_AXES,
        1000,
        RECORD,
        _hic15,
        "FMVSS 208; interval {t1:.1f}-{t2:.1f} ms",
        limit="700 (FMVSS 208 S6.2)",
    ),
    Criterion(
        "HIC36", "", _HEAD_AXES, 1000, RECORD, _hic36, "FMVSS 208; interval {t1:.1f}-{t2:.1f} ms"
    ),
    Criterion(
        "head-to-torso rotation",
        "deg",
        ("head_chest_rotation_deg",),
        None,
        RECORD,
        _head_torso_rotation,
        "rearward positive; FMVSS 202a limit 12°",
        limit="12° (FMVSS 202a dynamic option, Hybrid III 50th male)",
    ),
    Criterion(
        "head rebound velocity",
        "m/s",
        (),
        None,
        RECORD,
        _head_rebound,
        "head CG, relative to the vehicle, after the rearmost excursion",
    ),
)
"""The criteria of this family, in the order a run lists them."""
