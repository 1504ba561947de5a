"""A scenario's ``[joints]`` values replace values of its joint set; studies vary them.

Short runs: 5 ms, no settling (as tests/test_study_checks.py makes them).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from rearimpact.cli import main
from rearimpact.config.scenario import load_scenario
from rearimpact.config.study import load_study
from rearimpact.engine.simulation import build
from rearimpact.exceptions import ScenarioError
from rearimpact.model.joint_laws import load_joint_laws
from rearimpact.studies.results_table import TABLE

ROOT = Path(__file__).resolve().parents[1]
BASE = ROOT / "scenarios" / "headrest_22deg.toml"
SHORT = "[simulation]\nduration = 0.005\nsettle_time = 0.0\noutput_interval = 1e-3\n"


def scenario_file(tmp_path: Path, joints: str) -> Path:
    path = tmp_path / "s.toml"
    path.write_text(f'base = "{BASE.as_posix()}"\n{SHORT}{joints}')
    return path


def test_neck_group_sets_extension_of_both_neck_joints_only(tmp_path):
    text = "[joints.neck.y]\nk1_neg = 40.0\nlower = -0.3\n[joints.knee_left]\nk1 = 2.0\n"
    sim = build(load_scenario(scenario_file(tmp_path, text)))
    shipped = load_joint_laws(load_scenario(BASE).joints)
    for joint in ("lower_neck", "upper_neck"):
        y, y0 = sim.joint_laws[joint][1], shipped[joint][1]
        assert (y.k1_neg, y.lower) == (40.0, -0.3)
        assert (y.k1_pos, y.upper, y.k_stop_lower) == (y0.k1_pos, y0.upper, y0.k_stop_lower)
        assert sim.joint_laws[joint][0] == shipped[joint][0]
    knee = sim.joint_laws["knee_left"]
    assert (knee.k1_neg, knee.k1_pos) == (2.0, 2.0)
    assert sim.joint_laws["knee_right"] == shipped["knee_right"]


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (
            "[joints.neck.y]\nk1_neg = -1.0\n",
            r"s\.toml: joints\.neck\.y\.k1_neg = -1\.0; "
            r"allowed: a number in \[0, inf\) \[N·m/rad\]$",
        ),
        (
            "[joints.neck.y]\nk1 = 1.0\nk1_pos = 2.0\n",
            r"s\.toml: joints\.neck\.y\.k1 and joints\.neck\.y\.k1_pos both given",
        ),
        (
            "[joints.neck.y]\nk1_neg = 1.0\n[joints.upper_neck.y]\nk1_neg = 2.0\n",
            r"s\.toml: joints\.neck\.y\.k1_neg sets upper_neck k1_neg, which "
            r"joints\.upper_neck\.y\.k1_neg sets too",
        ),
        (
            "[joints.neck.w]\nk1 = 1.0\n",
            r"s\.toml: unknown key .joints\.neck\.w.; allowed here: x, y, z",
        ),
    ],
)
def test_bad_joint_values_are_one_line(tmp_path, text, message):
    with pytest.raises(ScenarioError, match=message) as info:
        load_scenario(scenario_file(tmp_path, text))
    assert "\n" not in str(info.value)


def study(tmp_path: Path, parameters: str) -> Path:
    path = tmp_path / "study.toml"
    path.write_text(
        f'name = "n"\nbase = "{BASE.as_posix()}"\n[fixed]\n"simulation.duration" = 0.005\n'
        '"simulation.settle_time" = 0.0\n"simulation.output_interval" = 1e-3\n'
        f'[design]\ntype = "grid"\n[design.parameters]\n{parameters}\n'
        '[[metrics]]\nchannel = "head_chest_rotation_deg"\n'
    )
    return path


@pytest.mark.parametrize(
    ("key", "valid"),
    [
        ("joints.neck.y.k1_extension", "allowed: a key of [joints.neck.y]: k1, k1_neg, k1_pos"),
        ("joints.necc.y.k1_neg", "allowed: a key of [joints]: lumbar, thoracic"),
        ("joints.neck.w.k1_neg", "allowed: a key of [joints.neck]: x, y, z"),
    ],
)
def test_unknown_joint_axis_or_key_is_refused_before_any_case(tmp_path, capsys, key, valid):
    out = tmp_path / "out"
    path = study(tmp_path, f'"{key}" = [40.0, 60.0]')
    status = main(["sweep", str(path), "--out", str(out), "--workers", "1"])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and len(err) == 1, err
    assert f"scenario key = {key!r}; {valid}" in err[0]
    assert not (out / TABLE).exists()


def test_cases_with_other_extension_stiffness_do_not_share_a_settled_state(tmp_path):
    loaded = load_study(study(tmp_path, '"joints.neck.y.k1_neg" = [40.0, 60.0]'))
    first, second = (build(loaded.scenario(case)).settling_key() for case in loaded.cases)
    assert first != second
    assert build(loaded.scenario(loaded.cases[0])).settling_key() == first
