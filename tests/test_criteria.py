import math

import numpy as np
import pytest

from rearimpact.analysis.criteria import (
    FMVSS208_HIII_50M,
    SCHMITT_2002,
    NijIntercepts,
    NkmIntercepts,
    head_rebound_velocity,
    head_restraint_contact,
    head_torso_rotation_peak,
    hic,
    nic,
    nij,
    nkm,
    peak,
    t1_acceleration_peak,
)
from rearimpact.exceptions import ChannelError, ScenarioError


def time_base(duration: float, rate: float) -> np.ndarray:
    return np.arange(round(duration * rate) + 1) / rate


def brute_force_hic(t, a, window):
    """Every pair of samples with t2 - t1 <= window, trapezoidal integral: O(n^2)."""
    c = np.concatenate([[0.0], np.cumsum(0.5 * (a[1:] + a[:-1]) * np.diff(t))])
    i, j = np.triu_indices(t.size, k=1)
    span = t[j] - t[i]
    keep = span <= window * (1 + 1e-9)
    i, j, span = i[keep], j[keep], span[keep]
    values = span * ((c[j] - c[i]) / span) ** 2.5
    k = int(np.argmax(values))
    return values[k], t[i[k]], t[j[k]]


# --- NIC -----------------------------------------------------------------------------


def test_nic_constant_relative_acceleration_by_hand():
    # a_rel = 10 m/s^2, v_rel = 10 t: NIC(t) = 2 + 100 t^2, largest at the end of the
    # default 150 ms window: 2 + 2.25 = 4.25 m^2/s^2. The trapezoid is exact for a line.
    t = time_base(0.2, 10_000)
    value, when = nic(t, np.zeros_like(t), np.full_like(t, 10.0))
    assert value == pytest.approx(4.25, rel=1e-12)
    assert when == pytest.approx(0.15, abs=1e-12)


def test_nic_with_given_velocities_and_window():
    t = time_base(0.2, 10_000)
    a_t1 = np.full_like(t, 10.0)
    value, when = nic(t, np.zeros_like(t), a_t1, np.zeros_like(t), 10.0 * t, window=(0.0, 0.1))
    assert value == pytest.approx(2.0 + 1.0, rel=1e-12)
    assert when == pytest.approx(0.1, abs=1e-12)


def test_nic_sign_convention_t1_minus_head():
    # Head ahead of T1 (a_rel = -10): NIC = -2 + 100 t^2, 0.25 at 150 ms; swapping the
    # channels would give 4.25.
    t = time_base(0.2, 10_000)
    value, _ = nic(t, np.full_like(t, 10.0), np.zeros_like(t))
    assert value == pytest.approx(-2.0 + 2.25, rel=1e-12)


def half_sine_nic_reference(amplitude: float, duration: float) -> float:
    """NIC of a_T1 = A sin(pi t / T), head at rest: analytic, maximised on a 1e6 grid."""
    s = np.linspace(0.0, duration, 1_000_001)
    v = amplitude * duration / np.pi * (1.0 - np.cos(np.pi * s / duration))
    return float(np.max(0.2 * amplitude * np.sin(np.pi * s / duration) + v**2))


def test_nic_sampling_rate_invariance():
    # Trapezoid error in v ~ dt^2 T |a'| / 12 = 1e-7 relative and the peak's sampling
    # error is second order: 1e-5 relative covers both at 10 and 20 kHz.
    amplitude, duration = 50.0, 0.1
    reference = half_sine_nic_reference(amplitude, duration)
    values = []
    for rate in (10_000, 20_000):
        t = time_base(0.2, rate)
        a_t1 = np.where(t <= duration, amplitude * np.sin(np.pi * t / duration), 0.0)
        values.append(nic(t, np.zeros_like(t), a_t1)[0])
    assert values[0] == pytest.approx(reference, rel=1e-5)
    assert values[1] == pytest.approx(values[0], rel=1e-5)


def test_nic_needs_both_velocities():
    t = time_base(0.2, 10_000)
    with pytest.raises(ChannelError, match="both v_head_x and v_t1_x, or neither"):
        nic(t, t, t, v_head_x=t)


def test_nic_record_too_short_for_default_window():
    t = time_base(0.1, 10_000)
    with pytest.raises(ChannelError, match="too short for the window"):
        nic(t, np.zeros_like(t), np.zeros_like(t))


# --- Nkm and Nij ----------------------------------------------------------------------


