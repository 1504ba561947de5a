"""The human neck law set (data/joints_human.toml) against the data it is built from.

Known answers: the Nightingale 2007 segment curves, read here with numpy on their own and
summed level by level (levels in series carry the same moment, their rotations add); the
shipped law's moment at those rotations must match the data's moments. The Stemper 2004
goals are checked on full runs (slow).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from rearimpact.config.scenario import JOINT_SETS, load_scenario
from rearimpact.exceptions import ScenarioError
from rearimpact.model.joint_laws import AxisLaw, load_joint_laws
from rearimpact.studies import human_neck

DATA = Path(human_neck.__file__).resolve().parents[1] / "data"
CSV = DATA / "sources" / "nightingale2007" / "moment_angle.csv"
# How many spinal levels each tested level stands for in each joint (docs/neck.md).
LEVELS = {"upper_neck": {"OC2A": 1}, "lower_neck": {"C45A": 3, "C67A": 3}}


def data_curve(mode: str, joint: str) -> tuple[np.ndarray, np.ndarray]:
    """Moments [N·m] 0..3.5 and the joint's summed rotation [rad], from the CSV alone."""
    head = [line.split(";") for line in CSV.read_text().splitlines()[:2]]
    values = np.genfromtxt(CSV, delimiter=";", skip_header=3)
    moments = np.linspace(0.0, 3.5, 8)
    rotation = np.zeros_like(moments)
    for curve, count in LEVELS[joint].items():
        i = next(k for k in range(0, len(head[0]), 2) if head[0][k] == mode and head[1][k] == curve)
        rotation += count * np.interp(moments, np.abs(values[:, i]), np.abs(values[:, i + 1]))
    return moments, np.radians(rotation)


def law_moment(law: AxisLaw, theta: np.ndarray, side: str) -> np.ndarray:
    """The law's elastic plus loading-stop moment magnitude [N·m] at |θ| = ``theta``."""
    if side == "FLEX":
        k1, k3, stop, k_stop = law.k1_pos, law.k3_pos, law.upper, law.k_stop_upper
    else:
        k1, k3, stop, k_stop = law.k1_neg, law.k3_neg, -law.lower, law.k_stop_lower
    excess = np.maximum(theta - stop, 0.0)
    return k1 * theta + k3 * theta**3 + k_stop * excess**2


@pytest.mark.parametrize("joint", LEVELS)
@pytest.mark.parametrize("mode", ["FLEX", "EXT"])
def test_human_law_reproduces_the_summed_segment_data(joint: str, mode: str) -> None:
    """Fitted rms 0.01-0.09 N·m, max 0.04-0.21 N·m over 0-3.5 N·m (module fit)."""
    law = load_joint_laws(JOINT_SETS["human"])[joint][1]
    moments, rotation = data_curve(mode, joint)
    error = law_moment(law, rotation, mode) - moments
    assert np.sqrt(np.mean(error**2)) < 0.1 and np.max(np.abs(error)) < 0.25, error


@pytest.mark.parametrize("joint", LEVELS)
@pytest.mark.parametrize("mode", ["FLEX", "EXT"])
def test_human_law_reaches_the_failure_level_past_the_data(joint: str, mode: str) -> None:
    """3.5 N·m is 10-15 % of failure: the law reaches 3.5/0.12 N·m 10° past the data."""
    law = load_joint_laws(JOINT_SETS["human"])[joint][1]
    _, rotation = data_curve(mode, joint)
    at = np.array([rotation[-1] + math.radians(10.0)])
    assert law_moment(law, at, mode)[0] == pytest.approx(3.5 / 0.12, rel=0.02)


def test_human_set_is_the_literature_set_but_for_the_neck_sagittal_axes() -> None:
    human = load_joint_laws(JOINT_SETS["human"])
    literature = load_joint_laws(JOINT_SETS["literature"])
    assert human.keys() == literature.keys()
    for joint, law in literature.items():
        if joint in LEVELS:
            assert human[joint][0] == law[0] and human[joint][2] == law[2]
            assert human[joint][1] != law[1]
        else:
            assert human[joint] == law, joint


def test_shipped_file_is_what_the_derivation_writes() -> None:
    """The shipped neck values are the module's fit of the data with the shipped damping."""
    shipped = load_joint_laws(JOINT_SETS["human"])
    damping = {joint: shipped[joint][1].c for joint in LEVELS}
    for joint, keys in human_neck.neck_tables(damping).items():
        law = shipped[joint][1]
        for key, value in keys.items():
            field = "e_stop_lower" if key == "e_stop" else key
            assert getattr(law, field) == pytest.approx(value, rel=1e-5, abs=1e-9), (joint, key)


def scenario_with_joints(tmp_path: Path, joints: str) -> Path:
    urdf = Path(human_neck.__file__).resolve().parents[2] / "urdf" / "occupant_50m.urdf"
    path = tmp_path / "s.toml"
    path.write_text(
        f'[occupant]\nurdf = "{urdf.as_posix()}"\njoints = "{joints}"\n'
        '[pulse]\nshape = "half_sine"\ndelta_v = 4.0\nduration = 0.1\n'
    )
    return path


def test_scenario_selects_the_human_set_by_name(tmp_path: Path) -> None:
    assert load_scenario(scenario_with_joints(tmp_path, "human")).joints == JOINT_SETS["human"]


def test_an_unknown_joint_set_name_is_refused_naming_the_sets(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError) as error:
        load_scenario(scenario_with_joints(tmp_path, "humane"))
    message = str(error.value)
    assert "\n" not in message and "occupant.joints" in message and "'humane'" in message
    assert "calibrated, human, literature or an existing joints TOML file" in message


@pytest.mark.slow
@pytest.mark.parametrize("speed", ["1.8", "2.6"])
def test_stemper_goals(speed: str) -> None:
    """Issue 23 goals, 1.8 m/s fitted and 2.6 m/s predicted: angle >= 90 % inside and
    ISO >= 0.90, retraction >= 80 % inside and ISO >= 0.80."""
    scores = human_neck.scores(human_neck.run_experiment(JOINT_SETS["human"], speed), speed)
    (a_in, a_iso), (r_in, r_iso) = scores["head_t1_angle"], scores["head_retraction"]
    assert a_in >= 0.9 and a_iso >= 0.9 and r_in >= 0.8 and r_iso >= 0.8, scores


ROOT = Path(human_neck.__file__).resolve().parents[2]


@pytest.mark.parametrize("path", sorted((ROOT / "scenarios").glob("*.toml")), ids=lambda p: p.stem)
def test_which_scenarios_run_the_human_neck(path: Path) -> None:
    """Euro NCAP and the typical modern seat (a human occupant in a rating test) run the
    human neck; Huang's paper scenarios keep the Hybrid III law fitted to reproduce his
    maxima (docs/neck.md)."""
    human = path.stem.startswith(("euroncap", "typical_modern"))
    expected = "human" if human else "calibrated"
    assert load_scenario(path).joints == JOINT_SETS[expected]


@pytest.mark.parametrize("speed", ["1.8", "2.6"])
def test_the_stemper_experiments_run_the_human_neck(speed: str) -> None:
    scenario = human_neck.load_experiment(human_neck.EXPERIMENTS[speed]).scenario
    assert scenario.joints == JOINT_SETS["human"]
