"""Neck criteria: NIC (Boström 1996), Nkm (Schmitt 2002) and Nij (FMVSS 208).

Formulas of sampled time histories (conventions and errors:
:mod:`rearimpact.analysis.criteria.series`), and their registration: NIC from the head
and T1 x-accelerations along the vehicle's x axis (CFC 60, window W), Nkm from the
upper-neck Fx and My (CFC 600, W), Nij from the upper-neck Fz and My (CFC 600, record).
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from rearimpact.analysis.criteria.registry import (
    RECORD,
    WHIPLASH,
    Criterion,
    CriterionValue,
    Inputs,
)
from rearimpact.analysis.criteria.series import (
    NIC_DEFAULT_DURATION,
    Window,
    argmax_in,
    checked_channels,
    cumulative_trapezoid,
    step,
    window_mask,
)
from rearimpact.exceptions import ChannelError, ScenarioError

__all__ = [
    "FMVSS208_HIII_50M",
    "SCHMITT_2002",
    "NijIntercepts",
    "NkmIntercepts",
    "nic",
    "nij",
    "nkm",
]


def _check_intercepts(intercepts: NkmIntercepts | NijIntercepts) -> None:
    """Raise ScenarioError unless every field of ``intercepts`` is finite and > 0."""
    for name, value in vars(intercepts).items():
        number = isinstance(value, int | float) and not isinstance(value, bool)
        if not (number and math.isfinite(value) and value > 0.0):
            raise ScenarioError(
                f"{type(intercepts).__name__}.{name} = {value!r}; allowed: a finite number > 0"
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
        t, (a_head, a_t1) = checked_channels(t, a_head_x=a_head_x, a_t1_x=a_t1_x)
        a_rel = a_t1 - a_head
        v_rel = cumulative_trapezoid(a_rel, step(t))
    else:
        t, (a_head, a_t1, v_head, v_t1) = checked_channels(
            t, a_head_x=a_head_x, a_t1_x=a_t1_x, v_head_x=v_head_x, v_t1_x=v_t1_x
        )
        a_rel = a_t1 - a_head
        v_rel = v_t1 - v_head
    mask = window_mask(t, window, NIC_DEFAULT_DURATION)
    return argmax_in(t, 0.2 * a_rel + v_rel * v_rel, mask)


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
    t, (fx, my) = checked_channels(t, fx_upper_neck=fx_upper_neck, my_upper_neck=my_upper_neck)
    mask = window_mask(t, window, None)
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
    t, (fz, my) = checked_channels(t, fz=fz, my=my)
    mask = window_mask(t, window, None)
    return _quadrants(
        t,
        fz,
        my,
        mask,
        (intercepts.tension, intercepts.compression),
        (intercepts.flexion, intercepts.extension),
        {"NTE": (True, False), "NTF": (True, True), "NCE": (False, False), "NCF": (False, True)},
    )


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
        result[name] = argmax_in(t, np.where(active, total, 0.0), mask)
    result["max"] = max(result.values(), key=lambda item: item[0])
    return result


def _mode(modes: dict[str, tuple[float, float]]) -> str:
    """The name of the mode that gives ``modes["max"]``."""
    return next(k for k, v in modes.items() if k != "max" and v == modes["max"])


def _nic(c: Criterion, run: Inputs) -> Iterator[CriterionValue]:
    head, t1 = c.channels
    value, at = nic(run.t, c.filtered(run, head), c.filtered(run, t1), window=c.span(run))
    yield c.value(run, value, at)


def _nkm(c: Criterion, run: Inputs) -> Iterator[CriterionValue]:
    fx, my = c.channels
    modes = nkm(run.t, c.filtered(run, fx), c.filtered(run, my), window=c.span(run))
    yield c.value(run, *modes["max"], note=c.note.format(mode=_mode(modes)))


def _nij(c: Criterion, run: Inputs) -> Iterator[CriterionValue]:
    fz, my = c.channels
    modes = nij(run.t, c.filtered(run, fz), c.filtered(run, my))
    yield c.value(run, *modes["max"], note=c.note.format(mode=_mode(modes)))


CRITERIA = (
    Criterion(
        "NIC",
        "m²/s²",
        ("head_cg_ax_vehicle_m_s2", "t1_ax_vehicle_m_s2"),
        60,
        WHIPLASH,
        _nic,
        "Boström et al. 1996; v_rel integrated from t0",
    ),
    Criterion(
        "Nkm",
        "",
        ("upper_neck_fx_N", "upper_neck_my_Nm"),
        600,
        WHIPLASH,
        _nkm,
        "Schmitt et al. 2002, mode {mode}, intercepts 845 N, 88.1 / 47.5 N·m",
    ),
    Criterion(
        "Nij",
        "",
        ("upper_neck_fz_N", "upper_neck_my_Nm"),
        600,
        RECORD,
        _nij,
        "FMVSS 208 HIII 50M intercepts, mode {mode}",
        limit="1.0 (FMVSS 208 S6.6)",
    ),
)
"""The criteria of this family, in the order a run lists them."""
