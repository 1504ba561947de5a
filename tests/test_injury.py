"""Injury criteria of a Result: wiring, windows, filters, known answers and bad channels.

The results here are synthetic: two bodies (neck carried by ``lower_neck``, head by
``upper_neck``), axes parallel to the vehicle, the sled at rest, and every motion and load
a half-sine bump with closed-form velocity and position, so the expected criteria follow
by hand.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from rearimpact.analysis.criteria import SCHMITT_2002
from rearimpact.analysis.injury import criteria_channels, injury_criteria
from rearimpact.exceptions import ChannelError
from rearimpact.results.result import Result

G = 9.80665
A_T1, T_T1 = 100.0, 0.100  # T1 forward acceleration bump [m/s^2], [s], from t = 0
A_HEAD, S_HEAD, T_HEAD = 40.0, 0.0, 0.100  # head bump [m/s^2], start [s], length [s]
F0, M0, S_LOAD, T_LOAD = 300.0, 20.0, 0.040, 0.050  # neck loads [N], [N·m], [s], [s]


def bump(t: np.ndarray, amplitude: float, start: float, length: float):
    """Half-sine acceleration from ``start`` and its exact velocity and position."""
    u = np.clip(t - start, 0.0, length)
    w = math.pi / length
    a = np.where((t >= start) & (t <= start + length), amplitude * np.sin(w * u), 0.0)
    v = amplitude / w * (1.0 - np.cos(w * u))
    x = amplitude / w * (u - np.sin(w * u) / w) + (2 * amplitude / w) * np.clip(
        t - start - length, 0.0, None)
    return a, v, x


def with_sample(result: Result, name: str, index: int, value: float) -> Result:
    """Return a copy of ``result`` whose channel ``name`` holds ``value`` at ``index``."""
    changed = result.channels[name].copy()
    changed[index] = value
    fields = {k: getattr(result, k) for k in result.__dataclass_fields__}
    return Result(**{**fields, "channels": {**result.channels, name: changed}})


def synthetic(dt: float = 1e-4, duration: float = 0.2, headrest: bool = True,
              constant_head_g: float | None = None) -> Result:
    t = np.arange(round(duration / dt) + 1) * dt
    n = t.size
    a1, v1, x1 = bump(t, A_T1, 0.0, T_T1)
    ah, vh, xh = bump(t, A_HEAD, S_HEAD, T_HEAD)
    if constant_head_g is not None:
        ah, vh, xh = np.full(n, constant_head_g * G), constant_head_g * G * t, 0.5 * (
            constant_head_g * G) * t**2
    zeros = np.zeros(n)
    pos = np.zeros((n, 2, 3))
    vel = np.zeros((n, 2, 3))
    acc = np.zeros((n, 2, 3))
    pos[:, 0, 0], vel[:, 0, 0], acc[:, 0, 0] = x1, v1, a1
    pos[:, 1, 0], vel[:, 1, 0], acc[:, 1, 0] = xh, vh, ah
    load, _, _ = bump(t, 1.0, S_LOAD, T_LOAD)
    channels = {
        "upper_neck_fx_N": F0 * load, "upper_neck_fz_N": 0.5 * F0 * load,
        "upper_neck_my_Nm": -M0 * load,
        "head_chest_rotation_deg": bump(t, 10.0, 0.02, 0.1)[0],
    }
    for section in ("lower_neck", "lumbar"):
        for comp in ("fx_N", "fz_N", "my_Nm"):
            channels[f"{section}_{comp}"] = 2.0 * load
    if headrest:
        channels["headrest_force_N"] = np.clip(100.0 * (1 - np.abs(t - 0.07) / 0.02), 0, None)
    result = Result(
        time=t, q=np.zeros((n, 1)), v=np.zeros((n, 1)), a=np.zeros((n, 1)),
        body_names=np.array(["neck", "head"]), joint_names=np.array(["lower_neck", "upper_neck"]),
        joint_position=pos, joint_velocity=vel, joint_acceleration=acc,
        com_position=pos, com_velocity=vel, com_acceleration=acc,
        body_rotation=np.broadcast_to(np.eye(3), (n, 2, 3, 3)).copy(),
        sled=np.column_stack([zeros, zeros, zeros]), channels=channels,
        metadata={"name": "synthetic"},
    )
    return result.with_channels(criteria_channels(result))


def fine_nic_max(end: float) -> float:
    """NICmax of the analytic channels on a 1 us grid over (0, end)."""
    t = np.arange(0.0, end, 1e-6)
    a1, v1, _ = bump(t, A_T1, 0.0, T_T1)
    ah, vh, _ = bump(t, A_HEAD, S_HEAD, T_HEAD)
    return float(np.max(0.2 * (a1 - ah) + (v1 - vh) ** 2))


def test_kinematic_channels_follow_the_bodies():
    r = synthetic()
    a1, v1, _ = bump(r.time, A_T1, 0.0, T_T1)
    assert r.channels["t1_ax_vehicle_m_s2"] == pytest.approx(a1, abs=1e-12)
    assert r.channels["t1_vx_vehicle_m_s"] == pytest.approx(v1, abs=1e-12)
    assert r.channels["head_cg_ax_m_s2"] == pytest.approx(r.com_acceleration[:, 1, 0], abs=1e-12)
    # J211: y right and z down are the model's -y and -z
    r.com_acceleration[:, 1, 2] = 1.0
    assert np.all(criteria_channels(r)["head_cg_az_m_s2"] == -1.0)


def test_window_ends_at_head_restraint_contact_end():
    c = injury_criteria(synthetic())
    # triangle 0..100..0 N over 0.05-0.09 s crosses 1 N at 0.07 + 0.02 * 0.99 (linear: exact)
    assert c.window == pytest.approx((0.0, 0.0898), abs=1e-12)
    assert c.values["T-HRC start"].value == pytest.approx(0.0502, abs=1e-12)
    assert c.values["NIC"].window == c.window


def test_known_answers():
    c = injury_criteria(synthetic(), strict=True).values
    # NIC peaks inside the window (76 ms), where the 5 Hz bumps are smooth: CFC 60
    # (corner 100 Hz) changes them by < 1e-4 there; 1e-3 adds margin for the sampling
    assert c["NIC"].value == pytest.approx(fine_nic_max(0.0898), rel=1e-3)
    # Nkm: anterior shear with extension at the load peak, NEA = F0/845 + M0/47.5; the
    # 20 Hz bump passes CFC 600 unchanged to 1e-4
    assert c["Nkm"].value == pytest.approx(F0 / SCHMITT_2002.shear_anterior
                                           + M0 / SCHMITT_2002.extension, rel=1e-4)
    assert "NEA" in c["Nkm"].note
    assert c["Nkm"].time == pytest.approx(S_LOAD + T_LOAD / 2, abs=1e-4)
    assert c["Nij"].value == pytest.approx(0.5 * F0 / 6806.0 + M0 / 135.0, rel=1e-4)
    assert c["T1 x-acceleration"].value == pytest.approx(A_T1 / G, rel=1e-4)
    assert c["upper_neck fx max"].value == pytest.approx(F0, rel=1e-4)
    assert c["upper_neck my min"].value == pytest.approx(-M0, rel=1e-4)
    assert c["head-to-torso rotation"].value == pytest.approx(10.0, rel=1e-6)
    # the head only moves forward: rearmost at t = 0, rebound = its final velocity
    assert c["head rebound velocity"].value == pytest.approx(2 * A_HEAD * T_HEAD / math.pi,
                                                             rel=1e-12)


def test_constant_acceleration_gives_the_analytic_hic():
    c = injury_criteria(synthetic(constant_head_g=30.0), strict=True).values
    # a constant passes the CFC 1000 filter unchanged (steady-state start): round-off only
    assert c["HIC36"].value == pytest.approx(0.036 * 30.0**2.5, rel=1e-9)
    assert c["HIC15"].value == pytest.approx(0.015 * 30.0**2.5, rel=1e-9)


def test_criteria_are_invariant_to_the_output_sampling_rate():
    coarse = injury_criteria(synthetic(dt=1e-4), strict=True).as_dict()
    fine = injury_criteria(synthetic(dt=5e-5), strict=True).as_dict()
    assert coarse.keys() == fine.keys()
    for name in ("NIC", "Nkm", "Nij", "HIC15", "HIC36", "T1 x-acceleration",
                 "upper_neck fx max", "head-to-torso rotation"):
        # smooth peaks sampled every dt are off by O((dt / width)^2) ~ 1e-5 here; HIC's
        # interval ends fall on samples; 1e-3 bounds both with margin
        assert fine[name] == pytest.approx(coarse[name], rel=1e-3), name


def test_summary_lists_the_criteria():
    lines = injury_criteria(synthetic()).summary_lines()
    text = "\n".join(lines)
    for word in ("NIC", "Nkm", "Nij", "HIC15", "upper_neck fx", "head-to-torso rotation"):
        assert word in text, word


def test_nan_channel_makes_its_criteria_unavailable_and_names_it():
    r = with_sample(synthetic(), "upper_neck_fx_N", 50, np.nan)
    c = injury_criteria(r)
    assert "Nkm" not in c.values and "NIC" in c.values
    assert "upper_neck_fx_N" in c.unavailable["Nkm"] and "nan" in c.unavailable["Nkm"]
    with pytest.raises(ChannelError, match="upper_neck_fx_N"):
        injury_criteria(r, strict=True)


def test_non_uniform_time_base_is_rejected():
    r = synthetic(duration=0.05)
    t = r.time.copy()
    t[10] += 0.3e-4
    bad = Result(**{**{k: getattr(r, k) for k in r.__dataclass_fields__}, "time": t})
    with pytest.raises(ChannelError, match="not uniform"):
        injury_criteria(bad)


def test_record_too_short_for_the_window():
    c = injury_criteria(synthetic(duration=0.1, headrest=False))
    assert c.window == (0.0, 0.150)
    assert "too short for the window" in c.unavailable["NIC"]
    assert "shorter than max_window" not in c.unavailable.get("HIC36", "")


def test_low_sample_rate_is_named_for_the_cfc_1000_criteria():
    c = injury_criteria(synthetic(dt=2e-4))
    assert "too low for CFC 1000" in c.unavailable["HIC15"]
    assert "NIC" in c.values


def test_strict_refuses_a_nan_channel_that_lenient_reports_unavailable():
    """The closed form (HIC of a constant 30 g, see above: round-off only) holds, a NaN
    channel makes its criterion unavailable, and ``strict=True`` refuses it instead."""
    r = synthetic(constant_head_g=30.0)
    assert injury_criteria(r).values["HIC36"].value == pytest.approx(0.036 * 30.0**2.5,
                                                                     rel=1e-9)
    r = with_sample(r, "upper_neck_fx_N", 50, np.nan)
    assert "Nkm" in injury_criteria(r).unavailable
    with pytest.raises(ChannelError, match="upper_neck_fx_N"):
        injury_criteria(r, strict=True)
