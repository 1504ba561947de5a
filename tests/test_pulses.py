import math

import numpy as np
import pytest
from scipy.integrate import quad

from rearimpact.constants import KMH, G
from rearimpact.exceptions import ScenarioError
from rearimpact.pulses.analytic import HalfSine, Trapezoid, Triangle, make_pulse
from rearimpact.pulses.corridor import Corridor, in_corridor
from rearimpact.pulses.standard_pulses import STANDARD_PULSES, standard_pulse
from rearimpact.pulses.tabulated import Tabulated

TABLE_T = np.array([0.0, 0.01, 0.025, 0.04, 0.07, 0.09])
TABLE_A = np.array([0.0, 30.0, 95.0, 60.0, 20.0, 5.0])

PULSES = {
    "half_sine": HalfSine(98.0665, 0.067),
    "triangle_mid": Triangle(98.0665, 0.09),
    "triangle_early": Triangle(120.0, 0.08, peak_fraction=0.3),
    "triangle_ramp_down": Triangle(50.0, 0.1, peak_fraction=0.0),
    "triangle_ramp_up": Triangle(50.0, 0.1, peak_fraction=1.0),
    "trapezoid": Trapezoid(80.0, 0.02, 0.05, 0.03),
    "trapezoid_no_plateau": Trapezoid(80.0, 0.02, 0.0, 0.03),
    "rectangle": Trapezoid(40.0, 0.0, 0.1, 0.0),
    "tabulated": Tabulated(TABLE_T + 0.005, TABLE_A),
}


def breakpoints(pulse):
    """Kinks of the acceleration, so quad integrates each smooth piece separately."""
    return pulse.knots.t if hasattr(pulse, "_knot_values") else None


# quad on smooth (polynomial or sine) pieces reaches round-off; 1e-10 relative leaves margin.
QUAD_RTOL = 1e-10


@pytest.mark.parametrize("name", PULSES)
def test_delta_v_matches_quadrature(name):
    p = PULSES[name]
    numeric, _ = quad(
        p.acceleration, 0.0, p.duration, points=breakpoints(p), epsabs=0, epsrel=1e-13
    )
    assert p.delta_v == pytest.approx(numeric, rel=QUAD_RTOL), name


@pytest.mark.parametrize("name", PULSES)
def test_velocity_and_displacement_match_quadrature(name):
    p = PULSES[name]
    pts = breakpoints(p)
    for t in (0.3 * p.duration, 0.77 * p.duration, p.duration, 1.5 * p.duration):
        inner = None if pts is None else pts[pts < t]
        v_num, _ = quad(p.acceleration, 0.0, t, points=inner, epsabs=0, epsrel=1e-13, limit=200)
        x_num, _ = quad(p.velocity, 0.0, t, points=inner, epsabs=0, epsrel=1e-13, limit=200)
        assert p.velocity(t) == pytest.approx(v_num, rel=QUAD_RTOL), (name, t)
        assert p.displacement(t) == pytest.approx(x_num, rel=QUAD_RTOL), (name, t)


@pytest.mark.parametrize("name", PULSES)
def test_nothing_moves_before_the_start_and_nothing_accelerates_after_the_end(name):
    p = PULSES[name]
    assert p.velocity(-0.01) == 0.0
    assert p.displacement(-0.01) == 0.0
    assert p.acceleration(-1e-6) == 0.0
    assert p.acceleration(p.duration + 1e-6) == 0.0


@pytest.mark.parametrize("name", PULSES)
def test_scalar_and_array_acceleration_agree(name):
    p = PULSES[name]
    t = np.linspace(-0.01, p.duration + 0.01, 1001)
    scalar = np.array([p.acceleration(float(ti)) for ti in t])
    # Same formula evaluated two ways (math vs numpy); 1e-12 of the peak covers round-off.
    np.testing.assert_allclose(p.acceleration_array(t), scalar, rtol=0, atol=1e-12 * p.peak)
    v = p.velocity(t)
    assert isinstance(v, np.ndarray) and v.shape == t.shape
    assert isinstance(p.velocity(0.01), float)


def test_analytic_delta_v_formulas():
    # Closed forms written out independently of the implementation.
    assert HalfSine(100.0, 0.05).delta_v == pytest.approx(2 * 100.0 * 0.05 / math.pi, rel=1e-14)
    assert Triangle(100.0, 0.05, 0.2).delta_v == pytest.approx(0.5 * 100.0 * 0.05, rel=1e-14)
    assert Trapezoid(100.0, 0.01, 0.03, 0.02).delta_v == pytest.approx(100.0 * 0.045, rel=1e-14)


