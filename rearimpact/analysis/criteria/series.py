"""What every criterion formula shares: checked time histories, windows and peaks.

Every formula of :mod:`rearimpact.analysis.criteria` takes a uniform time base ``t`` [s]
and channels of the same length, and raises :class:`~rearimpact.exceptions.ChannelError`
for a non-uniform time base (relative step spread above :data:`TIME_RTOL`), non-finite
samples, channels of another length, or a record too short for the requested window.
Channels are expected already filtered; the classes the formulas name are those of
Euro NCAP / UN GTR No. 7 and FMVSS 208.

Sign conventions: vehicle-frame x points forward. Neck loads follow SAE J211-1: they are
the force and moment the neck exerts on the head at the occipital condyles, in the head's
axes (x anterior, z inferior); ``Fx > 0`` is an anterior shear force on the head (the
torso pushing the neck base forward under a lagging head, as in the retraction phase of
a rear impact), ``Fz > 0`` is tension and ``My > 0`` is flexion (chin towards chest).
"""

from __future__ import annotations

import math

import numpy as np

from rearimpact.exceptions import ChannelError

__all__ = [
    "NIC_DEFAULT_DURATION",
    "TIME_RTOL",
    "Window",
    "argmax_in",
    "checked_channels",
    "cumulative_trapezoid",
    "peak",
    "step",
    "window_mask",
]

TIME_RTOL = 1e-6
NIC_DEFAULT_DURATION = 0.150
"""NIC is searched over the first 150 ms of the record unless a window is given [s]."""

Window = tuple[float, float] | None


def peak(t: np.ndarray, x: np.ndarray, window: Window = None) -> tuple[float, float]:
    """Return the largest sample of a channel and its time.

    Args:
        t: uniform time base [s].
        x: channel, any unit.
        window: ``(start, end)`` [s] to search, inside the record; default all of it.

    Returns:
        ``(value, time)``: the maximum (signed, not absolute) and when it occurs [s].
    """
    t, (x,) = checked_channels(t, x=x)
    mask = window_mask(t, window, None)
    return argmax_in(t, x, mask)


def argmax_in(t: np.ndarray, x: np.ndarray, mask: np.ndarray) -> tuple[float, float]:
    """Return the largest sample of ``x`` where ``mask`` holds, and its time [s]."""
    index = int(np.argmax(np.where(mask, x, -np.inf)))
    return float(x[index]), float(t[index])


def step(t: np.ndarray) -> float:
    """Return the mean sample interval of the time base ``t`` [s]."""
    return float((t[-1] - t[0]) / (t.size - 1))


def cumulative_trapezoid(x: np.ndarray, dt: float) -> np.ndarray:
    """Return the running trapezoidal integral of samples ``x`` a step ``dt`` apart, from 0.

    Bit-identical to ``scipy.integrate.cumulative_trapezoid(x, dx=dt, initial=0)``, which
    is not called because importing ``scipy.integrate`` pulls in ``scipy.optimize``,
    ``scipy.special`` and ``scipy.sparse``, which a run does not load otherwise.
    """
    out = np.empty_like(x)
    out[0] = 0.0
    np.cumsum(0.5 * dt * (x[1:] + x[:-1]), out=out[1:])
    return out


def checked_channels(t: np.ndarray, **channels: np.ndarray) -> tuple[np.ndarray, list[np.ndarray]]:
    """Validate a time base and channels; return them as float arrays."""
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < 3:
        raise ChannelError(f"time base has shape {t.shape}; a 1-D array of >= 3 samples is needed")
    if not np.isfinite(t).all():
        raise ChannelError(f"time base sample {int(np.argmin(np.isfinite(t)))} is not finite")
    steps = np.diff(t)
    dt = step(t)
    if not dt > 0.0:
        raise ChannelError("time base must increase")
    spread = np.abs(steps - dt)
    worst = int(np.argmax(spread))
    if spread[worst] > TIME_RTOL * dt:
        raise ChannelError(
            f"time base is not uniform: step {worst} is {steps[worst]:.9g} s against a mean of "
            f"{dt:.9g} s (allowed relative spread {TIME_RTOL:g}); resample first"
        )
    arrays = []
    for name, values in channels.items():
        x = np.asarray(values, dtype=float)
        if x.shape != t.shape:
            raise ChannelError(f"channel {name} has shape {x.shape}; the time base has {t.shape}")
        finite = np.isfinite(x)
        if not finite.all():
            index = int(np.argmin(finite))
            raise ChannelError(
                f"channel {name} sample {index} (t = {t[index]:.6g} s) is {float(x[index])}; "
                "only finite values are allowed"
            )
        arrays.append(x)
    return t, arrays


def window_mask(t: np.ndarray, window: Window, default_duration: float | None) -> np.ndarray:
    """Boolean mask of the samples in ``window`` (or ``[t0, t0 + default_duration]``)."""
    if window is None:
        if default_duration is None:
            return np.ones(t.size, dtype=bool)
        window = (float(t[0]), float(t[0]) + default_duration)
    start, end = (float(w) for w in window)
    tol = TIME_RTOL * step(t)
    if not (math.isfinite(start) and math.isfinite(end) and start < end):
        raise ChannelError(f"window = {window!r}; allowed: (start, end) with start < end [s]")
    if start < t[0] - tol or end > t[-1] + tol:
        raise ChannelError(
            f"window ({start:.6g}, {end:.6g}) s is not inside the record "
            f"[{t[0]:.6g}, {t[-1]:.6g}] s; the series is too short for the window"
        )
    mask = (t >= start - tol) & (t <= end + tol)
    if mask.sum() < 2:
        raise ChannelError(f"window ({start:.6g}, {end:.6g}) s holds fewer than 2 samples")
    return mask
