"""Bad scenario, joints, pulse and study input: one line naming the file, key and what is allowed.

Each case reproduces a defect of issue 13 (a traceback, a silent nonsense run or a message
that names no file) and checks the ScenarioError that replaces it; they fail on cfc37c4.
Three guards check what already held and must keep holding: plain names and the shipped
scenarios load, and ``scale --mass`` with a 400-digit number is one line. Variants start
from the seed scenario tests/corpus/scenario/viano.toml written next to the test's files.
"""

from __future__ import annotations

import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from helpers.messages import one_line

from rearimpact.cli import main
from rearimpact.config.scenario import load_scenario
from rearimpact.config.study import load_study
from rearimpact.constants import G
from rearimpact.engine.simulation import build
from rearimpact.exceptions import ScenarioError
from rearimpact.pulses.analytic import HalfSine, Trapezoid, Triangle, make_pulse
from rearimpact.pulses.tabulated import Tabulated

ROOT = Path(__file__).resolve().parents[1]
URDF = ROOT / "urdf" / "occupant_50m.urdf"
BASE = (
    (ROOT / "tests" / "corpus" / "scenario" / "viano.toml")
    .read_text()
    .replace('"../../../urdf/occupant_50m.urdf"', f'"{URDF.as_posix()}"')
)
JOINTS = ROOT / "rearimpact" / "data" / "joints_calibrated.toml"
BIG = "1" + "0" * 400  # a TOML integer no float holds
BOM = b"\xef\xbb\xbf"
PULSE = "time_s,accel_g\n0,0\n0.05,10\n0.1,0\n"


def edit(old: str, new: str, text: str = BASE) -> str:
    """Return ``text`` with ``old`` (which must occur exactly once) replaced by ``new``."""
    assert text.count(old) == 1, f"{old!r} occurs {text.count(old)} times"
    return text.replace(old, new)


def write(tmp_path: Path, content: str | bytes, name: str = "variant.toml") -> Path:
    path = tmp_path / name
    if isinstance(content, str):
        content = content.encode()
    path.write_bytes(content)
    return path


def fails(path: Path, *parts: str, load=load_scenario) -> str:
    """Load ``path``; check the ScenarioError is one line naming ``path`` and every part."""
    with pytest.raises(ScenarioError) as info:
        load(path)
    return one_line(str(info.value), str(path.resolve()), *parts)


# --- pulse ranges (issue item 2) -------------------------------------------------------

PULSE_RANGES = {
    "delta_v 1e308": (("delta_v = 4.2", "delta_v = 1e308"), "pulse.delta_v", "(0, 30] [m/s]"),
    "peak 1000 g": (("peak_g = 10.0", "peak_g = 1000"), "pulse.peak_g", "(0, 100] [g]"),
    "derived duration": (
        ("peak_g = 10.0", "peak_g = 1e-300"),
        "duration = 6.7",
        "allowed: [0.001, 1] s",
    ),
    "derived delta_v": (
        ("delta_v = 4.2", "duration = 1.0"),
        "delta_v = 62",
        "allowed: [0, 30] m/s",
    ),
    "duration 10 s": (("peak_g = 10.0", "duration = 10.0"), "pulse.duration", "[0.001, 1] [s]"),
}


@pytest.mark.parametrize("case", PULSE_RANGES)
def test_pulse_out_of_physical_range_is_refused(tmp_path, case):
    (old, new), *parts = PULSE_RANGES[case]
    fails(write(tmp_path, edit(old, new)), *parts)


@pytest.mark.parametrize(
    "build_pulse",
    [
        lambda: make_pulse("half_sine", peak_g=10, delta_v=1e308),
        lambda: make_pulse("triangle", peak_g=1e-9, delta_v=4.2),
        lambda: HalfSine(1e308, 0.067),
        lambda: Triangle(10 * G, 5.0),
        lambda: Trapezoid(200 * G, 0.01, 0.05, 0.01),
    ],
    ids=["make_pulse dv", "make_pulse derived", "HalfSine", "Triangle", "Trapezoid"],
)
def test_pulse_classes_check_their_ranges(build_pulse):
    with pytest.raises(ScenarioError, match=r"\S; allowed: (a number in )?[\[(]"):
        build_pulse()


def test_frontal_table_is_refused_naming_the_direction(tmp_path):
    path = write(tmp_path, "time_s,accel_g\n0,0\n0.05,-10\n0.1,0\n", "frontal.csv")
    fails(
        path,
        "delta_v = -4.903 m/s",
        "frontal impact",
        "allowed: [0, 30] m/s",
        load=Tabulated.from_csv,
    )


