"""Scenario files: every shipped file loads as documented; every bad input is named.

Each bad variant starts from the stand-alone form of scenarios/viano_22deg.toml (kept in
tests/corpus/paper_scenarios_before/; urdf path made absolute so the file can live in
tmp_path) and changes one thing. The error must name the file, the dotted key, the bad
value and what is allowed.
"""

from __future__ import annotations

import functools
import re
from pathlib import Path

import pytest
from helpers.messages import one_line

from rearimpact.config.scenario import Scenario, load_scenario
from rearimpact.exceptions import ScenarioError

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = sorted((ROOT / "scenarios").glob("*.toml"))
SEAT_VARIANTS = {
    "euroncap_medium_yielding": "euroncap_medium",
    "typical_modern": "euroncap_medium",
    "typical_modern_rigid": "euroncap_medium",
}
"""Shipped scenarios that run a standard pulse on another seat: the pulse each runs."""
URDF = ROOT / "urdf" / "occupant_50m.urdf"
BASE = (
    (ROOT / "tests/corpus/paper_scenarios_before/viano_22deg.toml")
    .read_text()
    .replace('urdf = "../../../urdf/occupant_50m.urdf"', f'urdf = "{URDF.as_posix()}"')
)
LAP = "[belts.lap]"


def edit(old: str, new: str) -> str:
    """Return BASE with ``old`` (which must occur exactly once) replaced by ``new``."""
    assert BASE.count(old) == 1, f"{old!r} occurs {BASE.count(old)} times in the base file"
    return BASE.replace(old, new)


def fails(tmp_path: Path, text: str, *parts: str) -> str:
    """Write ``text``, load it, and check the ScenarioError holds the file and every part."""
    path = tmp_path / "variant.toml"
    path.write_text(text)
    with pytest.raises(ScenarioError, match=re.escape(str(path.resolve()))) as info:
        load_scenario(path)
    return one_line(str(info.value), *parts)


def test_base_variant_loads(tmp_path):
    path = tmp_path / "variant.toml"
    path.write_text(BASE)
    scenario = load_scenario(path)
    assert scenario.occupant == URDF
    assert scenario.name == "viano_22deg"


UNKNOWN_KEYS = {
    "top level": (edit("[occupant]", "colour = 1\n\n[occupant]"), "'colour'"),
    "seat": (edit("headrest = false", "headrest = false\ncolour = 1"), "'seat.colour'"),
    "pulse": (edit("delta_v = 4.2", "delta_v = 4.2\ncolour = 1"), "'pulse.colour'"),
    "contact.seat_pan": (
        edit(LAP, f"[contact.seat_pan]\ncolour = 1\n\n{LAP}"),
        "'contact.seat_pan.colour'",
    ),
    "belts.lap": (edit("slack = 0.05", "slack = 0.05\ncolour = 1"), "'belts.lap.colour'"),
}


@pytest.mark.parametrize("where", UNKNOWN_KEYS)
def test_unknown_key(tmp_path, where):
    text, key = UNKNOWN_KEYS[where]
    message = fails(tmp_path, text, f"unknown key {key}", "allowed here:")
    if where == "seat":
        assert "back_angle_deg" in message.split("allowed here:")[1]