def test_nkm_modes_by_hand():
    # Sample by sample, with the Schmitt intercepts 845 N, 88.1 N m and 47.5 N m:
    fx = np.array([0.0, 422.5, 422.5, -845.0, -211.25, 0.0])
    my = np.array([0.0, -23.75, 44.05, 0.0, -47.5, 0.0])
    # NEA at 1: 0.5 + 0.5; NFA at 2: 0.5 + 0.5; NFP at 3: 1 + 0; NEP at 4: 0.25 + 1.
    t = np.arange(fx.size) * 1e-3
    result = nkm(t, fx, my)
    assert result["NEA"] == pytest.approx((1.0, 0.001), rel=1e-12)
    assert result["NFA"] == pytest.approx((1.0, 0.002), rel=1e-12)
    assert result["NFP"] == pytest.approx((1.0, 0.003), rel=1e-12)
    assert result["NEP"] == pytest.approx((1.25, 0.004), rel=1e-12)
    assert result["max"] == result["NEP"]


def test_nkm_window_and_absent_mode():
    t = np.arange(6) * 1e-3
    fx = np.array([422.5, 422.5, 0.0, 0.0, -845.0, 0.0])
    my = np.array([-23.75, -47.5, 0.0, 0.0, -47.5, 0.0])
    result = nkm(t, fx, my, window=(0.0, 0.003))
    assert result["NEA"] == pytest.approx((1.5, 0.001), rel=1e-12)
    assert result["NEP"] == (0.0, 0.0)
    assert result["max"] == result["NEA"]


def test_nij_modes_by_hand():
    # FMVSS 208 HIII 50M: 6806 N tension, 6160 N compression, 310 / 135 N m.
    fz = np.array([3403.0, 3403.0, -3080.0, -6160.0, 0.0])
    my = np.array([-67.5, 155.0, -135.0, 77.5, 0.0])
    # NTE 0.5 + 0.5, NTF 0.5 + 0.5, NCE 0.5 + 1, NCF 1 + 0.25.
    t = np.arange(fz.size) * 1e-3
    result = nij(t, fz, my)
    assert result["NTE"] == pytest.approx((1.0, 0.0), rel=1e-12, abs=1e-15)
    assert result["NTF"] == pytest.approx((1.0, 0.001), rel=1e-12)
    assert result["NCE"] == pytest.approx((1.5, 0.002), rel=1e-12)
    assert result["NCF"] == pytest.approx((1.25, 0.003), rel=1e-12)
    assert result["max"] == result["NCE"]


def test_nij_custom_intercepts():
    t = np.arange(3) * 1e-3
    unit = NijIntercepts(tension=1.0, compression=2.0, flexion=4.0, extension=8.0)
    result = nij(t, np.array([1.0, -2.0, 0.0]), np.array([4.0, -8.0, 0.0]), intercepts=unit)
    assert result["NTF"][0] == pytest.approx(2.0, rel=1e-12)
    assert result["NCE"][0] == pytest.approx(2.0, rel=1e-12)


def test_nkm_sampling_rate_invariance():
    # Fx = 845 sin(w t), My = 47.5 cos(w t): NEA = NEP = sqrt(2) at 135 and 225 degrees,
    # NFA = NFP = sqrt(1 + (47.5 / 88.1)^2). A sampled peak misses by at most
    # (w dt / 2)^2 / 2 = 5e-6 relative at 10 kHz, hence 1e-5.
    values = []
    for rate in (10_000, 20_000):
        t = time_base(0.1, rate)
        w = 2 * np.pi / 0.1
        result = nkm(t, 845.0 * np.sin(w * t), 47.5 * np.cos(w * t))
        values.append([result[mode][0] for mode in ("NFA", "NFP", "NEA", "NEP")])
    flexion = math.hypot(1.0, 47.5 / 88.1)
    expected = [flexion, flexion, math.sqrt(2), math.sqrt(2)]
    np.testing.assert_allclose(values[0], expected, rtol=1e-5)
    np.testing.assert_allclose(values[1], values[0], rtol=1e-5)


def test_published_intercepts():
    assert (SCHMITT_2002.shear_anterior, SCHMITT_2002.shear_posterior) == (845.0, 845.0)
    assert (SCHMITT_2002.flexion, SCHMITT_2002.extension) == (88.1, 47.5)
    assert (FMVSS208_HIII_50M.tension, FMVSS208_HIII_50M.compression) == (6806.0, 6160.0)
    assert (FMVSS208_HIII_50M.flexion, FMVSS208_HIII_50M.extension) == (310.0, 135.0)