@pytest.mark.parametrize(
    ("shape", "params"),
    [
        ("half_sine", {}),
        ("triangle", {}),
        ("triangle", {"peak_fraction": 0.35}),
        ("trapezoid", {"rise_fraction": 0.2, "fall_fraction": 0.3}),
    ],
)
def test_any_two_of_peak_duration_and_delta_v_give_the_third_by_the_closed_form(shape, params):
    """ΔV = A·T·f with the shape's mean-to-peak ratio f written out by hand: 2/π for the
    half-sine, 1/2 for a triangle, 1 - (rise + fall)/2 for a trapezoid."""
    mean_to_peak = {"half_sine": 2 / math.pi, "triangle": 0.5}.get(
        shape, 1 - (params.get("rise_fraction", 0) + params.get("fall_fraction", 0)) / 2
    )
    peak, duration = 8.0 * G, 0.08
    delta_v = peak * duration * mean_to_peak
    from_peak_duration = make_pulse(shape, peak_g=8.0, duration=duration, **params)
    from_dv_peak = make_pulse(shape, delta_v=delta_v, peak_g=8.0, **params)
    from_dv_duration = make_pulse(shape, delta_v=delta_v, duration=duration, **params)
    # closed forms on both sides: round-off only
    assert from_peak_duration.delta_v == pytest.approx(delta_v, rel=1e-12)
    assert from_dv_peak.duration == pytest.approx(duration, rel=1e-12)
    assert from_dv_duration.peak == pytest.approx(peak, rel=1e-12)
    assert type(from_dv_peak) is type(from_dv_duration) is type(from_peak_duration)


def test_viano_validation_pulse_half_sine_10g_4_2_m_s():
    p = make_pulse("half_sine", peak_g=10, delta_v=4.2)
    # T = pi dV / (2 A) = 67.28 ms; 0.1 ms is far below any modelling consequence.
    assert p.duration == pytest.approx(math.pi * 4.2 / (2 * 10 * G), rel=1e-12)
    assert p.duration == pytest.approx(0.0673, abs=1e-4)
    assert p.delta_v == pytest.approx(4.2, rel=1e-12)
    assert p.describe() == "half_sine: peak 10.00 g, duration 67.3 ms, delta-V 4.20 m/s (15.1 km/h)"


@pytest.mark.parametrize("column", ["accel_g", "accel_m_s2"])
def test_tabulated_csv_reproduces_half_sine(tmp_path, column):
    ref = HalfSine(10 * G, 0.067)
    h = 0.001
    t = np.arange(0.0, 0.067 + 1e-12, h)
    t[-1] = 0.067
    a = ref.acceleration_array(t)
    scale = 1.0 / G if column == "accel_g" else 1.0
    path = tmp_path / "halfsine.csv"
    lines = ["# half-sine 10 g, 67 ms, sampled every 1 ms", f"time_s,{column},comment"]
    lines += [f"{ti!r},{ai * scale!r},x" for ti, ai in zip(t.tolist(), a.tolist(), strict=True)]
    path.write_text("\n".join(lines) + "\n")
    tab = Tabulated.from_csv(path)
    w2 = (math.pi / 0.067) ** 2 * ref.peak
    # Interpolation error <= max|a''| h^2 / 8; trapezoid-rule ΔV error <= T max|a''| h^2 / 12.
    dense = np.linspace(0.0, 0.067, 20001)
    error = np.abs(tab.acceleration_array(dense) - ref.acceleration_array(dense))
    assert error.max() <= w2 * h**2 / 8
    assert abs(tab.delta_v - ref.delta_v) <= 0.067 * w2 * h**2 / 12
    assert tab.source == str(path)
    assert tab.duration == pytest.approx(0.067, rel=1e-14)


