"""The quantities a rating protocol scores, each from a result with its filter and window.

A protocol file (:mod:`rearimpact.rating.protocol`) names a criterion's ``measure`` from
:data:`MEASURES`, its CFC class (filtered measures only) and its window: ``"t_hrc_end"``
(from the start of the record to the end of the first head-restraint contact, or the first
150 ms without one, :mod:`rearimpact.analysis.injury`) or ``"record"``. Every measure is a
magnitude that grows as the seat does worse (``upper_neck_fx_rearward`` is ``max(-Fx)``),
so one rule scores them all: lower is better.

The two acceleration measures (``nic``, ``t1_x_acceleration``) read x-accelerations in
the frame the protocol file names (``frame``, :data:`FRAMES`): ``"sensor"``, each along
its dummy accelerometer's own x axis (the head's along the head frame's x, the
``head_cg_ax_m_s2`` channel; T1's along the T1 (chest) frame's x, ``t1_ax_t1_m_s2``), as
the protocols state them, or ``"vehicle"``, both along the vehicle's x
(``head_cg_ax_vehicle_m_s2``, ``t1_ax_vehicle_m_s2``).

A value whose extreme lies at the record's last sample is flagged (:attr:`Value.flag`):
the true extreme may lie after the record ends. A head still moving rearward at the end
gives no rebound: ``head_rebound_velocity`` is then 0, flagged.

=========================  =======  ========  ===============================================
measure                    unit     filtered  value
=========================  =======  ========  ===============================================
nic                        m2/s2    yes       NICmax (Boström 1996), head CG and T1 x
nkm                        -        yes       Nkm (Schmitt 2002) of upper-neck Fx, My
t1_x_acceleration          g        yes       peak forward T1 x-acceleration
upper_neck_fx_forward      N        yes       max(+Fx) on the head (J211), 0 if never > 0
upper_neck_fx_rearward     N        yes       max(-Fx)
upper_neck_fx_magnitude    N        yes       max(|Fx|)
upper_neck_fz_tension      N        yes       max(+Fz), tension
upper_neck_my_extension    N·m      yes       max(-My)
upper_neck_my_flexion      N·m      yes       max(+My)
lower_neck_fx_magnitude    N        yes       max(|Fx|) of the lower neck
lower_neck_my_extension    N·m      yes       max(-My) of the lower neck
lower_neck_my_flexion      N·m      yes       max(+My) of the lower neck
head_rebound_velocity      m/s      no        peak forward head velocity after its rearmost point
t_hrc_start                ms       no        start of the first head-restraint contact
seatback_deflection        deg      no        peak rearward seatback rotation (0: rigid seat)
=========================  =======  ========  ===============================================

Values below zero count as zero (Euro NCAP: "values below zero count as zero"). Without
head-restraint contact, ``t_hrc_start`` has no value (``None``): the contact never starts.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rearimpact.analysis.criteria import (
    NIC_DEFAULT_DURATION,
    head_rebound_velocity,
    head_restraint_contact,
    nic,
    nkm,
)
from rearimpact.analysis.filters import cfc_filter
from rearimpact.analysis.injury import HEADREST_CHANNEL
from rearimpact.constants import G
from rearimpact.exceptions import ChannelError
from rearimpact.model.roles import Roles
from rearimpact.results.result import Result

FILTER_CLASSES = (60, 180, 600, 1000)
"""CFC classes a protocol may name (SAE J211-1)."""
WINDOWS = ("t_hrc_end", "record")
"""Windows a protocol may name (module docstring)."""
FRAMES = {  # frame -> (head CG x channel, T1 x channel)
    "sensor": ("head_cg_ax_m_s2", "t1_ax_t1_m_s2"),
    "vehicle": ("head_cg_ax_vehicle_m_s2", "t1_ax_vehicle_m_s2"),
}
"""Frames of the x-accelerations a protocol may name for a framed measure (module
docstring)."""


@dataclass(frozen=True)
class Measure:
    """What a measure is: its unit, whether it is filtered, and the channels it reads."""

    unit: str
    filtered: bool
    description: str
    framed: bool = False


MEASURES: dict[str, Measure] = {
    "nic": Measure("m2/s2", True, "NICmax, head CG and T1 x-acceleration", framed=True),
    "nkm": Measure("", True, "Nkm, upper-neck Fx and My"),
    "t1_x_acceleration": Measure("g", True, "peak T1 x-acceleration", framed=True),
    "upper_neck_fx_forward": Measure("N", True, "upper-neck max(+Fx)"),
    "upper_neck_fx_rearward": Measure("N", True, "upper-neck max(-Fx)"),
    "upper_neck_fx_magnitude": Measure("N", True, "upper-neck max(|Fx|)"),
    "upper_neck_fz_tension": Measure("N", True, "upper-neck max(+Fz)"),
    "upper_neck_my_extension": Measure("N·m", True, "upper-neck max(-My)"),
    "upper_neck_my_flexion": Measure("N·m", True, "upper-neck max(+My)"),
    "lower_neck_fx_magnitude": Measure("N", True, "lower-neck max(|Fx|)"),
    "lower_neck_my_extension": Measure("N·m", True, "lower-neck max(-My)"),
    "lower_neck_my_flexion": Measure("N·m", True, "lower-neck max(+My)"),
    "head_rebound_velocity": Measure("m/s", False, "head rebound velocity"),
    "t_hrc_start": Measure("ms", False, "start of head-restraint contact"),
    "seatback_deflection": Measure("deg", False, "peak seatback rotation"),
}
"""Every measure a protocol may name (module docstring)."""

_SECTION = {  # measure -> (channel, sign, magnitude)
    "upper_neck_fx_forward": ("upper_neck_fx_N", 1.0, False),
    "upper_neck_fx_rearward": ("upper_neck_fx_N", -1.0, False),
    "upper_neck_fx_magnitude": ("upper_neck_fx_N", 1.0, True),
    "upper_neck_fz_tension": ("upper_neck_fz_N", 1.0, False),
    "upper_neck_my_extension": ("upper_neck_my_Nm", -1.0, False),
    "upper_neck_my_flexion": ("upper_neck_my_Nm", 1.0, False),
    "lower_neck_fx_magnitude": ("lower_neck_fx_N", 1.0, True),
    "lower_neck_my_extension": ("lower_neck_my_Nm", -1.0, False),
    "lower_neck_my_flexion": ("lower_neck_my_Nm", 1.0, False),
}


@dataclass(frozen=True)
class Value:
    """One measured quantity.

    Attributes:
        value: the value in its measure's unit (``None``: no head-restraint contact).
        time: when it occurs [s], or None.
        series: (n,) the time history whose peak ``value`` is, in the same unit, or None.
        flag: why the value may not be the true extreme (module docstring), or None.
    """

    value: float | None
    time: float | None
    series: np.ndarray | None = None
    flag: str | None = None


class Run:
    """One result prepared for measuring: its time base, the contact and the window."""

    def __init__(self, result: Result) -> None:
        self.result = result
        self.t = np.asarray(result.time, dtype=float)
        self.dt = float((self.t[-1] - self.t[0]) / (self.t.size - 1))
        force = result.channels.get(HEADREST_CHANNEL)
        self.contact = None if force is None else head_restraint_contact(self.t, force)
        t0 = float(self.t[0])
        end = (
            self.contact[1]
            if self.contact is not None and self.contact[1] > t0
            else (t0 + NIC_DEFAULT_DURATION)
        )
        self.hrc_window = (t0, min(end, float(self.t[-1])))

    def window(self, name: str) -> tuple[float, float]:
        """Return the window ``name`` (:data:`WINDOWS`) [s]."""
        return self.hrc_window if name == "t_hrc_end" else (float(self.t[0]), float(self.t[-1]))

    def filtered(self, channel: str, cfc: int) -> np.ndarray:
        """Return ``channel`` filtered with CFC ``cfc``."""
        return cfc_filter(self.result.channels[channel], self.dt, cfc)

    def measure(self, name: str, cfc: int | None, window: str, frame: str | None = None) -> Value:
        """Return measure ``name`` (:data:`MEASURES`) with filter ``cfc`` over ``window``.

        ``frame`` (:data:`FRAMES`) is the frame of a framed measure's accelerations. The
        value is flagged when its extreme lies at the record's last sample.
        """
        value = self._measure(name, cfc, window, frame)
        at_end = value.time is not None and value.time >= self.t[-1] - 0.5 * self.dt
        if value.flag is None and at_end:
            return Value(
                value.value,
                value.time,
                value.series,
                f"extreme at the record's end (t = {1e3 * self.t[-1]:.1f} ms): the "
                "true extreme may lie after it",
            )
        return value

    def _measure(self, name: str, cfc: int | None, window: str, frame: str | None) -> Value:
        span = self.window(window)
        mask = (self.t >= span[0] - 1e-12) & (self.t <= span[1] + 1e-12)
        if name == "nic":
            head_channel, t1_channel = FRAMES[frame]
            head = self.filtered(head_channel, cfc)
            t1 = self.filtered(t1_channel, cfc)
            rel = t1 - head
            v_rel = np.concatenate(([0.0], np.cumsum(0.5 * self.dt * (rel[1:] + rel[:-1]))))
            value, at = nic(self.t, head, t1, window=span)
            return Value(max(value, 0.0), at, 0.2 * rel + v_rel * v_rel)
        if name == "nkm":
            modes = nkm(
                self.t,
                self.filtered("upper_neck_fx_N", cfc),
                self.filtered("upper_neck_my_Nm", cfc),
                window=span,
            )
            return Value(modes["max"][0], modes["max"][1])
        if name == "t1_x_acceleration":
            return _peak(self.t, self.filtered(FRAMES[frame][1], cfc) / G, mask)
        if name in _SECTION:
            channel, sign, magnitude = _SECTION[name]
            x = self.filtered(channel, cfc)
            return _peak(self.t, np.abs(x) if magnitude else sign * x, mask)
        if name == "head_rebound_velocity":
            return self._rebound()
        if name == "t_hrc_start":
            return Value(
                None if self.contact is None else self.contact[0] * 1e3,
                None if self.contact is None else self.contact[0],
            )
        if name == "seatback_deflection":
            rotation = self.result.channels.get("seatback_rotation_deg")
            if rotation is None:
                return Value(0.0, None, np.zeros_like(self.t))
            return _peak(self.t, np.asarray(rotation, dtype=float), mask)
        raise KeyError(name)

    def _rebound(self) -> Value:
        result = self.result
        names = list(result.body_names)
        b = names.index(Roles.from_metadata(result.metadata).link("head"))
        try:
            value, at = head_rebound_velocity(
                self.t, result.com_position[:, b, 0], result.com_velocity[:, b, 0]
            )
        except ChannelError:
            return Value(
                0.0,
                float(self.t[-1]),
                None,
                f"no rebound: the head is still moving rearward at the record's end "
                f"(t = {1e3 * self.t[-1]:.1f} ms)",
            )
        return Value(max(value, 0.0), at)


def _peak(t: np.ndarray, x: np.ndarray, mask: np.ndarray) -> Value:
    """The largest sample of ``x`` in ``mask`` (at least 0) and its time, with ``x``."""
    k = int(np.argmax(np.where(mask, x, -np.inf)))
    return Value(max(float(x[k]), 0.0), float(t[k]), x)