@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf, True, "47.5"])
def test_intercepts_must_be_positive(bad):
    with pytest.raises(ScenarioError, match=r"NkmIntercepts.extension = .*; allowed: a finite"):
        NkmIntercepts(shear_anterior=845.0, shear_posterior=845.0, flexion=88.1, extension=bad)


# --- HIC ------------------------------------------------------------------------------


@pytest.mark.parametrize("window", [0.015, 0.036])
def test_hic_constant_acceleration(window):
    # Constant A g over more than the window: HIC = window * A^2.5 for the longest interval.
    t = time_base(0.05, 10_000)
    value, t1, t2 = hic(t, np.full_like(t, 60.0), window)
    assert value == pytest.approx(60.0**2.5 * window, rel=1e-9)
    assert t2 - t1 == pytest.approx(window, rel=1e-9)


@pytest.mark.parametrize("window", [0.015, 0.036])
def test_hic_half_sine_matches_brute_force(window):
    # Same samples and trapezoid as the O(n^2) search, so only round-off differs.
    t = time_base(0.06, 10_000)
    a = np.where((t > 0.01) & (t < 0.03), 80.0 * np.sin(np.pi * (t - 0.01) / 0.02), 0.0)
    np.testing.assert_allclose(hic(t, a, window), brute_force_hic(t, a, window), rtol=1e-12)


def test_hic_sampling_rate_invariance():
    # Trapezoid error ~ (pi dt / T)^2 / 12 = 2e-5 at 10 kHz for T = 20 ms and the optimal
    # interval ends are at a stationary point, so 1e-4 relative between rates.
    values = []
    for rate in (10_000, 20_000):
        t = time_base(0.06, rate)
        a = np.where((t > 0.01) & (t < 0.03), 80.0 * np.sin(np.pi * (t - 0.01) / 0.02), 0.0)
        values.append(hic(t, a, 0.015)[0])
    assert values[1] == pytest.approx(values[0], rel=1e-4)


def test_hic_matches_crashmetrics():
    pedestrian = pytest.importorskip("crashmetrics.pedestrian.hic")
    # Its refined grid equals our samples at resolution 0.1 ms, so only round-off differs.
    t = time_base(0.06, 10_000)
    a = np.where((t > 0.01) & (t < 0.03), 80.0 * np.sin(np.pi * (t - 0.01) / 0.02), 0.0)
    theirs = pedestrian.calculate_hic(t, a, window_ms=15.0, resolution_ms=0.1)
    value, t1, t2 = hic(t, a, 0.015)
    assert value == pytest.approx(theirs.value, rel=1e-9)
    assert (t1, t2) == pytest.approx((theirs.start_time, theirs.end_time), abs=1e-9)


def test_hic_rejects_negative_acceleration():
    t = time_base(0.05, 10_000)
    a = np.ones_like(t)
    a[7] = -0.5
    with pytest.raises(ChannelError, match=r"a_resultant_g\[7\] = -0.5 g is negative"):
        hic(t, a, 0.015)


def test_hic_record_shorter_than_window():
    t = time_base(0.01, 10_000)
    with pytest.raises(ChannelError, match="shorter than max_window = 0.015 s"):
        hic(t, np.ones_like(t), 0.015)


@pytest.mark.parametrize("window", [0.0, -0.015, math.nan, 5e-5])
def test_hic_bad_window(window):
    t = time_base(0.05, 10_000)
    with pytest.raises(ChannelError, match="max_window"):
        hic(t, np.ones_like(t), window)


# --- Kinematic helpers ----------------------------------------------------------------


def test_peak_and_t1_acceleration_peak():
    t = time_base(0.2, 10_000)
    a = 30.0 * np.sin(np.pi * t / 0.1)
    assert peak(t, a) == pytest.approx((30.0, 0.05), abs=1e-9)
    assert t1_acceleration_peak(t, a, window=(0.0, 0.04)) == pytest.approx(
        (30.0 * math.sin(0.4 * math.pi), 0.04), abs=1e-9
    )
    assert peak(t, -a, window=(0.1, 0.2)) == pytest.approx((30.0, 0.15), abs=1e-9)


def test_head_torso_rotation_from_initial_angle():
    # Head starts 0.1 rad ahead of the torso; rotation is measured from that offset.
    t = time_base(0.2, 10_000)
    head = 0.1 + 0.3 * np.sin(np.pi * t / 0.2)
    torso = 0.1 * np.sin(np.pi * t / 0.2)
    assert head_torso_rotation_peak(t, head, torso) == pytest.approx((0.2, 0.1), abs=1e-9)
    # From 0.15 s the reference offset is the one at 0.15 s, and rotation only falls.
    value, when = head_torso_rotation_peak(t, head, torso, window=(0.15, 0.2))
    assert (value, when) == pytest.approx((0.0, 0.15), abs=1e-12)


