"""Head and neck injury criteria for rear impacts, computed from sampled time histories.

Every function takes a uniform time base ``t`` [s] and channels of the same length, and
raises :class:`~rearimpact.exceptions.ChannelError` for a non-uniform time base
(relative step spread above :data:`TIME_RTOL`), non-finite samples, channels of another
length, or a record too short for the requested window. Channels are expected already
filtered; the classes named below are those of Euro NCAP / UN GTR No. 7 and FMVSS 208.

Sign conventions: vehicle-frame x points forward. Neck loads follow SAE J211-1: they are
the force and moment the neck exerts on the head at the occipital condyles, in the head's
axes (x anterior, z inferior); ``Fx > 0`` is an anterior shear force on the head (the
torso pushing the neck base forward under a lagging head, as in the retraction phase of
a rear impact), ``Fz > 0`` is tension and ``My > 0`` is flexion (chin towards chest).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rearimpact.exceptions import ChannelError, ScenarioError

__all__ = [
    "FMVSS208_HIII_50M",
    "NIC_DEFAULT_DURATION",
    "SCHMITT_2002",
    "TIME_RTOL",
    "NijIntercepts",
    "NkmIntercepts",
    "head_rebound_velocity",
    "head_restraint_contact",
    "head_torso_rotation_peak",
    "hic",
    "nic",
    "nij",
    "nkm",
    "peak",
    "t1_acceleration_peak",
]

TIME_RTOL = 1e-6
NIC_DEFAULT_DURATION = 0.150
"""NIC is searched over the first 150 ms of the record unless a window is given [s]."""

Window = tuple[float, float] | None


def _check_intercepts(intercepts: NkmIntercepts | NijIntercepts) -> None:
    """Raise ScenarioError unless every field of ``intercepts`` is finite and > 0."""
    for name, value in vars(intercepts).items():
        number = isinstance(value, int | float) and not isinstance(value, bool)
        if not (number and math.isfinite(value) and value > 0.0):
            raise ScenarioError(
                f"{type(intercepts).__name__}.{name} is {value!r}; an intercept must be a "
                "finite number > 0"
            )


@dataclass(frozen=True)
class NkmIntercepts:
    """Intercepts of the Nkm criterion.

    Attributes:
        shear_anterior: shear-force intercept for ``Fx >= 0`` [N].
        shear_posterior: shear-force intercept for ``Fx < 0`` [N].
        flexion: moment intercept for ``My >= 0`` [N·m].
        extension: moment intercept for ``My < 0`` [N·m].
    """

    shear_anterior: float
    shear_posterior: float
    flexion: float
    extension: float

    def __post_init__(self) -> None:
        _check_intercepts(self)


@dataclass(frozen=True)
class NijIntercepts:
    """Critical intercepts of the Nij criterion.

    Attributes:
        tension: axial-force intercept for ``Fz >= 0`` [N].
        compression: axial-force intercept for ``Fz < 0`` [N].
        flexion: moment intercept for ``My >= 0`` [N·m].
        extension: moment intercept for ``My < 0`` [N·m].
    """

    tension: float
    compression: float
    flexion: float
    extension: float

    def __post_init__(self) -> None:
        _check_intercepts(self)


SCHMITT_2002 = NkmIntercepts(
    shear_anterior=845.0, shear_posterior=845.0, flexion=88.1, extension=47.5
)
"""Schmitt, Muser, Walz, Niederer (2002), Traffic Inj. Prev. 3:117-126."""
FMVSS208_HIII_50M = NijIntercepts(
    tension=6806.0, compression=6160.0, flexion=310.0, extension=135.0
)
"""FMVSS 208 S6.6, Hybrid III 50th percentile male, in-position."""


def peak(t: np.ndarray, x: np.ndarray, window: Window = None) -> tuple[float, float]:
    """Return the largest sample of a channel and its time.

    Args:
        t: uniform time base [s].
        x: channel, any unit.
        window: ``(start, end)`` [s] to search, inside the record; default all of it.

    Returns:
        ``(value, time)``: the maximum (signed, not absolute) and when it occurs [s].
    """
    t, (x,) = _channels(t, x=x)
    mask = _window(t, window, None)
    return _argmax(t, x, mask)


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


def nic(
    t: np.ndarray,
    a_head_x: np.ndarray,
    a_t1_x: np.ndarray,
    v_head_x: np.ndarray | None = None,
    v_t1_x: np.ndarray | None = None,
    window: Window = None,
) -> tuple[float, float]:
    """Return the Neck Injury Criterion NICmax and its time (Boström et al. 1996).

    ``NIC(t) = 0.2 a_rel(t) + v_rel(t)^2`` with ``a_rel = a_T1,x - a_head,x`` and
    ``v_rel = v_T1,x - v_head,x`` (UN GTR No. 7, Euro NCAP). Without the velocities,
    ``v_rel`` is the trapezoidal integral of ``a_rel`` from ``t[0]``, where the relative
    velocity is taken as zero. Euro NCAP filters both accelerations with CFC 60.

    Args:
        t: uniform time base [s].
        a_head_x: head centre-of-gravity x-acceleration, vehicle frame, forward [m/s²].
        a_t1_x: T1 x-acceleration, vehicle frame, forward [m/s²].
        v_head_x: head x-velocity [m/s]; give both velocities or neither.
        v_t1_x: T1 x-velocity [m/s].
        window: ``(start, end)`` [s] to search; default the first 150 ms
            (``(t[0], t[0] + 0.150)``); Euro NCAP searches ``(0, T-HRC(end))``.

    Returns:
        ``(NICmax [m²/s²], time of the maximum [s])``.
    """
    if (v_head_x is None) != (v_t1_x is None):
        raise ChannelError("nic: give both v_head_x and v_t1_x, or neither")
    if v_head_x is None:
        t, (a_head, a_t1) = _channels(t, a_head_x=a_head_x, a_t1_x=a_t1_x)
        a_rel = a_t1 - a_head
        v_rel = _cumulative_trapezoid(a_rel, _step(t))
    else:
        t, (a_head, a_t1, v_head, v_t1) = _channels(
            t, a_head_x=a_head_x, a_t1_x=a_t1_x, v_head_x=v_head_x, v_t1_x=v_t1_x
        )
        a_rel = a_t1 - a_head
        v_rel = v_t1 - v_head
    mask = _window(t, window, NIC_DEFAULT_DURATION)
    return _argmax(t, 0.2 * a_rel + v_rel * v_rel, mask)


def nkm(
    t: np.ndarray,
    fx_upper_neck: np.ndarray,
    my_upper_neck: np.ndarray,
    intercepts: NkmIntercepts = SCHMITT_2002,
    window: Window = None,
) -> dict[str, tuple[float, float]]:
    """Return the Nkm neck criterion (Schmitt et al. 2002).

    ``Nkm(t) = Fx(t) / Fint + My(t) / Mint`` with the intercept of the sign each load
    has. Each sample counts for the one of the four modes its signs select: NFA (flexion,
    anterior shear), NFP (flexion, posterior), NEA (extension, anterior), NEP (extension,
    posterior); zero counts as positive. Euro NCAP filters the loads with CFC 600.

    Args:
        t: uniform time base [s].
        fx_upper_neck: shear force on the head at the occipital condyles, J211 [N].
        my_upper_neck: moment on the head at the occipital condyles, J211 [N·m].
        intercepts: the four intercepts; default Schmitt et al. 2002 (845 N both ways,
            88.1 N·m flexion, 47.5 N·m extension).
        window: ``(start, end)`` [s]; Euro NCAP uses ``(0, T-HRC(end))``. Default: all.

    Returns:
        ``{"NFA", "NFP", "NEA", "NEP", "max"}`` to ``(peak, time [s])``; a mode that
        never occurs has peak 0 at the window start; ``"max"`` is the largest mode.
    """
    t, (fx, my) = _channels(t, fx_upper_neck=fx_upper_neck, my_upper_neck=my_upper_neck)
    mask = _window(t, window, None)
    return _quadrants(
        t,
        fx,
        my,
        mask,
        (intercepts.shear_anterior, intercepts.shear_posterior),
        (intercepts.flexion, intercepts.extension),
        {"NFA": (True, True), "NFP": (False, True), "NEA": (True, False), "NEP": (False, False)},
    )


def nij(
    t: np.ndarray,
    fz: np.ndarray,
    my: np.ndarray,
    intercepts: NijIntercepts = FMVSS208_HIII_50M,
    window: Window = None,
) -> dict[str, tuple[float, float]]:
    """Return the Nij neck criterion (FMVSS 208 S6.6).

    ``Nij(t) = Fz(t) / Fzc + My(t) / Myc`` with the intercept of the sign each load has.
    Each sample counts for the one of the four modes its signs select: NTE (tension,
    extension), NTF (tension, flexion), NCE (compression, extension), NCF (compression,
    flexion); zero counts as positive. FMVSS 208 filters the loads with CFC 600.

    Args:
        t: uniform time base [s].
        fz: axial force on the head at the occipital condyles, tension positive [N].
        my: moment on the head about the occipital condyles, flexion positive [N·m]; for
            a dummy load cell first apply ``My_oc = My - D Fx`` (D = 0.01778 m, HIII 50M).
        intercepts: the four intercepts; default the FMVSS 208 Hybrid III 50th male
            in-position values (6806 N, 6160 N, 310 N·m, 135 N·m).
        window: ``(start, end)`` [s]; default all of the record.

    Returns:
        ``{"NTE", "NTF", "NCE", "NCF", "max"}`` to ``(peak, time [s])``; a mode that
        never occurs has peak 0 at the window start; ``"max"`` is the largest mode.
    """
    t, (fz, my) = _channels(t, fz=fz, my=my)
    mask = _window(t, window, None)
    return _quadrants(
        t,
        fz,
        my,
        mask,
        (intercepts.tension, intercepts.compression),
        (intercepts.flexion, intercepts.extension),
        {"NTE": (True, False), "NTF": (True, True), "NCE": (False, False), "NCF": (False, True)},
    )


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
    t, (a,) = _channels(t, a_resultant_g=a_resultant_g)
    if not (math.isfinite(max_window) and max_window > 0.0):
        raise ChannelError(f"hic: max_window is {max_window!r}; it must be a finite number > 0 [s]")
    dt = _step(t)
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
    cumulative = _cumulative_trapezoid(a, dt)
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
    t, (head, torso) = _channels(t, head_angle=head_angle, torso_angle=torso_angle)
    mask = _window(t, window, None)
    relative = head - torso
    return _argmax(t, relative - relative[np.argmax(mask)], mask)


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
        t, (x,) = _channels(t, x_head=x_head)
        v = np.gradient(x, _step(t), edge_order=2)
    else:
        t, (x, v) = _channels(t, x_head=x_head, v_head_x=v_head_x)
    rearmost = int(np.argmin(x))
    if rearmost == t.size - 1:
        raise ChannelError(
            f"head_rebound_velocity: the head is still moving rearward at the end of the "
            f"record (t = {t[-1]:.6g} s); no rebound to measure"
        )
    mask = np.arange(t.size) >= rearmost
    return _argmax(t, v, mask)


def head_restraint_contact(
    t: np.ndarray, contact_force: np.ndarray, threshold: float = 1.0
) -> tuple[float, float] | None:
    """Return the start and end of the first head-restraint contact (T-HRC).

    Contact is a force above ``threshold``; each crossing time is interpolated linearly
    between the samples either side of it. A contact under way at the first (last)
    sample starts (ends) there.

    Args:
        t: uniform time base [s].
        contact_force: magnitude of the head-restraint contact force [N].
        threshold: force above which the head is in contact [N]; default 1 N.

    Returns:
        ``(T-HRC(start) [s], T-HRC(end) [s])``, or ``None`` if there is no contact.
    """
    t, (f,) = _channels(t, contact_force=contact_force)
    if not (math.isfinite(threshold) and threshold >= 0.0):
        raise ChannelError(
            f"head_restraint_contact: threshold is {threshold!r}; it must be finite and >= 0 [N]"
        )
    above = f > threshold
    if not above.any():
        return None
    first = int(np.argmax(above))
    after = ~above[first:]
    last = first + int(np.argmax(after)) - 1 if after.any() else t.size - 1
    return _crossing(t, f, first - 1, threshold), _crossing(t, f, last, threshold)


def _crossing(t: np.ndarray, f: np.ndarray, i: int, level: float) -> float:
    """Time at which ``f`` crosses ``level`` between samples ``i`` and ``i + 1``."""
    if i < 0:
        return float(t[0])
    if i >= t.size - 1:
        return float(t[-1])
    return float(t[i] + (level - f[i]) / (f[i + 1] - f[i]) * (t[i + 1] - t[i]))


def _quadrants(
    t: np.ndarray,
    force: np.ndarray,
    moment: np.ndarray,
    mask: np.ndarray,
    force_intercepts: tuple[float, float],
    moment_intercepts: tuple[float, float],
    modes: dict[str, tuple[bool, bool]],
) -> dict[str, tuple[float, float]]:
    """Peak of ``|F| / Fc + |M| / Mc`` per sign quadrant ``(F >= 0, M >= 0)``."""
    force_positive = force >= 0.0
    moment_positive = moment >= 0.0
    force_part = np.abs(force) / np.where(force_positive, *force_intercepts)
    total = force_part + np.abs(moment) / np.where(moment_positive, *moment_intercepts)
    result = {}
    for name, (f_sign, m_sign) in modes.items():
        active = (force_positive == f_sign) & (moment_positive == m_sign)
        result[name] = _argmax(t, np.where(active, total, 0.0), mask)
    result["max"] = max(result.values(), key=lambda item: item[0])
    return result


def _argmax(t: np.ndarray, x: np.ndarray, mask: np.ndarray) -> tuple[float, float]:
    index = int(np.argmax(np.where(mask, x, -np.inf)))
    return float(x[index]), float(t[index])


def _step(t: np.ndarray) -> float:
    return float((t[-1] - t[0]) / (t.size - 1))


def _cumulative_trapezoid(x: np.ndarray, dt: float) -> np.ndarray:
    """Return the running trapezoidal integral of samples ``x`` a step ``dt`` apart, from 0.

    Bit-identical to ``scipy.integrate.cumulative_trapezoid(x, dx=dt, initial=0)``, which
    is not called because importing ``scipy.integrate`` takes 1.2-1.6 s (it pulls in
    ``scipy.optimize``, ``scipy.special`` and ``scipy.sparse``, which a run does not load
    otherwise).
    """
    out = np.empty_like(x)
    out[0] = 0.0
    np.cumsum(0.5 * dt * (x[1:] + x[:-1]), out=out[1:])
    return out


def _channels(t: np.ndarray, **channels: np.ndarray) -> tuple[np.ndarray, list[np.ndarray]]:
    """Validate a time base and channels; return them as float arrays."""
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < 3:
        raise ChannelError(f"time base has shape {t.shape}; a 1-D array of >= 3 samples is needed")
    if not np.isfinite(t).all():
        raise ChannelError(f"time base sample {int(np.argmin(np.isfinite(t)))} is not finite")
    steps = np.diff(t)
    dt = _step(t)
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


def _window(t: np.ndarray, window: Window, default_duration: float | None) -> np.ndarray:
    """Boolean mask of the samples in ``window`` (or ``[t0, t0 + default_duration]``)."""
    if window is None:
        if default_duration is None:
            return np.ones(t.size, dtype=bool)
        window = (float(t[0]), float(t[0]) + default_duration)
    start, end = (float(w) for w in window)
    tol = TIME_RTOL * _step(t)
    if not (math.isfinite(start) and math.isfinite(end) and start < end):
        raise ChannelError(f"window is {window!r}; it must be (start, end) with start < end [s]")
    if start < t[0] - tol or end > t[-1] + tol:
        raise ChannelError(
            f"window ({start:.6g}, {end:.6g}) s is not inside the record "
            f"[{t[0]:.6g}, {t[-1]:.6g}] s; the series is too short for the window"
        )
    mask = (t >= start - tol) & (t <= end + tol)
    if mask.sum() < 2:
        raise ChannelError(f"window ({start:.6g}, {end:.6g}) s holds fewer than 2 samples")
    return mask