def test_rebound_table_reports_the_signed_extreme():
    # A rear pulse (net ΔV > 0) whose largest magnitude is a -15 g rebound sample.
    pulse = Tabulated(
        np.array([0.0, 0.04, 0.08, 0.09, 0.1]), np.array([0.0, 10.0, 0.0, -15.0, 0.0]) * G
    )
    assert pulse.delta_v > 0
    assert pulse.extreme == -15 * G  # the stored sample itself: exact
    assert pulse.describe().startswith("tabulated: peak -15.00 g,")


@pytest.mark.parametrize(
    "text, parts",
    [
        (
            "time_s,accel_g\n0,0\n0.05,150\n0.1,0\n",
            ("line 3", "accel_g = 150.0", "a magnitude <= 100 g"),
        ),
        ("time_s,accel_m_s2\n0,0\n0.05,1e308\n0.1,0\n", ("line 3", "a magnitude <= 980.665 m/s²")),
        ("time_s,accel_g\n0,0\n0.05,1\n1e6,0\n", ("duration = 1e+06 s", "[0.001, 1] s")),
        ("time_s,accel_g\n0,0\n1e-300,1\n0.1,0\n", ("line 3", "by 1e-06 s or more")),
    ],
    ids=["150 g", "1e308 m/s2", "1e6 s", "denormal step"],
)
def test_pulse_table_out_of_range_names_the_line(tmp_path, text, parts):
    fails(write(tmp_path, text, "pulse.csv"), *parts, load=Tabulated.from_csv)


# --- scenario name (issue item 11) ------------------------------------------------------


@pytest.mark.parametrize(
    "name", ["../../escape", "/etc/rearimpact", ".hidden", "..", "a b", "", "x" * 101, "tab\there"]
)
def test_scenario_name_must_be_plain(tmp_path, name):
    text = edit('name = "viano_22deg"', f"name = {name!r}".replace("'", '"'))
    fails(write(tmp_path, text), "name = ", "letters, digits, _ - .")


def test_plain_names_load(tmp_path):
    for name in ("dv_4.2", "seat-back_22", "A1"):
        assert load_scenario(write(tmp_path, edit('"viano_22deg"', f'"{name}"'))).name == name


def test_file_stem_used_as_name_must_be_plain(tmp_path):
    path = write(tmp_path, edit('name = "viano_22deg"\n', ""), "my scenario.toml")
    fails(path, "name = 'my scenario'", "the file stem", "set name")


