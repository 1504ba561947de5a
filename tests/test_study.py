"""Study files: the designs generate the expected cases; bad keys are named in one message.

No simulation runs here: each study's base is scenarios/headrest_22deg.toml (absolute path,
so the study can live in tmp_path) and only its validation is exercised.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from helpers.messages import one_line

from rearimpact.config.scenario import load_scenario, read_scenario_data, scenario_from_data
from rearimpact.config.study import Metric, load_study
from rearimpact.exceptions import ScenarioError

ROOT = Path(__file__).resolve().parents[1]
BASE = ROOT / "scenarios" / "headrest_22deg.toml"
EXAMPLE = ROOT / "scenarios" / "studies" / "seatback_backset.toml"
HEAD = f'name = "s"\nbase = "{BASE.as_posix()}"\n'
METRICS = '\n[[metrics]]\nchannel = "head_chest_rotation_deg"\n'


def study(tmp_path: Path, body: str, metrics: str = METRICS):
    path = tmp_path / "study.toml"
    path.write_text(HEAD + body + metrics)
    return load_study(path)


def fails(tmp_path: Path, body: str, *parts: str) -> str:
    with pytest.raises(ScenarioError) as info:
        study(tmp_path, body)
    return one_line(str(info.value), *parts)


def test_scenario_from_data_is_load_scenario():
    assert scenario_from_data(read_scenario_data(BASE), BASE) == load_scenario(BASE)


def test_grid_is_full_factorial_first_key_slowest(tmp_path):
    s = study(
        tmp_path,
        '[design]\ntype = "grid"\n[design.parameters]\n'
        '"seat.back_angle_deg" = [9.0, 22.0, 35.0]\n'
        '"seat.backset" = [0.0, 0.1]\n"belts.lap.slack" = [0.0, 0.05]\n',
    )
    assert len(s.cases) == 3 * 2 * 2
    assert s.parameters == ("seat.back_angle_deg", "seat.backset", "belts.lap.slack")
    assert [c.index for c in s.cases] == list(range(12))
    assert s.cases[0].values == {
        "seat.back_angle_deg": 9.0,
        "seat.backset": 0.0,
        "belts.lap.slack": 0.0,
    }
    assert s.cases[1].values["belts.lap.slack"] == 0.05
    assert s.cases[4].values == {
        "seat.back_angle_deg": 22.0,
        "seat.backset": 0.0,
        "belts.lap.slack": 0.0,
    }
    assert len({tuple(c.values.values()) for c in s.cases}) == 12
    sc = s.scenario(s.cases[11])
    assert (sc.seat.back_angle_deg, sc.seat.backset, sc.belts[0].law.slack) == (35.0, 0.1, 0.05)
    assert sc.name == "s_case_0011"


def test_dotted_toml_keys_equal_quoted_keys(tmp_path):
    quoted = study(
        tmp_path, '[design]\ntype = "grid"\n[design.parameters]\n"seat.backset" = [0.0, 0.1]\n'
    )
    dotted = study(
        tmp_path, '[design]\ntype = "grid"\n[design.parameters]\nseat.backset = [0.0, 0.1]\n'
    )
    assert quoted.cases == dotted.cases


def test_fixed_keys_apply_to_every_case(tmp_path):
    s = study(
        tmp_path,
        '[fixed]\n"simulation.duration" = 0.02\n"pulse.delta_v" = 6.4\n'
        '[design]\ntype = "list"\n[[design.cases]]\n"seat.backset" = 0.01\n'
        '[[design.cases]]\n"seat.backset" = 0.02\n',
    )
    for case, backset in zip(s.cases, (0.01, 0.02), strict=True):
        sc = s.scenario(case)
        assert (sc.duration, sc.seat.backset) == (0.02, backset)
        # 1e-12 m/s: the pulse's delta-V is the integral of a half-sine made from delta_v
        assert sc.pulse.delta_v == pytest.approx(6.4, abs=1e-12)


def test_list_gives_the_cases_in_order(tmp_path):
    s = study(
        tmp_path,
        '[design]\ntype = "list"\n'
        '[[design.cases]]\n"seat.back_angle_deg" = 9.0\n"seat.headrest" = false\n'
        '[[design.cases]]\n"seat.back_angle_deg" = 35.0\n"seat.headrest" = true\n'
        '[[design.cases]]\n"seat.headrest" = true\n"seat.back_angle_deg" = 22.0\n',
    )
    assert [c.values for c in s.cases] == [
        {"seat.back_angle_deg": 9.0, "seat.headrest": False},
        {"seat.back_angle_deg": 35.0, "seat.headrest": True},
        {"seat.back_angle_deg": 22.0, "seat.headrest": True},
    ]
    assert list(s.cases[2].values) == ["seat.back_angle_deg", "seat.headrest"]
    assert s.scenario(s.cases[0]).seat.headrest is False


def test_list_cases_must_set_the_same_keys(tmp_path):
    fails(
        tmp_path,
        '[design]\ntype = "list"\n[[design.cases]]\n"seat.backset" = 0.0\n'
        '[[design.cases]]\n"seat.back_angle_deg" = 9.0\n',
        "design.cases[1]",
        "the same keys as cases[0]: seat.backset",
    )


def test_lhs_is_seeded_bounded_and_stratified(tmp_path):
    body = (
        '[design]\ntype = "lhs"\nsamples = 8\nseed = {seed}\n[design.parameters]\n'
        '"seat.back_angle_deg" = [9.0, 35.0]\n"seat.backset" = [0.0, 0.1]\n'
    )
    a = study(tmp_path, body.format(seed=3))
    b = study(tmp_path, body.format(seed=3))
    c = study(tmp_path, body.format(seed=4))
    assert len(a.cases) == 8
    x = np.array([list(case.values.values()) for case in a.cases])
    lo, hi = np.array([9.0, 0.0]), np.array([35.0, 0.1])
    assert np.all((x >= lo) & (x <= hi))
    strata = np.floor((x - lo) / (hi - lo) * 8).astype(int)
    for column in strata.T:
        assert sorted(column) == list(range(8)), "a Latin hypercube hits each stratum once"
    assert a.cases == b.cases
    assert a.cases != c.cases


def test_unknown_keys_named_in_one_message_with_valid_keys(tmp_path):
    message = fails(
        tmp_path,
        '[fixed]\n"pulse.colour" = 1\n[design]\ntype = "grid"\n[design.parameters]\n'
        '"seat.backrest" = [1.0]\n"seat.backset" = [0.0]\n"belts.rear.slack" = [0.0]\n'
        '"contact.headrest.K0" = [1e4]\n',
        "scenario key = 'pulse.colour'; allowed: a key of [pulse]: shape, peak_g, duration, "
        "delta_v",
        "scenario key = 'seat.backrest'; allowed: a key of [seat]: back_angle_deg,",
        "scenario key = 'belts.rear.slack'; allowed: a key of [belts]: lap",
        str(BASE),
    )
    assert "'seat.backset'" not in message and "contact.headrest.K0" not in message
    assert re.search(r"\[seat\]: [^;]*\bbackset\b", message)


def test_key_below_a_value_is_unknown(tmp_path):
    fails(
        tmp_path,
        '[design]\ntype = "grid"\n[design.parameters]\n"seat.backset.x" = [0.0]\n',
        "scenario key = 'seat.backset.x'; allowed: a key of [seat]:",
    )


@pytest.mark.parametrize(
    "body, parts",
    [
        ('[design]\ntype = "sobol"\n', ("design.type = 'sobol'", "grid, list, lhs")),
        (
            '[design]\ntype = "grid"\n[design.parameters]\n"seat.backset" = []\n',
            ("design.parameters.seat.backset = []", "non-empty list of distinct"),
        ),
        (
            '[design]\ntype = "grid"\n[design.parameters]\n"seat.backset" = [0.0, 0.0]\n',
            ("non-empty list of distinct",),
        ),
        (
            '[design]\ntype = "lhs"\nsamples = 0\nseed = 1\n[design.parameters]\n'
            '"seat.backset" = [0.0, 0.1]\n',
            ("design.samples = 0", "an integer >= 1"),
        ),
        (
            '[design]\ntype = "lhs"\nsamples = 4\n'
            '[design.parameters]\n"seat.backset" = [0.0, 0.1]\n',
            ("missing key 'design.seed'",),
        ),
        (
            '[design]\ntype = "lhs"\nsamples = 4\nseed = 1\n[design.parameters]\n'
            '"seat.backset" = [0.1, 0.0]\n',
            ("design.parameters.seat.backset", "low < high"),
        ),
        (
            '[fixed]\n"seat.backset" = 0.0\n[design]\ntype = "grid"\n[design.parameters]\n'
            '"seat.backset" = [0.0]\n',
            ("fixed.seat.backset", "a key the design does not vary"),
        ),
        (
            '[design]\ntype = "grid"\ncolour = 1\n[design.parameters]\n"seat.backset" = [0.0]\n',
            ("unknown key 'design.colour'",),
        ),
    ],
)
def test_bad_design_is_named(tmp_path, body, parts):
    fails(tmp_path, body, *parts)


def test_bad_metrics_are_named(tmp_path):
    design = '[design]\ntype = "grid"\n[design.parameters]\n"seat.backset" = [0.0]\n'
    with pytest.raises(ScenarioError, match=r"metrics\[0\]\.stat = 'peak'; allowed: one of max"):
        study(tmp_path, design, '[[metrics]]\nchannel = "x"\nstat = "peak"\n')
    with pytest.raises(ScenarioError, match="exactly one of channel or criterion"):
        study(tmp_path, design, '[[metrics]]\nchannel = "x"\ncriterion = "NIC"\n')
    with pytest.raises(ScenarioError, match="column 'x_max' twice"):
        study(tmp_path, design, '[[metrics]]\nchannel = "x"\n[[metrics]]\nchannel = "x"\n')


def test_metric_statistics():
    t = np.linspace(0.0, 0.4, 5)
    x = np.array([0.0, 2.0, -3.0, 1.0, 0.5])
    assert Metric("x").evaluate(t, x) == (2.0, 0.1)
    assert Metric("x", "min").evaluate(t, x) == (-3.0, 0.2)
    assert Metric("x", "absmax").evaluate(t, x) == (-3.0, 0.2)
    assert Metric(criterion="head-to-torso rotation").name == "head_to_torso_rotation"


def test_example_study():
    s = load_study(EXAMPLE)
    assert s.design == "grid" and len(s.cases) == 25
    angles = [c.values["seat.back_angle_deg"] for c in s.cases]
    backsets = [c.values["seat.backset"] for c in s.cases]
    assert (min(angles), max(angles), min(backsets), max(backsets)) == (9.0, 35.0, 0.0, 0.1)
    assert s.metrics[0].channel == "head_chest_rotation_deg"
    for case in (s.cases[0], s.cases[-1]):
        # 1e-12 m/s: the pulse's delta-V is the integral of a half-sine made from delta_v
        assert s.scenario(case).pulse.delta_v == pytest.approx(4.2, abs=1e-12)
