"""SAE J211-1 / ISO 6487 channel frequency class (CFC) filters for crash-test channels.

The filter is the one of SAE J211-1 (March 1995) Appendix C: a 2-pole Butterworth
low-pass designed by the bilinear transform, run forward and then backward over the
channel, which gives a phaseless 4-pole response. With sample interval ``T`` [s]::

    wd = 2 pi CFC 2.0775
    wa = tan(wd T / 2)
    a0 = wa^2 / (1 + sqrt(2) wa + wa^2),  a1 = 2 a0,  a2 = a0
    b1 = -2 (wa^2 - 1) / (1 + sqrt(2) wa + wa^2)
    b2 = (-1 + sqrt(2) wa - wa^2) / (1 + sqrt(2) wa + wa^2)
    y[i] = a0 x[i] + a1 x[i-1] + a2 x[i-2] + b1 y[i-1] + b2 y[i-2]

The factor 2.0775 places the -3 dB point of the forward-backward pair at
``(sqrt(2) - 1)^(1/4) * 2.0775 * CFC = 1.667 CFC``, the F_H of J211 Table 1 (100, 300,
1000 and 1650 Hz for CFC 60, 180, 600 and 1000; J211 rounds 1667 to 1650 for CFC 1000).
"""

from __future__ import annotations

import functools
import math

import numpy as np

from rearimpact.checks import bad_value
from rearimpact.exceptions import ChannelError

__all__ = [
    "CFC_CLASSES",
    "CORNER_FREQUENCIES",
    "J211_FREQUENCY_FACTOR",
    "MIN_SAMPLE_RATE_FACTOR",
    "MIN_SAMPLES",
    "cfc_filter",
    "j211_coefficients",
]

CFC_CLASSES = (60, 180, 600, 1000)
CORNER_FREQUENCIES = {60: 100.0, 180: 300.0, 600: 1000.0, 1000: 1650.0}
"""The -3 dB frequency F_H of each class [Hz], SAE J211-1 Table 1."""
J211_FREQUENCY_FACTOR = 2.0775
MIN_SAMPLE_RATE_FACTOR = 10.0
"""The sample rate must be at least this many times the CFC (about 6 F_H)."""
MIN_SAMPLES = 5


def j211_coefficients(dt: float, cfc: int) -> tuple[np.ndarray, np.ndarray]:
    """Return the J211 2-pole stage as ``(b, a)`` in :func:`scipy.signal.lfilter` form.

    ``b = [a0, a1, a2]`` and ``a = [1, -b1, -b2]`` with the J211 names of the
    coefficients (the module docstring gives them).

    Args:
        dt: sample interval [s].
        cfc: channel frequency class, one of :data:`CFC_CLASSES`.

    Raises:
        ChannelError: ``cfc`` or ``dt`` is not allowed.
    """
    _check_class_and_step(dt, cfc)
    wa = math.tan(math.pi * cfc * J211_FREQUENCY_FACTOR * dt)
    den = 1.0 + math.sqrt(2.0) * wa + wa * wa
    a0 = wa * wa / den
    b1 = -2.0 * (wa * wa - 1.0) / den
    b2 = (-1.0 + math.sqrt(2.0) * wa - wa * wa) / den
    return np.array([a0, 2.0 * a0, a0]), np.array([1.0, -b1, -b2])


