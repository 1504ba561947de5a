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
from helpers.results import (
    A_HEAD,
    A_T1,
    F0,
    M0,
    S_HEAD,
    S_LOAD,
    T_HEAD,
    T_LOAD,
    T_T1,
    G,
    bump,
    synthetic,
    with_sample,
)

from rearimpact.analysis.criteria import SCHMITT_2002
from rearimpact.analysis.injury import criteria_channels, injury_criteria
from rearimpact.exceptions import ChannelError
from rearimpact.results.result import Result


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


@pytest.fixture(scope="module")
def known():
    """The criteria of the synthetic result, every one required (``strict``)."""
    return injury_criteria(synthetic(), strict=True).values


@pytest.mark.parametrize(
    "name, expected, rel",
    [
        # NIC peaks inside the window (76 ms), where the 5 Hz bumps are smooth: CFC 60
        # (corner 100 Hz) changes them by < 1e-4 there; 1e-3 adds margin for the sampling
        ("NIC", fine_nic_max(0.0898), 1e-3),
        # Nkm: anterior shear with extension at the load peak, NEA = F0/845 + M0/47.5; the
        # 20 Hz bump passes CFC 600 unchanged to 1e-4
        ("Nkm", F0 / SCHMITT_2002.shear_anterior + M0 / SCHMITT_2002.extension, 1e-4),
        ("Nij", 0.5 * F0 / 6806.0 + M0 / 135.0, 1e-4),
        ("T1 x-acceleration", A_T1 / G, 1e-4),
        ("upper_neck fx max", F0, 1e-4),
        ("upper_neck my min", -M0, 1e-4),
        ("head-to-torso rotation", 10.0, 1e-6),
        # the head only moves forward: rearmost at t = 0, rebound = its final velocity
        ("head rebound velocity", 2 * A_HEAD * T_HEAD / math.pi, 1e-12),
    ],
)
def test_known_answers(known, name, expected, rel):
    assert known[name].value == pytest.approx(expected, rel=rel)


def test_nkm_is_the_nea_mode_at_the_load_peak(known):
    assert "NEA" in known["Nkm"].note
    assert known["Nkm"].time == pytest.approx(S_LOAD + T_LOAD / 2, abs=1e-4)


def test_constant_acceleration_gives_the_analytic_hic():
    c = injury_criteria(synthetic(constant_head_g=30.0), strict=True).values
    # a constant passes the CFC 1000 filter unchanged (steady-state start): round-off only
    assert c["HIC36"].value == pytest.approx(0.036 * 30.0**2.5, rel=1e-9)
    assert c["HIC15"].value == pytest.approx(0.015 * 30.0**2.5, rel=1e-9)


def test_criteria_are_invariant_to_the_output_sampling_rate():
    coarse = injury_criteria(synthetic(dt=1e-4), strict=True).as_dict()
    fine = injury_criteria(synthetic(dt=5e-5), strict=True).as_dict()
    assert coarse.keys() == fine.keys()
    for name in (
        "NIC",
        "Nkm",
        "Nij",
        "HIC15",
        "HIC36",
        "T1 x-acceleration",
        "upper_neck fx max",
        "head-to-torso rotation",
    ):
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
    assert injury_criteria(r).values["HIC36"].value == pytest.approx(0.036 * 30.0**2.5, rel=1e-9)
    r = with_sample(r, "upper_neck_fx_N", 50, np.nan)
    assert "Nkm" in injury_criteria(r).unavailable
    with pytest.raises(ChannelError, match="upper_neck_fx_N"):
        injury_criteria(r, strict=True)
