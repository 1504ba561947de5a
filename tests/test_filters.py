import math

import numpy as np
import pytest

from rearimpact.analysis.filters import (
    CFC_CLASSES,
    CORNER_FREQUENCIES,
    cfc_filter,
    j211_coefficients,
)
from rearimpact.exceptions import ChannelError

ALL = pytest.mark.parametrize("cfc", CFC_CLASSES)


def sine_gain(freq: float, dt: float, cfc: int, periods: int = 60) -> float:
    """Steady-state amplitude gain, measured away from the record ends."""
    n = round(periods / (freq * dt))
    t = np.arange(n) * dt
    y = cfc_filter(np.sin(2 * np.pi * freq * t), dt, cfc)
    core = slice(n // 4, 3 * n // 4)
    basis = np.column_stack(
        [np.sin(2 * np.pi * freq * t[core]), np.cos(2 * np.pi * freq * t[core])]
    )
    coef, *_ = np.linalg.lstsq(basis, y[core], rcond=None)
    return float(np.hypot(*coef))


def minus_3db_frequency(dt: float, cfc: int) -> float:
    """Bisect the measured gain for the half-power point, 1/sqrt(2) (-3.01 dB)."""
    target = 1 / math.sqrt(2)
    low, high = 1.3 * cfc, 2.0 * cfc
    for _ in range(30):
        mid = 0.5 * (low + high)
        low, high = (mid, high) if sine_gain(mid, dt, cfc) > target else (low, mid)
    return 0.5 * (low + high)


@ALL
def test_constant_passes_unchanged(cfc):
    # Unit DC gain, odd reflection and steady-state start make this exact to round-off.
    x = np.full(500, -7.25)
    np.testing.assert_allclose(cfc_filter(x, 1e-4, cfc), x, rtol=1e-12)


@ALL
def test_ramp_passes_nearly_unchanged(cfc):
    # Odd reflection keeps a straight line straight; the residue is the 1e-4 transient
    # left after the 1/CFC padding, times the ramp's lag in the first pass.
    x = np.linspace(-1.0, 2.0, 3000)
    np.testing.assert_allclose(cfc_filter(x, 1e-4, cfc), x, atol=1e-5)


def test_channels_along_axis_0_are_filtered_independently():
    rng = np.random.default_rng(1)
    x = rng.normal(size=(400, 3))
    y = cfc_filter(x, 1e-4, 180)
    for k in range(3):
        np.testing.assert_allclose(y[:, k], cfc_filter(x[:, k], 1e-4, 180), rtol=0, atol=1e-14)


@ALL
def test_minus_3db_point_matches_j211_table(cfc):
    # At fs = 100 CFC the bilinear prewarping moves the half-power point 0.05 % above
    # 1.6667 CFC, hence 0.2 %; J211 rounds F_H of CFC 1000 to 1650 Hz where the formula
    # gives 1667 Hz (1.1 %), hence 1.5 % for that class.
    f3 = minus_3db_frequency(1.0 / (100 * cfc), cfc)
    assert f3 == pytest.approx(CORNER_FREQUENCIES[cfc], rel=0.015 if cfc == 1000 else 0.002)


@pytest.mark.parametrize("cfc", [60, 1000])
def test_minus_3db_point_matches_digital_response(cfc):
    # Each pass has |H|^2 = 1 / (1 + (tan(pi f T) / wa)^4), so the pair is at -3 dB where
    # tan(pi f T) = (sqrt(2) - 1)^(1/4) wa. At fs = 10 CFC this is 5 % above F_H. The
    # least-squares sine amplitude is exact to ~1e-12 and 30 bisections resolve 1e-8 CFC,
    # so 1e-6 relative is loose.
    dt = 1.0 / (10 * cfc)
    wa = math.tan(math.pi * cfc * 2.0775 * dt)
    expected = math.atan((math.sqrt(2) - 1) ** 0.25 * wa) / (math.pi * dt)
    assert minus_3db_frequency(dt, cfc) == pytest.approx(expected, rel=1e-6)


@ALL
def test_passband_inside_j211_corridor(cfc):
    # J211-1 Table 1 corridor: +0.5 / -1 dB up to F_L = CFC.
    gain_db = 20 * math.log10(sine_gain(cfc, 1.0 / (100 * cfc), cfc))
    assert -1.0 <= gain_db <= 0.5


def test_coefficients_by_hand_cfc60_10khz():
    # wd T / 2 = pi * 124.65 Hz * 1e-4 s = 0.0391599524 rad; rounding it to 10 digits is
    # 1.4e-9 in wa^2, hence rtol 1e-8. The J211 stage has unit DC gain, sum(b) / sum(a) = 1.
    wa = math.tan(0.0391599524)
    den = 1 + math.sqrt(2) * wa + wa**2
    b, a = j211_coefficients(1e-4, 60)
    np.testing.assert_allclose(b, np.array([1, 2, 1]) * wa**2 / den, rtol=1e-8)
    np.testing.assert_allclose(
        a[1:], [2 * (wa**2 - 1) / den, (1 - math.sqrt(2) * wa + wa**2) / den], rtol=1e-8
    )
    assert b.sum() / a.sum() == pytest.approx(1.0, rel=1e-12)


@ALL
def test_matches_crashmetrics_on_noisy_pulse(cfc):
    signals = pytest.importorskip("crashmetrics.signals")
    rng = np.random.default_rng(0)
    dt = 1e-4
    t = np.arange(3000) * dt
    x = 5.0 + np.where(t < 0.1, 200 * np.sin(np.pi * t / 0.1), 0.0) + rng.normal(0, 20, t.size)
    theirs = signals.cfc_filter(t, x, cfc, pad_ms=1000.0 / cfc)
    # Same recursion, padding and start; only the summation order differs (scipy's
    # lfilter against a Python loop), so agreement is to round-off: 1e-12 of the peak.
    np.testing.assert_allclose(cfc_filter(x, dt, cfc), theirs, rtol=0, atol=1e-12 * np.abs(x).max())


@pytest.mark.parametrize("cfc", [0, 100, 1000.5, True, "60"])
def test_unknown_class_is_rejected(cfc):
    with pytest.raises(
        ChannelError, match=r"allowed channel frequency classes: \(60, 180, 600, 1000\)"
    ):
        cfc_filter(np.zeros(100), 1e-4, cfc)


@pytest.mark.parametrize("dt", [0.0, -1e-4, math.nan, math.inf])
def test_bad_step_is_rejected(dt):
    with pytest.raises(ChannelError, match=r"dt = .*; allowed: a finite number > 0 \[s\]"):
        cfc_filter(np.zeros(100), dt, 60)


def test_too_low_sample_rate_is_rejected():
    # CFC 1000 needs 10 kHz; 9 kHz is refused, 10 kHz accepted.
    with pytest.raises(ChannelError, match="too low for CFC 1000: at least 10 x CFC = 10000 Hz"):
        cfc_filter(np.zeros(100), 1 / 9000, 1000)
    assert cfc_filter(np.zeros(100), 1 / 10000, 1000).shape == (100,)


def test_non_finite_sample_is_rejected():
    x = np.zeros(100)
    x[42] = np.nan
    with pytest.raises(ChannelError, match="sample 42 is nan; only finite"):
        cfc_filter(x, 1e-4, 60)


@pytest.mark.parametrize("x", [np.zeros(4), np.float64(1.0)])
def test_too_few_samples_are_rejected(x):
    with pytest.raises(ChannelError, match="at least 5 are needed"):
        cfc_filter(x, 1e-4, 60)