def cfc_filter(signal: np.ndarray, dt: float, cfc: int) -> np.ndarray:
    """Filter a uniformly sampled channel with the SAE J211-1 CFC filter.

    J211 leaves the treatment of the ends to the user and suggests padding. Here each end
    is extended by an odd (point) reflection about its end sample, ``1 / CFC`` seconds
    long (``round(fs / CFC)`` samples, at most ``n - 1``): by then the envelope
    ``exp(-wd t / sqrt(2))`` of the stage's impulse response has fallen to
    ``exp(-9.2) = 1e-4``. Each pass starts in the steady state of its first sample, so a
    constant channel passes unchanged and a linear one nearly so. This matches
    ``crashmetrics.signals.cfc_filter(..., pad_ms=1000 / cfc)``.

    Args:
        signal: samples, time along axis 0 (shape ``(n,)`` or ``(n, ...)``), any unit.
        dt: uniform sample interval [s]; the sample rate ``1 / dt`` must be at least
            ``MIN_SAMPLE_RATE_FACTOR * cfc`` [Hz].
        cfc: channel frequency class, one of 60, 180, 600, 1000.

    Returns:
        The filtered channel, same shape and unit as ``signal``.

    Raises:
        ChannelError: unknown class, bad or too coarse ``dt``, non-finite samples, or
            fewer than :data:`MIN_SAMPLES` samples.
    """
    b, a = j211_coefficients(dt, cfc)
    x = np.asarray(signal, dtype=float)
    if x.ndim == 0 or x.shape[0] < MIN_SAMPLES:
        raise ChannelError(
            f"cfc_filter: signal has {0 if x.ndim == 0 else x.shape[0]} samples along axis 0; "
            f"at least {MIN_SAMPLES} are needed"
        )
    bad = ~np.isfinite(x)
    if bad.any():
        index = tuple(int(i) for i in np.argwhere(bad)[0])
        where = index[0] if x.ndim == 1 else index
        raise ChannelError(
            f"cfc_filter: signal sample {where} is {float(x[index])}; only finite values can "
            "be filtered"
        )
    n_pad = min(x.shape[0] - 1, round(1.0 / (cfc * dt)))
    padded = np.concatenate(
        (2.0 * x[0] - x[n_pad:0:-1], x, 2.0 * x[-1] - x[-2 : -n_pad - 2 : -1]), axis=0
    )
    columns = padded.reshape(len(padded), -1)
    stage = _compiled_stage()
    forward = stage(b, a, columns)
    backward = stage(b, a, np.ascontiguousarray(forward[::-1]))
    return backward[::-1][n_pad : n_pad + x.shape[0]].reshape(x.shape)


@functools.cache
def _compiled_stage():
    """Return :func:`_stage` compiled with numba, imported here (0.3 s) on first use."""
    from rearimpact.forces.base import kernel

    return kernel(_stage)


def _stage(b: np.ndarray, a: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Run one 2-pole stage down each column of ``x``, started in its first sample's steady state.

    The recursion is ``scipy.signal.lfilter``'s transposed direct form II, with the initial
    state ``lfilter_zi(b, a) * x[0]`` (the state a constant input ``x[0]`` holds). Written
    here instead of calling scipy because ``scipy.signal`` takes 0.3-1 s to import, more
    than a whole run's criteria; tests/test_filters.py checks it against an independent
    filter to round-off.

    Args:
        b: ``[a0, a1, a2]`` (:func:`j211_coefficients`).
        a: ``[1, -b1, -b2]``.
        x: (n, m) samples, one channel per column.

    Returns:
        (n, m) filtered samples.
    """
    n, m = x.shape
    y = np.empty((n, m))
    # steady state of the transposed form for a unit input: (I - A) zi = b[1:] - a[1:] b[0]
    gain = (b[0] + b[1] + b[2]) / (a[0] + a[1] + a[2])
    zi1 = b[2] - a[2] * gain
    zi0 = b[1] - a[1] * gain + zi1
    for j in range(m):
        z0 = zi0 * x[0, j]
        z1 = zi1 * x[0, j]
        for i in range(n):
            xi = x[i, j]
            yi = b[0] * xi + z0
            z0 = b[1] * xi - a[1] * yi + z1
            z1 = b[2] * xi - a[2] * yi
            y[i, j] = yi
    return y


def _check_class_and_step(dt: float, cfc: int) -> None:
    if cfc not in CFC_CLASSES or isinstance(cfc, bool):
        raise ChannelError(f"cfc is {cfc!r}; allowed channel frequency classes: {CFC_CLASSES}")
    if not (isinstance(dt, int | float | np.floating) and math.isfinite(dt) and dt > 0.0):
        raise ChannelError(bad_value("dt", dt, "a finite number > 0 [s] (the sample interval)"))
    if 1.0 / dt < MIN_SAMPLE_RATE_FACTOR * cfc * (1.0 - 1e-9):
        raise ChannelError(
            f"sample rate {1.0 / dt:.6g} Hz (dt = {dt:.6g} s) is too low for CFC {cfc}: "
            f"at least {MIN_SAMPLE_RATE_FACTOR:g} x CFC = {MIN_SAMPLE_RATE_FACTOR * cfc:g} Hz "
            "is required"
        )