def write_csv(tmp_path, text, name="bad.csv"):
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    ("text", "needles"),
    [
        ("time_s,accel_g\n0,0\n0.01,abc\n", ["line 3", "accel_g = 'abc'; allowed: a number"]),
        ("time_s,accel_g\n0,0\n0.01,nan\n", ["line 3", "accel_g = nan; allowed: a finite number"]),
        ("# c\ntime_s,accel_g\n0,0\n0.02,1\n0.02,2\n", ["line 5", "strictly increasing"]),
        ("time_s,accel_g\n0,0\n", ["1 row", "allowed: at least 2"]),
        ("time_s,accel\n0,0\n0.1,1\n", ["header", "accel_g", "accel_m_s2"]),
        ("time_s,accel_g,accel_m_s2\n0,0,0\n0.1,1,9.8\n", ["one of accel_g, accel_m_s2"]),
        ("t,accel_g\n0,0\n0.1,1\n", ["needs time_s"]),
        ("time_s,accel_g\n-0.01,0\n0.1,1\n", ["first time_s = -0.01; allowed: >= 0"]),
        ("# only comments\n", ["no header row; allowed: a header row"]),
        ("time_s,accel_g\n0,0\n0.01\n", ["line 3", "accel_g = ''; allowed: a number"]),
    ],
)
def test_bad_csv_rows_are_reported(tmp_path, text, needles):
    path = write_csv(tmp_path, text)
    with pytest.raises(ScenarioError) as err:
        Tabulated.from_csv(path)
    message = str(err.value)
    assert str(path) in message, message
    for needle in needles:
        assert needle in message, message


def test_missing_csv_file_is_named(tmp_path):
    with pytest.raises(ScenarioError, match=r"nope\.csv: does not exist"):
        Tabulated.from_csv(tmp_path / "nope.csv")


def test_tabulated_arrays_are_validated():
    with pytest.raises(ScenarioError, match=r"index 2: time_s = 0\.01 is not greater"):
        Tabulated(np.array([0.0, 0.02, 0.01]), np.zeros(3))
    with pytest.raises(ScenarioError, match="equal length"):
        Tabulated(np.array([0.0, 0.01]), np.zeros(3))


@pytest.mark.parametrize(
    ("kwargs", "needles"),
    [
        ({"peak_g": 10.0, "duration": -0.1}, ["duration = -0.1", "a number in [0.001, 1] [s]"]),
        ({"peak_g": 0.0, "duration": 0.1}, ["peak_g = 0.0", "a number in (0, 100] [g]"]),
        ({"peak_g": -3.0, "delta_v": 4.0}, ["peak_g = -3.0", "a number in (0, 100] [g]"]),
        ({"peak_g": float("inf"), "delta_v": 4.0}, ["peak_g = inf", "a number in (0, 100] [g]"]),
        ({"peak_g": True, "delta_v": 4.0}, ["peak_g = True"]),
        (
            {"peak_g": 10, "duration": 0.1, "delta_v": 4.0},
            ["exactly two", "got peak_g, duration, delta_v"],
        ),
        ({"delta_v": 4.0}, ["exactly two", "got delta_v"]),
        ({}, ["exactly two", "got none"]),
        (
            {"peak_g": 10, "duration": 0.1, "peak_time": 0.3},
            ["unknown parameter(s) peak_time", "allowed: none"],
        ),
    ],
)
def test_make_pulse_errors(kwargs, needles):
    with pytest.raises(ScenarioError) as err:
        make_pulse("half_sine", **kwargs)
    for needle in needles:
        assert needle in str(err.value), str(err.value)


def test_make_pulse_shape_parameter_errors():
    allowed = "allowed: half_sine, trapezoid, triangle"
    with pytest.raises(ScenarioError, match=f"'sine' is not known; {allowed}"):
        make_pulse("sine", peak_g=10, duration=0.1)
    with pytest.raises(ScenarioError, match="unknown parameter.*peak_time; allowed: peak_fraction"):
        make_pulse("triangle", peak_g=10, duration=0.1, peak_time=0.3)
    with pytest.raises(ScenarioError, match="missing parameter.*rise_fraction, fall_fraction"):
        make_pulse("trapezoid", peak_g=10, duration=0.1)
    with pytest.raises(ScenarioError, match=r"rise_fraction \+ fall_fraction = 1\.2.*<= 1"):
        make_pulse("trapezoid", peak_g=10, duration=0.1, rise_fraction=0.6, fall_fraction=0.6)
    with pytest.raises(ScenarioError, match=r"peak_fraction = 1\.5.*\[0, 1\]"):
        make_pulse("triangle", peak_g=10, duration=0.1, peak_fraction=1.5)
    with pytest.raises(ScenarioError, match="rise_fraction = -0.1"):
        make_pulse("trapezoid", peak_g=10, duration=0.1, rise_fraction=-0.1, fall_fraction=0.2)


def test_shape_constructors_validate():
    with pytest.raises(ScenarioError, match="HalfSine: pulse_duration = -1"):
        HalfSine(10.0, -1)
    with pytest.raises(ScenarioError, match="Trapezoid: rise \\+ plateau \\+ fall = 0"):
        Trapezoid(10.0, 0.0, 0.0, 0.0)
    with pytest.raises(ScenarioError, match="Trapezoid: fall = -0.01"):
        Trapezoid(10.0, 0.01, 0.0, -0.01)


