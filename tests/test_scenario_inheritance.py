"""Scenario inheritance: ``base = "other.toml"`` merges the base's tables under the child's.

The paper scenarios are children of ``scenarios/bases/``; their resolved records must equal
those of the stand-alone files they replaced, kept verbatim (only the URDF path adapted to
their folder) in ``tests/corpus/paper_scenarios_before/``. A recalibration that changes
``backset`` or ``head_level`` in the bases must update those expectations too.
"""

from __future__ import annotations

import dataclasses
import tomllib
from pathlib import Path

import pytest

import rearimpact.paper.calibration as calibration
from rearimpact.config.scenario import load_scenario, scenario_from_data
from rearimpact.config.study import load_study
from rearimpact.exceptions import ScenarioError

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ROOT / "scenarios"
BEFORE = ROOT / "tests" / "corpus" / "paper_scenarios_before"
PAPER = sorted(BEFORE.glob("*.toml"))
URDF = ROOT / "urdf" / "occupant_50m.urdf"
CALIBRATION = ROOT / "rearimpact" / "data" / "calibration.toml"


def test_the_twelve_paper_scenarios_are_kept_as_expectations():
    assert len(PAPER) == 12


@pytest.mark.parametrize("before", PAPER, ids=lambda p: p.stem)
def test_paper_scenario_resolves_to_the_record_of_its_former_stand_alone_file(before):
    new = load_scenario(SCENARIOS / before.name)
    old = load_scenario(before)
    assert new == old.replace(path=new.path)
    assert tomllib.loads((SCENARIOS / before.name).read_text())["base"].startswith("bases/")


def test_the_bases_hold_the_calibrated_values_once():
    """backset and head_level are written in one base each, rounded as the report says."""
    values = tomllib.loads(CALIBRATION.read_text())["parameters"]
    root = tomllib.loads((SCENARIOS / "bases" / "huang1998.toml").read_text())
    headrest = tomllib.loads((SCENARIOS / "bases" / "huang1998_headrest.toml").read_text())
    assert root["posture"]["head_level"] == round(values["head_level"], 3)
    assert headrest["seat"]["backset"] == round(values["backset"], 3)
    for path in SCENARIOS.glob("*.toml"):
        data = tomllib.loads(path.read_text())
        assert "head_level" not in data.get("posture", {}), path.name
        assert "backset" not in data.get("seat", {}), path.name


def write(folder: Path, name: str, text: str) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / name
    path.write_text(text)
    return path


BASE = f"""
[occupant]
urdf = "{URDF}"
[pulse]
shape = "half_sine"
delta_v = 4.2
duration = 0.1
[seat]
back_angle_deg = 9.0
backset = 0.08
[belts.lap]
slack = 0.05
path = [{{ anchor = [-0.1, 0.25, -0.12] }}, {{ link = "pelvis", point = [0.1, 0.14, 0.02] }},
        {{ anchor = [-0.1, -0.25, -0.12] }}]
"""


def test_child_overrides_key_by_key_recursively_and_arrays_whole(tmp_path):
    write(tmp_path / "b", "base.toml", BASE)
    child = write(
        tmp_path,
        "child.toml",
        """base = "b/base.toml"
[seat]
backset = 0.12
[belts.lap]
path = [{ anchor = [-0.1, 0.25, -0.12] }, { link = "pelvis", point = [0.1, 0.0, 0.02] }]
""",
    )
    scenario = load_scenario(child)
    assert scenario.name == "child"
    assert scenario.seat.backset == 0.12
    assert scenario.seat.back_angle_deg == 9.0
    belt = scenario.belts[0]
    assert belt.law.slack == 0.05
    assert len(belt.path) == 2


def test_relative_paths_resolve_against_the_file_that_wrote_them(tmp_path):
    """The base's pulse CSV is found next to the base, the child's URDF next to the child."""
    pulse = "time_s,accel_g\n0,0\n0.05,5\n0.1,0\n"
    write(tmp_path / "b", "pulse.csv", pulse)
    write(
        tmp_path / "b",
        "base.toml",
        BASE.replace(f'urdf = "{URDF}"', 'urdf = "nowhere.urdf"').replace(
            'shape = "half_sine"\ndelta_v = 4.2\nduration = 0.1',
            'shape = "table"\nfile = "pulse.csv"',
        ),
    )
    (tmp_path / "c").mkdir()
    (tmp_path / "c" / "man.urdf").write_text(URDF.read_text())
    child = write(
        tmp_path / "c", "child.toml", 'base = "../b/base.toml"\n[occupant]\nurdf = "man.urdf"\n'
    )
    scenario = load_scenario(child)
    assert scenario.occupant == (tmp_path / "c" / "man.urdf").resolve()
    assert scenario.pulse.duration == pytest.approx(0.1)