BAD_VALUES = {
    "string for number": (
        edit("back_angle_deg = 22.0", 'back_angle_deg = "22"'),
        ("seat.back_angle_deg = '22'", "allowed: a number in [0, 60] [deg]"),
    ),
    "bool for number": (
        edit("duration = 0.3", "duration = true"),
        ("simulation.duration = True", "allowed: a number in (0, 5] [s]"),
    ),
    "vector of 2": (
        edit("{ anchor = [-0.10, 0.25, -0.12] }", "{ anchor = [-0.10, 0.25] }"),
        ("belts.lap.path[0].anchor = [-0.1, 0.25]", "allowed: a list of 3 numbers"),
    ),
    "negative stiffness": (
        edit(LAP, f"[contact.seat_pan]\nK0 = -1\n\n{LAP}"),
        ("contact.seat_pan.K0 = -1", "allowed: a number in (0, inf) [N/m]"),
    ),
    "E = 1": (
        edit(LAP, f"[contact.seatback]\nE = 1.0\n\n{LAP}"),
        ("contact.seatback.E = 1.0", "allowed: a number in [0, 1)"),
    ),
    "S = 0": (
        edit(LAP, f"[contact.headrest]\nS = 0.0\n\n{LAP}"),
        ("contact.headrest.S = 0.0", "allowed: a number in (0, inf) [m]"),
    ),
    "S < 0": (
        edit(LAP, f"[contact.floor]\nS = -0.01\n\n{LAP}"),
        ("contact.floor.S = -0.01", "allowed: a number in (0, inf) [m]"),
    ),
    "back angle 75": (
        edit("back_angle_deg = 22.0", "back_angle_deg = 75.0"),
        ("seat.back_angle_deg = 75.0", "allowed: a number in [0, 60] [deg]"),
    ),
    "negative duration": (
        edit("duration = 0.3", "duration = -0.3"),
        ("simulation.duration = -0.3", "allowed: a number in (0, 5] [s]"),
    ),
    "negative pulse duration": (
        edit("peak_g = 10.0", "duration = -0.1"),
        ("pulse.duration = -0.1", "allowed: a number in [0.001, 1] [s]"),
    ),
    "output interval above duration": (
        edit("duration = 0.3", "duration = 0.005").replace(
            "output_interval = 1e-4", "output_interval = 0.01"
        ),
        (
            "simulation.output_interval = 0.01",
            "simulation.duration = 0.005",
            "allowed: a value that divides",
        ),
    ),
    "output interval not dividing duration": (
        edit("output_interval = 1e-4", "output_interval = 7e-4"),
        ("simulation.output_interval = 0.0007", "allowed: a value that divides"),
    ),
    "negative belt slack": (
        edit("slack = 0.05", "slack = -0.05"),
        ("belts.lap.slack = -0.05", "allowed: a number in [0, 1] [m]"),
    ),
    "links not a list": (
        edit(LAP, f'[contact.seat_pan]\nlinks = "pelvis"\n\n{LAP}'),
        ("contact.seat_pan.links = 'pelvis'", "allowed: a non-empty list of link names"),
    ),
    "three pulse specifiers": (
        edit("delta_v = 4.2", "delta_v = 4.2\nduration = 0.067"),
        (
            "[pulse]",
            "give exactly two of peak_g, duration, delta_v",
            "got peak_g, duration, delta_v",
        ),
    ),
    "one pulse specifier": (
        edit("peak_g = 10.0\n", ""),
        ("[pulse]", "give exactly two of peak_g, duration, delta_v", "got delta_v"),
    ),
    "unknown shape": (
        edit('shape = "half_sine"', 'shape = "sawtooth"'),
        ("pulse.shape = 'sawtooth'", "allowed: one of half_sine, triangle, trapezoid, table"),
    ),
    "table without its file": (
        edit(
            'shape = "half_sine"\npeak_g = 10.0\ndelta_v = 4.2',
            'shape = "table"\nfile = "no_such_pulse.csv"',
        ),
        ("pulse.file = 'no_such_pulse.csv'", "allowed: an existing file", "no_such_pulse.csv"),
    ),
    "occupant urdf missing": (
        edit(f'urdf = "{URDF.as_posix()}"', 'urdf = "no_such_occupant.urdf"'),
        ("occupant.urdf = 'no_such_occupant.urdf'", "allowed: an existing file"),
    ),
    "euler": (
        edit('method = "rk4"', 'method = "euler"'),
        ("integrator.method = 'euler'", "allowed: one of rk4, dopri5"),
    ),
    "no pulse": (
        edit('[pulse]\nshape = "half_sine"\npeak_g = 10.0\ndelta_v = 4.2\n', ""),
        ("missing key 'pulse'",),
    ),
    "syntax": (
        edit("[seat]", "[seat"),
        ("not valid TOML", "line"),
    ),
}


@pytest.mark.parametrize("case", BAD_VALUES)
def test_bad_value(tmp_path, case):
    text, parts = BAD_VALUES[case]
    fails(tmp_path, text, *parts)


def test_table_pulse_file_found_relative_to_scenario(tmp_path):
    (tmp_path / "sled.csv").write_text("time_s,accel_g\n0.0,0.0\n0.05,10.0\n0.1,0.0\n")
    text = edit(
        'shape = "half_sine"\npeak_g = 10.0\ndelta_v = 4.2', 'shape = "table"\nfile = "sled.csv"'
    )
    path = tmp_path / "variant.toml"
    path.write_text(text)
    pulse = load_scenario(path).pulse
    # triangle 10 g over 0.1 s: delta-V = 0.5 * 0.1 * 10 * 9.80665; exact up to rounding
    assert pulse.delta_v == pytest.approx(0.5 * 0.1 * 10 * 9.80665, rel=1e-12)


def test_missing_file(tmp_path):
    path = tmp_path / "absent.toml"
    with pytest.raises(ScenarioError, match=re.escape(f"{path}: file not found")):
        load_scenario(path)