def _reshaped(pulse, delay=0.0, gain=1.0):
    """``pulse`` delayed by ``delay`` [s] and scaled by ``gain``, as a 0.1 ms table."""
    t = np.arange(0.0, pulse.duration + 1e-12, 1e-4)
    return Tabulated(t + delay, gain * pulse.acceleration_array(t))


@pytest.mark.parametrize("name", STANDARD_PULSES)
def test_corridor_is_the_nominal_widened_by_3_ms_and_1_g(name):
    """The corridor files state their construction: the nominal ±1 g with ±3 ms timing
    slack. A pulse 2 ms late or 0.5 g higher at its peak lies inside; one 8 ms late (the
    10 g triangle's flank then lies > 1 g off beyond the slack) or 1.5 g higher does not.
    """
    sp = standard_pulse(name)
    peak_g = sp.nominal.peak / G
    assert in_corridor(_reshaped(sp.nominal, delay=0.002), sp.corridor)
    assert in_corridor(_reshaped(sp.nominal, gain=1 + 0.5 / peak_g), sp.corridor)
    assert not in_corridor(_reshaped(sp.nominal, delay=0.008), sp.corridor)
    assert not in_corridor(_reshaped(sp.nominal, gain=1 + 1.5 / peak_g), sp.corridor)


@pytest.mark.parametrize("name", STANDARD_PULSES)
def test_standard_pulse_corridor_admits_its_delta_v(name):
    sp = standard_pulse(name)
    assert sp.name == name
    assert abs(sp.nominal.delta_v - sp.delta_v) <= sp.delta_v_tolerance
    # The corridor must admit the required ΔV: its bounds integrate to either side of it.
    c = sp.corridor
    assert np.trapezoid(c.lower, c.time) <= sp.delta_v <= np.trapezoid(c.upper, c.time)
    assert "unconfirmed" in sp.source


def test_standard_pulse_numbers():
    """The derived numbers the docstrings state, from 16 km/h = 4.444 m/s and
    24 km/h = 6.667 m/s by hand (to the docstrings' rounding): medium 10 g triangle
    T = 2·ΔV/A = 90.6 ms; low 6 g trapezoid with quarter ramps T = ΔV/(0.75·A) = 100.7 ms;
    high mean 6.5 g: T = ΔV/(6.5 g) = 104.6 ms and plateau 6.5 g/0.75 = 8.67 g."""
    medium, low, high = (
        standard_pulse(n).nominal for n in ("euroncap_medium", "euroncap_low", "euroncap_high")
    )
    assert medium.duration == pytest.approx(0.0906, abs=1e-4)
    assert low.duration == pytest.approx(0.1007, abs=1e-4)
    assert high.duration == pytest.approx(0.1046, abs=1e-4)
    assert high.peak / G == pytest.approx(8.67, abs=5e-3)
    for pulse, kmh in ((medium, 16), (low, 16), (high, 24)):
        assert pulse.delta_v == pytest.approx(kmh / 3.6, rel=1e-12)
    assert KMH == 1 / 3.6


def test_corridor_rejects_pulses_outside_it():
    corridor = standard_pulse("euroncap_medium").corridor
    assert not in_corridor(make_pulse("triangle", peak_g=12, delta_v=16 * KMH), corridor)
    delayed = Tabulated(np.array([0.0, 0.01, 0.0553, 0.1006]), np.array([0.0, 0.0, 10 * G, 0.0]))
    assert not in_corridor(delayed, corridor)
    assert in_corridor(make_pulse("triangle", peak_g=10.5, delta_v=16 * KMH), corridor)


def test_corridor_validation(tmp_path):
    with pytest.raises(
        ScenarioError, match=r"index 1: lower = 2\.0; allowed: at most upper = 1\.0"
    ):
        Corridor(np.array([0.0, 0.1]), np.array([0.0, 2.0]), np.array([1.0, 1.0]), "test")
    path = write_csv(tmp_path, "time_s,lower_g\n0,0\n0.1,1\n", "corr.csv")
    with pytest.raises(ScenarioError, match="corr.csv: header .* needs time_s, lower_g, upper_g"):
        Corridor.from_csv(path)


def test_unknown_standard_pulse():
    allowed = "allowed: euroncap_high, euroncap_low, euroncap_medium"
    with pytest.raises(ScenarioError, match=f"'iihs' is not known; {allowed}"):
        standard_pulse("iihs")