@pytest.mark.parametrize("with_velocity", [True, False])
def test_head_rebound_velocity(with_velocity):
    # x = -0.1 sin(pi t / 0.2): rearmost at 0.1 s, then v = 0.5 pi sin(...) peaks at
    # 0.2 s with 0.5 pi m/s. The central difference is second order: 2e-5 relative.
    t = time_base(0.3, 10_000)
    x = -0.1 * np.sin(np.pi * t / 0.2)
    v = -0.5 * np.pi * np.cos(np.pi * t / 0.2) if with_velocity else None
    value, when = head_rebound_velocity(t, x, v)
    assert value == pytest.approx(0.5 * np.pi, rel=2e-5)
    assert when == pytest.approx(0.2, abs=1e-9)


def test_head_rebound_velocity_needs_a_rebound():
    t = time_base(0.1, 10_000)
    with pytest.raises(ChannelError, match="still moving rearward"):
        head_rebound_velocity(t, -t)


def test_head_restraint_contact_interpolates_crossings():
    # Force ramps 1000 N/s from 0.05 s to 0.1 s, then down at the same rate: it exceeds
    # 1 N from 0.051 s to 0.149 s; linear interpolation is exact for a ramp.
    t = time_base(0.2, 10_000)
    force = np.clip(50.0 - 1000.0 * np.abs(t - 0.1), 0.0, None)
    start, end = head_restraint_contact(t, force)
    assert (start, end) == pytest.approx((0.051, 0.149), abs=1e-9)
    assert head_restraint_contact(t, force, threshold=40.0) == pytest.approx((0.09, 0.11), abs=1e-9)


def test_head_restraint_contact_none_and_open_ended():
    t = time_base(0.1, 10_000)
    assert head_restraint_contact(t, np.full_like(t, 0.5)) is None
    assert head_restraint_contact(t, np.full_like(t, 5.0)) == (0.0, pytest.approx(0.1))


# --- Input validation -----------------------------------------------------------------


def test_non_uniform_time_base():
    t = time_base(0.2, 10_000)
    t[100:] += 1e-9  # step 99 is 1e-5 too long, above the 1e-6 allowed
    with pytest.raises(ChannelError, match="time base is not uniform: step 99"):
        peak(t, np.zeros_like(t))


def test_round_off_in_time_base_is_accepted():
    t = time_base(0.2, 10_000)
    t[100:] += 1e-12  # step 99 is 1e-8 too long
    assert peak(t, np.zeros_like(t)) == (0.0, 0.0)


def test_nan_sample_is_named():
    t = time_base(0.2, 10_000)
    a = np.zeros_like(t)
    a[1234] = np.nan
    with pytest.raises(ChannelError, match=r"channel a_t1_x sample 1234 \(t = 0.1234 s\) is nan"):
        nic(t, np.zeros_like(t), a)


def test_different_lengths():
    t = time_base(0.2, 10_000)
    with pytest.raises(
        ChannelError, match=r"channel my has shape \(2000,\); the time base has \(2001,\)"
    ):
        nij(t, np.zeros_like(t), np.zeros(t.size - 1))


def test_decreasing_time_base():
    with pytest.raises(ChannelError, match="must increase"):
        peak(-time_base(0.1, 1000), np.zeros(101))


@pytest.mark.parametrize("window", [(0.1, 0.05), (-0.01, 0.1), (0.0, 0.25), (0.0, math.nan)])
def test_bad_window(window):
    t = time_base(0.2, 10_000)
    with pytest.raises(ChannelError, match="window"):
        peak(t, np.zeros_like(t), window=window)


def test_running_integral_is_scipys_cumulative_trapezoid():
    """The hand-written running integral (kept to avoid importing scipy.integrate)
    equals SciPy's bit for bit: both halve the step exactly, so no rounding differs."""
    from scipy.integrate import cumulative_trapezoid as scipy_cumulative_trapezoid

    from rearimpact.analysis.criteria.series import cumulative_trapezoid

    x = np.random.default_rng(1).normal(scale=100.0, size=3001)
    for dt in (1e-4, 3.3e-5, 0.1):
        np.testing.assert_array_equal(
            cumulative_trapezoid(x, dt), scipy_cumulative_trapezoid(x, dx=dt, initial=0)
        )