def test_a_missing_base_names_the_child_and_the_key(tmp_path):
    child = write(tmp_path, "child.toml", 'base = "gone.toml"\n')
    with pytest.raises(ScenarioError) as info:
        load_scenario(child)
    message = str(info.value)
    assert message.startswith(f"{child}: base = 'gone.toml'; allowed: an existing scenario file")
    assert str(tmp_path / "gone.toml") in message
    assert "\n" not in message


def test_a_base_that_is_not_a_string_is_refused(tmp_path):
    child = write(tmp_path, "child.toml", "base = 3\n")
    with pytest.raises(ScenarioError, match=r"child.toml: base = 3; allowed: the path of a"):
        load_scenario(child)


def test_a_cycle_of_bases_is_refused_naming_the_chain(tmp_path):
    a = write(tmp_path, "a.toml", 'base = "b.toml"\n')
    b = write(tmp_path, "b.toml", 'base = "c.toml"\n')
    c = write(tmp_path, "c.toml", 'base = "b.toml"\n')
    with pytest.raises(ScenarioError) as info:
        load_scenario(a)
    assert str(info.value) == (
        f"{a}: base files form a cycle ({b} -> {c} -> {b}); allowed: a chain of base "
        "files that ends in a file without 'base'"
    )


def test_a_file_naming_itself_as_base_is_a_cycle(tmp_path):
    a = write(tmp_path, "a.toml", 'base = "a.toml"\n')
    with pytest.raises(ScenarioError, match="base files form a cycle"):
        load_scenario(a)


def test_old_files_without_base_still_load():
    scenario = load_scenario(SCENARIOS / "euroncap_low.toml")
    assert scenario.name == "euroncap_low"


def test_a_study_base_scenario_may_itself_use_base(tmp_path):
    study = write(
        tmp_path,
        "study.toml",
        f"""base = "{SCENARIOS / "viano_22deg.toml"}"
[design]
type = "list"
[[design.cases]]
"seat.back_angle_deg" = 9.0
[[design.cases]]
"seat.back_angle_deg" = 35.0
[[metrics]]
channel = "head_chest_rotation_deg"
stat = "max"
""",
    )
    loaded = load_study(study)
    scenario = loaded.scenario(loaded.cases[1])
    expected = load_scenario(SCENARIOS / "viano_22deg.toml")
    assert scenario == expected.replace(
        name=scenario.name, seat=dataclasses.replace(expected.seat, back_angle_deg=35.0)
    )


def test_unmerged_data_with_base_is_refused_by_scenario_from_data(tmp_path):
    child = write(tmp_path, "child.toml", f'base = "{SCENARIOS / "viano_22deg.toml"}"\n')
    with pytest.raises(ScenarioError, match=r"child.toml: base = '.*'; allowed: base only in"):
        scenario_from_data(tomllib.loads(child.read_text()), child)


def test_calibrate_names_the_base_files_that_hold_its_scenario_values():
    """Each line names an existing base whose table holds that key (where the copy goes)."""
    result = calibration.Calibration(
        {
            "backset": 0.1234,
            "neck_extension_scale": 0.2,
            "neck_extension_stop_deg": 14.0,
            "head_level": 0.7,
        },
        {},
        (),
        1,
    )
    lines = calibration.copy_instructions(result, SCENARIOS)
    assert lines == [
        f"set backset = 0.123 in [seat] of {SCENARIOS / 'bases/huang1998_headrest.toml'}",
        f"set head_level = 0.700 in [posture] of {SCENARIOS / 'bases/huang1998.toml'}",
    ]
    for key, (base, table) in calibration.SCENARIO_HOMES.items():
        assert key in tomllib.loads((SCENARIOS / base).read_text())[table]