def test_shipped_scenarios_are_the_paper_runs_and_the_standard_pulses():
    """Each shipped file is one of the paper's twelve runs (Figs 6-15) or one of the
    registered standard pulses, or a seat variant of one (:data:`SEAT_VARIANTS`), and each
    of those has its file: a stray, renamed or missing scenario is named."""
    from rearimpact.paper.reproduce import RUNS
    from rearimpact.pulses.standard_pulses import STANDARD_PULSES

    assert len(RUNS) == 12
    assert {p.stem for p in SCENARIOS} == {*RUNS, *STANDARD_PULSES, *SEAT_VARIANTS}


def _comment_numbers(path: Path) -> tuple[float, float]:
    """ΔV [m/s] and seatback angle [deg] stated in the file's opening comment."""
    comment = "\n".join(line for line in path.read_text().splitlines() if line.startswith("#"))
    delta_v = re.search(r"delta-V (\d+(?:\.\d+)?) m/s", comment)
    angle = re.search(r"seatback (\d+) deg", comment)
    assert delta_v and angle, f"{path.name}: comment does not state delta-V and seatback angle"
    return float(delta_v.group(1)), float(angle.group(1))


shipped = functools.cache(load_scenario)
"""A shipped scenario, loaded once for the checks of it below."""
each_shipped = pytest.mark.parametrize("path", SCENARIOS, ids=[p.stem for p in SCENARIOS])


@each_shipped
def test_shipped_scenario_is_named_after_its_file_and_seats_the_50m(path):
    scenario = shipped(path)
    assert isinstance(scenario, Scenario)
    assert (scenario.name, scenario.occupant) == (path.stem, URDF)


@each_shipped
def test_shipped_scenario_pulse_is_the_one_its_comment_states(path):
    scenario = shipped(path)
    delta_v, _ = _comment_numbers(path)
    if path.stem.startswith("euroncap") or path.stem in SEAT_VARIANTS:
        from rearimpact.pulses.standard_pulses import standard_pulse

        assert scenario.pulse == standard_pulse(SEAT_VARIANTS.get(path.stem, path.stem)).nominal
        # the comment states delta-V rounded to 0.01 m/s
        assert scenario.pulse.delta_v == pytest.approx(delta_v, abs=0.005)
    else:
        assert delta_v in (4.2, 6.4, 9.6)
        # delta-V = 2 * peak * T / pi is computed from the file's two specifiers: rounding
        assert scenario.pulse.delta_v == pytest.approx(delta_v, rel=1e-9)
    if path.stem.startswith("viano"):
        # "10 g peak" in the comment; peak is given directly, so exact up to rounding
        assert scenario.pulse.peak == pytest.approx(10.0 * 9.80665, rel=1e-12)


@each_shipped
def test_shipped_scenario_seatback_angle_is_the_one_its_comment_and_name_state(path):
    scenario = shipped(path)
    _, angle = _comment_numbers(path)
    assert scenario.seat.back_angle_deg == angle
    named = re.search(r"(\d+)deg$", path.stem)
    if named:
        assert scenario.seat.back_angle_deg == float(named.group(1))


def _implied_headrest(stem: str) -> bool | None:
    """Whether the seat of a shipped file has a headrest, where its name or protocol says:
    Euro NCAP seats have one; ``headrest_*`` and ``no_headrest_*`` say so; else None."""
    if stem.startswith("euroncap") or stem in SEAT_VARIANTS:
        return True
    return stem.startswith("headrest") if stem.startswith(("headrest", "no_headrest")) else None


HEADREST_IMPLIED = {p.stem: h for p in SCENARIOS if (h := _implied_headrest(p.stem)) is not None}


@pytest.mark.parametrize("stem", HEADREST_IMPLIED)
def test_shipped_scenario_has_the_headrest_its_name_or_protocol_implies(stem):
    assert shipped(ROOT / "scenarios" / f"{stem}.toml").seat.headrest is HEADREST_IMPLIED[stem]


def test_posture_naming_an_unknown_joint_is_rejected(tmp_path):
    import rearimpact

    text = BASE.replace("[posture]\n", "[posture]\nwrist_left = 10.0\n")
    path = tmp_path / "bad_posture.toml"
    path.write_text(text)
    with pytest.raises(ScenarioError, match=r"posture\.wrist_left.*no such joint.*lumbar"):
        rearimpact.build(rearimpact.load_scenario(path))


def test_posture_with_wrong_arity_is_rejected(tmp_path):
    import rearimpact

    text = BASE.replace("[posture]\n", "[posture]\nknee_left = [1.0, 2.0, 3.0]\n")
    path = tmp_path / "bad_posture.toml"
    path.write_text(text)
    with pytest.raises(ScenarioError, match=r"posture\.knee_left.*one angle"):
        rearimpact.build(rearimpact.load_scenario(path))
