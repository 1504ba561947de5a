"""Injury criteria of a simulation result, filtered as each criterion's definition requires.

:func:`criteria_channels` derives the channels the criteria are computed from; the
recorder adds them to every :class:`~rearimpact.results.result.Result`:

- ``head_cg_a{x,y,z}_m_s2``: inertial acceleration of the head mass centre in the head's
  SAE J211 axes (x forward, y right, z down), gravity not included [m/s²]: what a head
  accelerometer triad reads once its 1 g offset is zeroed at rest.
- ``head_cg_ax_vehicle_m_s2``, ``head_cg_vx_vehicle_m_s``: inertial acceleration [m/s²] and
  velocity [m/s] of the head mass centre along the vehicle's x axis (forward).
- ``t1_ax_vehicle_m_s2``, ``t1_vx_vehicle_m_s``: the same for T1, taken as the top of the
  upper torso: the centre of the ``lower_neck`` joint (a point of the ``chest`` body).

Head-to-T1 rotation is ``head_chest_rotation_deg`` (:mod:`rearimpact.analysis.sagittal`): T1 is on
the chest body. Section loads are the ``upper_neck_*``, ``lower_neck_*`` and ``lumbar_*``
channels (:mod:`rearimpact.engine.section_forces`, J211 axes).

:func:`injury_criteria` computes, with the filter and window of each definition:

========================  =========================================  ========  ==========
criterion                 channels                                   filter    window
========================  =========================================  ========  ==========
NIC (Boström 1996)        head CG, T1 x-acceleration (vehicle)       CFC 60    W
Nkm (Schmitt 2002)        upper neck Fx, My                          CFC 600   W
Nij (FMVSS 208)           upper neck Fz, My                          CFC 600   record
HIC15, HIC36 (FMVSS 208)  head CG acceleration resultant             CFC 1000  record
T1 x-acceleration peak    T1 x-acceleration (vehicle)                CFC 60    W
neck load peaks           upper/lower neck, lumbar Fx, Fz, My        CFC 600   W
head-to-torso rotation    head_chest_rotation_deg (FMVSS 202a 12°)   none      record
head rebound velocity     head CG x-velocity relative to the vehicle none      record
T-HRC start / end         headrest contact force > 1 N               none      record
========================  =========================================  ========  ==========

W, the Euro NCAP whiplash window, runs from the start of the record to the end of the
first head-restraint contact, T-HRC(end); without head-restraint contact it is the first
150 ms (the default NIC window of UN GTR No. 7). Angles and the rebound velocity come
from the exact body kinematics, so no filter applies. Filtering a simulated channel only
removes content above the class's corner, as it would from a test channel.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field

import numpy as np

from rearimpact.analysis.criteria import (
    NIC_DEFAULT_DURATION,
    TIME_RTOL,
    head_rebound_velocity,
    head_restraint_contact,
    head_torso_rotation_peak,
    hic,
    nic,
    nij,
    nkm,
    peak,
)
from rearimpact.analysis.filters import cfc_filter
from rearimpact.constants import G
from rearimpact.exceptions import ChannelError
from rearimpact.model.roles import Roles
from rearimpact.results.result import Result

__all__ = [
    "HEADREST_CHANNEL",
    "CriterionValue",
    "InjuryCriteria",
    "criteria_channels",
    "injury_criteria",
]

HEADREST_CHANNEL = "headrest_force_N"
T1_JOINT = "lower_neck"
"""Joint role whose centre is T1."""
HEAD_LINK = "head"
"""Link role of the head."""
SECTION_LOADS = ("upper_neck", "lower_neck", "lumbar")
_J211 = np.array([1.0, -1.0, -1.0])

Window = tuple[float, float] | None


def criteria_channels(result: Result) -> dict[str, np.ndarray]:
    """Return the head and T1 kinematic channels of the module docstring.

    Channels of links or joints the occupant lacks are left out.
    """
    out: dict[str, np.ndarray] = {}
    names, joints = list(result.body_names), list(result.joint_names)
    roles = Roles.from_metadata(result.metadata)
    head, t1 = roles.link(HEAD_LINK), roles.joint(T1_JOINT)
    if head in names:
        b = names.index(head)
        _, com_v, com_a = result.com_kinematics("R")
        local = np.einsum("tji,tj->ti", result.body_rotation[:, b], com_a[:, b]) * _J211
        for i, axis in enumerate("xyz"):
            out[f"head_cg_a{axis}_m_s2"] = local[:, i].copy()
        out["head_cg_ax_vehicle_m_s2"] = com_a[:, b, 0].copy()
        out["head_cg_vx_vehicle_m_s"] = com_v[:, b, 0].copy()
    if t1 in joints:
        j = joints.index(t1)
        _, joint_v, joint_a = result.joint_kinematics("R")
        out["t1_ax_vehicle_m_s2"] = joint_a[:, j, 0].copy()
        out["t1_vx_vehicle_m_s"] = joint_v[:, j, 0].copy()
    return out


@dataclass(frozen=True)
class CriterionValue:
    """One computed criterion.

    Attributes:
        name: key, e.g. ``"NIC"``.
        value: the value, in ``unit``.
        unit: unit of ``value`` (``""`` if dimensionless).
        time: when the value occurs [s], or None.
        filter: CFC class applied to the inputs, or ``"none"``.
        window: ``(start, end)`` searched [s], or None for the whole record.
        note: reference and any detail (mode, limit).
    """

    name: str
    value: float
    unit: str
    time: float | None
    filter: str
    window: Window
    note: str = ""

    def line(self) -> str:
        """One formatted summary line."""
        at = "" if self.time is None else f" at {self.time * 1e3:6.1f} ms"
        span = "record" if self.window is None else (
            f"{self.window[0] * 1e3:.0f}-{self.window[1] * 1e3:.1f} ms")
        unit = f" {self.unit}" if self.unit else ""
        detail = f"{self.filter}, {span}" + (f"; {self.note}" if self.note else "")
        return f"  {self.name:<26} {self.value:10.4g}{unit:<7}{at:<12} ({detail})"


@dataclass(frozen=True)
class InjuryCriteria:
    """The criteria of one result.

    Attributes:
        values: computed criteria by name, in computation order.
        unavailable: criteria that could not be computed, with the reason.
        window: the whiplash window W [s] (module docstring).
    """

    values: dict[str, CriterionValue]
    unavailable: dict[str, str] = field(default_factory=dict)
    window: Window = None

    def as_dict(self) -> dict[str, float]:
        """Return ``{name: value}`` of the computed criteria."""
        return {name: c.value for name, c in self.values.items()}

    def summary_lines(self) -> list[str]:
        """Return the formatted criteria, then one line per unavailable criterion."""
        lines = ["injury criteria (loads in SAE J211 axes, on the distal part):"]
        for name, c in self.values.items():
            pair = self.values.get(name.removesuffix(" max") + " min")
            if name.endswith(" min") and name.removesuffix(" min") + " max" in self.values:
                continue
            lines.append(_pair_line(c, pair) if name.endswith(" max") and pair else c.line())
        lines += [f"  {name:<26} not available: {why}" for name, why in self.unavailable.items()]
        return lines


def _pair_line(hi: CriterionValue, lo: CriterionValue) -> str:
    """One line for a peak pair ``<channel> max`` / ``<channel> min``."""
    span = "record" if hi.window is None else (
        f"{hi.window[0] * 1e3:.0f}-{hi.window[1] * 1e3:.1f} ms")
    name = hi.name.removesuffix(" max")
    return (f"  {name:<26} {hi.value:+10.4g} / {lo.value:+.4g} {hi.unit} at "
            f"{hi.time * 1e3:.1f} / {lo.time * 1e3:.1f} ms ({hi.filter}, {span})")


class _Collector:
    """Accumulate criteria; a ChannelError makes a criterion unavailable (or is raised)."""

    def __init__(self, strict: bool) -> None:
        self.strict = strict
        self.values: dict[str, CriterionValue] = {}
        self.unavailable: dict[str, str] = {}

    def add(self, names: tuple[str, ...], compute: Callable[..., Iterable[CriterionValue]],
            *args) -> None:
        """Add the values of ``compute(*args)``, or mark ``names`` unavailable."""
        try:
            values = list(compute(*args))
        except ChannelError as exc:
            if self.strict:
                raise
            for name in names:
                self.unavailable[name] = str(exc)
            return
        self.values.update((value.name, value) for value in values)


def _uniform_step(t: np.ndarray) -> float:
    dt = float((t[-1] - t[0]) / (t.size - 1))
    spread = float(np.max(np.abs(np.diff(t) - dt)))
    if spread > TIME_RTOL * dt:
        raise ChannelError(
            f"injury criteria: the result's time base is not uniform (largest step deviation "
            f"{spread:.3g} s against a mean step of {dt:.6g} s, allowed relative "
            f"{TIME_RTOL:g}); resample first"
        )
    return dt


def _filtered(result: Result, name: str, dt: float, cfc: int) -> np.ndarray:
    """Channel ``name`` filtered with CFC ``cfc``; errors name the channel."""
    if name not in result.channels:
        raise ChannelError(f"the result has no channel '{name}'")
    try:
        return cfc_filter(result.channels[name], dt, cfc)
    except ChannelError as exc:
        raise ChannelError(f"channel {name}: {exc}") from exc


def _whiplash_window(result: Result, collect: _Collector) -> Window:
    """W: record start to T-HRC(end), or the first 150 ms without contact."""
    t = result.time
    contact = None
    if HEADREST_CHANNEL in result.channels:
        def contact_times():
            nonlocal contact
            contact = head_restraint_contact(t, result.channels[HEADREST_CHANNEL])
            if contact is None:
                return []
            return [CriterionValue(name, when, "s", None, "none", None,
                                   "first head-restraint contact, force > 1 N")
                    for name, when in (("T-HRC start", contact[0]), ("T-HRC end", contact[1]))]

        collect.add(("T-HRC start", "T-HRC end"), contact_times)
    t0 = float(t[0])
    if contact is not None and contact[1] > t0:
        return t0, contact[1]
    return t0, t0 + NIC_DEFAULT_DURATION


def injury_criteria(result: Result, strict: bool = False) -> InjuryCriteria:
    """Compute every criterion of the module docstring that the result's channels allow.

    Args:
        result: a simulation result (uniform time base).
        strict: raise the first :class:`ChannelError` instead of listing the criterion
            as unavailable.

    Returns:
        The criteria; those that could not be computed (missing channel, non-finite
        sample, sample rate too low for the filter, record too short for the window, no
        rebound) are in ``unavailable`` with the reason.

    Raises:
        ChannelError: the time base is not uniform; with ``strict``, any criterion error.
    """
    t = np.asarray(result.time, dtype=float)
    dt = _uniform_step(t)
    collect = _Collector(strict)
    run = _Inputs(result, t, dt, _whiplash_window(result, collect))
    collect.add(("NIC",), _nic, run)
    collect.add(("Nkm",), _nkm, run)
    collect.add(("Nij",), _nij, run)
    collect.add(("HIC15",), _hic, run, 0.015)
    collect.add(("HIC36",), _hic, run, 0.036)
    collect.add(("T1 x-acceleration",), _t1_acceleration, run)
    collect.add(("head-to-torso rotation",), _head_torso_rotation, run)
    for section in SECTION_LOADS:
        collect.add((f"{section} loads",), _section_loads, run, section)
    collect.add(("head rebound velocity",), _head_rebound, run)
    return InjuryCriteria(collect.values, collect.unavailable, run.window)


@dataclass(frozen=True)
class _Inputs:
    """What every criterion reads: the result, its time base [s], step [s], window W."""

    result: Result
    t: np.ndarray
    dt: float
    window: Window

    def filtered(self, name: str, cfc: int) -> np.ndarray:
        """Channel ``name`` filtered with CFC ``cfc``; errors name the channel."""
        return _filtered(self.result, name, self.dt, cfc)


def _nic(run: _Inputs) -> Iterator[CriterionValue]:
    f, w = run.filtered, run.window
    value, at = nic(run.t, f("head_cg_ax_vehicle_m_s2", 60), f("t1_ax_vehicle_m_s2", 60),
                    window=w)
    yield CriterionValue("NIC", value, "m²/s²", at, "CFC 60", w,
                         "Boström et al. 1996; v_rel integrated from t0")


def _nkm(run: _Inputs) -> Iterator[CriterionValue]:
    f, w = run.filtered, run.window
    modes = nkm(run.t, f("upper_neck_fx_N", 600), f("upper_neck_my_Nm", 600), window=w)
    mode = next(k for k, v in modes.items() if k != "max" and v == modes["max"])
    yield CriterionValue("Nkm", modes["max"][0], "", modes["max"][1], "CFC 600", w,
                         f"Schmitt et al. 2002, mode {mode}, intercepts 845 N, "
                         "88.1 / 47.5 N·m")


def _nij(run: _Inputs) -> Iterator[CriterionValue]:
    f = run.filtered
    modes = nij(run.t, f("upper_neck_fz_N", 600), f("upper_neck_my_Nm", 600))
    mode = next(k for k, v in modes.items() if k != "max" and v == modes["max"])
    yield CriterionValue("Nij", modes["max"][0], "", modes["max"][1], "CFC 600", None,
                         f"FMVSS 208 HIII 50M intercepts, mode {mode}")


def _hic(run: _Inputs, span: float) -> Iterator[CriterionValue]:
    axes = np.column_stack([run.filtered(f"head_cg_a{axis}_m_s2", 1000) for axis in "xyz"])
    value, t1, t2 = hic(run.t, np.linalg.norm(axes, axis=1) / G, span)
    yield CriterionValue(f"HIC{span * 1e3:.0f}", value, "", t1, "CFC 1000", None,
                         f"FMVSS 208; interval {t1 * 1e3:.1f}-{t2 * 1e3:.1f} ms")


def _t1_acceleration(run: _Inputs) -> Iterator[CriterionValue]:
    value, at = peak(run.t, run.filtered("t1_ax_vehicle_m_s2", 60), run.window)
    yield CriterionValue("T1 x-acceleration", value / G, "g", at, "CFC 60", run.window,
                         "Euro NCAP whiplash")


def _section_loads(run: _Inputs, section: str) -> Iterator[CriterionValue]:
    t, w = run.t, run.window
    for comp, unit in (("fx", "N"), ("fz", "N"), ("my", "N·m")):
        x = run.filtered(f"{section}_{comp}_{unit.replace('·', '')}", 600)
        hi, t_hi = peak(t, x, w)
        lo, t_lo = peak(t, -x, w)
        yield CriterionValue(f"{section} {comp} max", hi, unit, t_hi, "CFC 600", w,
                             "J211 axes, load on the distal part")
        yield CriterionValue(f"{section} {comp} min", -lo, unit, t_lo, "CFC 600", w,
                             "J211 axes, load on the distal part")


def _head_torso_rotation(run: _Inputs) -> Iterator[CriterionValue]:
    channels = run.result.channels
    if "head_chest_rotation_deg" not in channels:
        raise ChannelError("the result has no channel 'head_chest_rotation_deg'")
    rel = np.radians(channels["head_chest_rotation_deg"])
    value, at = head_torso_rotation_peak(run.t, rel, np.zeros_like(rel))
    yield CriterionValue("head-to-torso rotation", math.degrees(value), "deg", at, "none",
                         None, "rearward positive; FMVSS 202a limit 12°")


def _head_rebound(run: _Inputs) -> Iterator[CriterionValue]:
    result = run.result
    names, head = list(result.body_names), Roles.from_metadata(result.metadata).link(HEAD_LINK)
    if head not in names:
        raise ChannelError(f"the result has no body '{head}' (role '{HEAD_LINK}')")
    b = names.index(head)
    value, at = head_rebound_velocity(run.t, result.com_position[:, b, 0],
                                      result.com_velocity[:, b, 0])
    yield CriterionValue("head rebound velocity", value, "m/s", at, "none", None,
                         "head CG, relative to the vehicle, after the rearmost excursion")