def test_cli_refuses_an_escaping_name_before_simulating(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    path = write(tmp_path, edit('name = "viano_22deg"', 'name = "../../escape"'))
    assert main(["run", str(path)]) == 2
    err = capsys.readouterr().err
    one_line(err.strip(), "rearimpact: error: ", "name = '../../escape'")
    assert not (tmp_path / "out").exists() and not (tmp_path.parent / "escape").exists()


def test_cli_refuses_a_delta_v_of_1e308_before_simulating(tmp_path, capsys):
    path = write(tmp_path, edit("delta_v = 4.2", "delta_v = 1e308"))
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    one_line(capsys.readouterr().err.strip(), "pulse.delta_v = 1e+308")
    assert not (tmp_path / "out").exists()


# --- tracebacks turned into one line (issue item 3) -------------------------------------


@pytest.mark.parametrize(
    "content",
    [
        edit("[occupant]", "x = " + "[" * 3000 + "]" * 3000 + "\n[occupant]").encode(),
        b"\xff\xfe" + BASE.encode("utf-16-le"),
    ],
    ids=["deep nesting", "UTF-16"],
)
def test_console_prints_one_line_not_a_traceback(tmp_path, content):
    path = write(tmp_path, content)
    proc = subprocess.run(
        [sys.executable, "-m", "rearimpact.cli", "run", str(path), "--out", str(tmp_path / "out")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2, proc.stderr
    assert len(proc.stderr.splitlines()) == 1, proc.stderr
    assert proc.stderr.startswith(f"rearimpact: error: {path.resolve()}: ")
    assert not (tmp_path / "out").exists()


HUGE_NUMBERS = {
    "simulation.duration": ("duration = 0.3", f"duration = {BIG}"),
    "pulse.peak_g": ("peak_g = 10.0", f"peak_g = {BIG}"),
    "posture.knee_left": ("head_level = 0.762", f"head_level = 0.762\nknee_left = {BIG}"),
    "posture.neck": ("head_level = 0.762", f"head_level = 0.762\nneck = [{BIG}, 0, 0]"),
    "belts.lap.path[0].anchor": ("[-0.10, 0.25, -0.12]", f"[{BIG}, 0.25, -0.12]"),
    "seat.back_angle_deg": ("back_angle_deg = 22.0", f"back_angle_deg = -{BIG}"),
}


@pytest.mark.parametrize("key", HUGE_NUMBERS)
def test_400_digit_integer_is_one_short_line(tmp_path, key):
    message = fails(write(tmp_path, edit(*HUGE_NUMBERS[key])), f"{key} = ", "allowed: ")
    # The value is shown shortened: the message stays readable (the path plus ~150 chars).
    assert len(message) < len(str(tmp_path)) + 250, message


def test_non_utf8_scenario_names_the_line(tmp_path):
    data = BASE.encode().replace(b"Viano (1992)", b"Vi\xe4no (1992)")
    fails(write(tmp_path, data), "line 3: byte 0xe4 is not UTF-8 text")


def test_scenario_with_byte_order_mark_loads(tmp_path):
    assert load_scenario(write(tmp_path, BOM + BASE.encode())).name == "viano_22deg"


@pytest.mark.parametrize(
    "value",
    ["[" * 2000 + "]" * 2000, "{a = " * 2000 + "1" + "}" * 2000, "[" * 20 + "]" * 20],
    ids=["arrays", "tables", "20 arrays"],
)
def test_deep_nesting_is_refused(tmp_path, value):
    fails(
        write(tmp_path, edit("[occupant]", f"x = {value}\n[occupant]")),
        "nested deeper than 16 levels",
    )


def test_non_utf8_and_bom_joints_file(tmp_path):
    scenario = edit("[occupant]\n", '[occupant]\njoints = "j.toml"\n')
    path = write(tmp_path, scenario)
    write(tmp_path, BOM + JOINTS.read_bytes(), "j.toml")
    assert load_scenario(path).joints == (tmp_path / "j.toml").resolve()
    write(tmp_path, b"# \xff\n" + JOINTS.read_bytes(), "j.toml")
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    one_line(str(info.value), str(tmp_path / "j.toml"), "line 1: byte 0xff is not UTF-8")


def table_scenario(tmp_path: Path, pulse: bytes) -> Path:
    write(tmp_path, pulse, "pulse.csv")
    text = edit(
        'shape = "half_sine"\npeak_g = 10.0\ndelta_v = 4.2', 'shape = "table"\nfile = "pulse.csv"'
    )
    return write(tmp_path, text)


def test_non_utf8_pulse_csv(tmp_path):
    path = table_scenario(tmp_path, PULSE.replace("0.05,10", "0.05,10\xb0").encode("latin-1"))
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    one_line(str(info.value), str(tmp_path / "pulse.csv"), "line 3: byte 0xb0 is not UTF-8")


def test_pulse_csv_with_byte_order_mark_loads(tmp_path):
    pulse = load_scenario(table_scenario(tmp_path, BOM + PULSE.encode())).pulse
    assert pulse.peak == 10 * G  # the 10 g sample times G, as from_csv computes it: exact


@pytest.mark.parametrize(
    "text, parts",
    [
        (
            PULSE.replace("0.05,10", '0.05,"' + "1" * 131_073 + '"'),
            ("line 3", "field larger than field limit (131072)"),
        ),
        (PULSE.replace("0.05,10", '0.05,"10\n5"'), ("line 4", "time_s = '5\"'; allowed: a number")),
    ],
    ids=["long field", "quoted newline"],
)
def test_csv_row_errors_name_the_line(tmp_path, text, parts):
    fails(write(tmp_path, text, "pulse.csv"), *parts, load=Tabulated.from_csv)


STUDY = """name = "study"
base = "variant.toml"
[design]
type = "{kind}"
{extra}
[design.parameters]
"seat.back_angle_deg" = {values}
[[metrics]]
channel = "head_chest_rotation_deg"
"""


@pytest.mark.parametrize(
    "kind, extra, values",
    [
        ("grid", "", f"[9.0, {BIG}]"),
        ("lhs", "samples = 2\nseed = 0", f"[-{BIG}, 35.0]"),
    ],
    ids=["grid", "lhs span"],
)
def test_study_400_digit_numbers(tmp_path, kind, extra, values):
    write(tmp_path, BASE)
    study = write(tmp_path, STUDY.format(kind=kind, extra=extra, values=values), "study.toml")
    fails(study, "design.parameters.seat.back_angle_deg = ", "allowed: ", load=load_study)


def test_study_and_base_scenario_utf8(tmp_path):
    study = write(tmp_path, STUDY.format(kind="grid", extra="", values="[9.0, 22.0]"), "study.toml")
    write(tmp_path, BOM + BASE.encode())
    assert len(load_study(study).cases) == 2
    write(tmp_path, b"\xff" + BASE.encode())
    with pytest.raises(ScenarioError) as info:
        load_study(study)
    one_line(str(info.value), str(tmp_path / "variant.toml"), "line 1: byte 0xff")
    write(tmp_path, BASE)
    write(tmp_path, b"#\xc3\n" + study.read_bytes(), "study.toml")
    fails(study, "line 1: byte 0xc3", load=load_study)


# --- messages that named no file (issue item 4) -----------------------------------------


def test_min_step_message_names_the_file(tmp_path):
    text = edit('method = "rk4"', 'method = "dopri5"\nmin_step = 1e-3\nmax_step = 1e-3')
    fails(
        write(tmp_path, text),
        "integrator.min_step = 0.001; allowed: a step below max_step = 0.001 [s]",
    )


def test_empty_joints_file_names_both_files(tmp_path):
    path = write(tmp_path, edit("[occupant]\n", '[occupant]\njoints = "j.toml"\n'))
    write(tmp_path, "# no laws\n", "j.toml")
    fails(path, "occupant.joints = 'j.toml'", f"{tmp_path / 'j.toml'} has none")


BUILD_ERRORS = {
    "unknown posture joint": (
        ("head_level = 0.762", "head_level = 0.762\ntail = 3.0"),
        "posture.tail: the occupant",
    ),
    "angle for a spherical joint": (
        ("head_level = 0.762", "head_level = 0.762\nlower_neck = 3.0"),
        "posture.lower_neck = [3.0]; joint 'lower_neck' needs a rotation vector",
    ),
    "vector for a revolute joint": (
        ("head_level = 0.762", "head_level = 0.762\nknee_left = [1, 2, 3]"),
        "posture.knee_left = [1.0, 2.0, 3.0]; joint 'knee_left' needs one angle",
    ),
    "coincident belt points": (
        ("{ anchor = [-0.10, -0.25, -0.12] }", '{ link = "pelvis", point = [0.10, -0.14, 0.02] }'),
        "belt 'lap': distance of path points 2 and 3 = 0.0; allowed: at least 1e-06 [m]",
    ),
}


@pytest.mark.parametrize("case", BUILD_ERRORS)
def test_build_errors_name_the_scenario(tmp_path, case):
    (old, new), part = BUILD_ERRORS[case]
    path = write(tmp_path, edit(old, new))
    fails(path, part, load=lambda p: build(load_scenario(p)))


def test_partial_joints_file_names_the_joints_file(tmp_path):
    laws = JOINTS.read_text()
    knee = laws.index("[knee_left")
    path = write(tmp_path, edit("[occupant]\n", '[occupant]\njoints = "j.toml"\n'))
    write(tmp_path, laws[:knee], "j.toml")
    with pytest.raises(ScenarioError) as info:
        build(load_scenario(path))
    one_line(str(info.value), f"{tmp_path / 'j.toml'}: joints: no joint law", "knee_left")


@pytest.mark.parametrize(
    "old, new",
    [
        ("[belts.lap]", '[belts."lap\\nbelt"]'),
        ("head_level = 0.762", '"knee\\nleft" = 3.0'),
        ('{ link = "pelvis", point = [0.10, 0.14', '{ link = "pel\\u2028vis", point = [0.10, 0.14'),
    ],
    ids=["belt", "posture", "link"],
)
def test_names_with_line_breaks_are_refused_on_one_line(tmp_path, old, new):
    fails(write(tmp_path, edit(old, new)), "allowed: ")


def test_shipped_scenarios_still_load():
    for path in sorted((ROOT / "scenarios").glob("*.toml")):
        scenario = load_scenario(path)
        assert re.fullmatch(r"[\w.-]+", scenario.name)
        assert math.isfinite(scenario.pulse.delta_v) and 0 < scenario.pulse.delta_v <= 30


def test_pulse_api_refuses_a_400_digit_integer():
    with pytest.raises(
        ScenarioError, match=r"peak_g = 1000.*; allowed: a number in \(0, 100\] \[g\]"
    ):
        make_pulse("half_sine", peak_g=int(BIG), duration=0.1)


def test_scale_with_a_400_digit_mass_is_one_line(tmp_path, capsys):
    # Regression guard: this already held on cfc37c4 (argparse reads the digits as inf).
    out = tmp_path / "me.urdf"
    assert main(["scale", "--stature", "1.75", "--mass", BIG, "-o", str(out)]) == 2
    one_line(capsys.readouterr().err.strip(), "rearimpact: error: ", "mass = inf")
    assert not out.exists()
