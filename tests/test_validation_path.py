"""One validation path: a record refuses a bad value the same way from Python and from a file.

Each case builds the record with a bad value in Python (``Scenario.replace``,
``dataclasses.replace`` of a record, a constructor) and writes the same value into a
scenario file (a child of ``scenarios/viano_22deg.toml`` overriding one table). Both must
raise ScenarioError with the same message tail from the key on (``key = value; allowed:
...``); the Python message names the record, the file message the file and the dotted key.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from rearimpact.config.integrator_settings import IntegratorSettings
from rearimpact.config.scenario import ContactSpec, load_scenario
from rearimpact.exceptions import ScenarioError
from rearimpact.forces.belt import BeltLaw, BeltSpec
from rearimpact.forces.contact_law import SEAT_PAN, ContactLaw
from rearimpact.forces.element_type import PointSpec
from rearimpact.model.joint_laws import AxisLaw, load_joint_laws
from rearimpact.model.seat import Posture, SeatSpec
from rearimpact.pulses.analytic import make_pulse

ROOT = Path(__file__).resolve().parents[1]
VIANO = ROOT / "scenarios" / "viano_22deg.toml"
SCENARIO = load_scenario(VIANO)


LAP_PATH = SCENARIO.belts[0].path
LAP = (
    '[{ anchor = [-0.10, 0.25, -0.12] }, { link = "pelvis", point = [0.10, 0.14, 0.02] },'
    ' { link = "pelvis", point = [0.10, -0.14, 0.02] }, { anchor = [-0.10, -0.25, -0.12] }]'
)


def seat(**changes):
    return SCENARIO.replace(seat=dataclasses.replace(SCENARIO.seat, **changes))


CASES = {
    # id: (Python build, file snippet, expected tail, where the file names it)
    "output_interval 0": (
        lambda: SCENARIO.replace(output_interval=0.0),
        "[simulation]\noutput_interval = 0.0",
        "simulation.output_interval = 0.0; allowed: a number in [1e-06, 0.01] [s]",
        "",
    ),
    "duration -1": (
        lambda: SCENARIO.replace(duration=-1),
        "[simulation]\nduration = -1",
        "simulation.duration = -1; allowed: a number in (0, 5] [s]",
        "",
    ),
    "interval not dividing": (
        lambda: SCENARIO.replace(output_interval=7e-4),
        "[simulation]\noutput_interval = 7e-4",
        "simulation.output_interval = 0.0007; allowed: a value that "
        "divides simulation.duration = 0.3 into a whole number of "
        "samples",
        "",
    ),
    "settle_time 9": (
        lambda: SCENARIO.replace(settle_time=9.0),
        "[simulation]\nsettle_time = 9.0",
        "simulation.settle_time = 9.0; allowed: a number in [0, 5] [s]",
        "",
    ),
    "name": (
        lambda: SCENARIO.replace(name="../x"),
        'name = "../x"',
        "name = '../x'; allowed: a name of letters",
        "",
    ),
    "back_angle nan": (
        lambda: SeatSpec(back_angle_deg=float("nan")),
        "[seat]\nback_angle_deg = nan",
        "back_angle_deg = nan; allowed: a number in [0, 60] [deg]",
        "seat.",
    ),
    "back_angle via replace": (
        lambda: seat(back_angle_deg=75.0),
        "[seat]\nback_angle_deg = 75.0",
        "back_angle_deg = 75.0; allowed: a number in [0, 60] [deg]",
        "seat.",
    ),
    "headrest yes": (
        lambda: SeatSpec(headrest="yes"),
        '[seat]\nheadrest = "yes"',
        "headrest = 'yes'; allowed: true or false",
        "seat.",
    ),
    "floor_height 0.5": (
        lambda: SeatSpec(floor_height=0.5),
        "[seat]\nfloor_height = 0.5",
        "floor_height = 0.5; allowed: a number in [-1, 0] [m]",
        "seat.",
    ),
    "head_level 1.5": (
        lambda: Posture(head_level=1.5),
        "[posture]\nhead_level = 1.5",
        "head_level = 1.5; allowed: true, false or a number in [0, 1]",
        "posture.",
    ),
    "knee 200 deg": (
        lambda: Posture(rotations={"knee_left": 200.0}),
        "[posture]\nknee_left = 200.0",
        "knee_left = 200.0; allowed: a number in [-180, 180] [deg]",
        "posture.",
    ),
    "shoulder 2 numbers": (
        lambda: Posture(rotations={"shoulder_left": [1.0, 2.0]}),
        "[posture]\nshoulder_left = [1.0, 2.0]",
        "shoulder_left = [1.0, 2.0]; allowed: a number in [-180, 180] "
        "[deg], or a list of 3 numbers",
        "posture.",
    ),
    "contact E 1": (
        lambda: ContactLaw(K0=1.0, K1=0.0, S=0.02, E=1, mu=0.5),
        "[contact.seat_pan]\nE = 1",
        "E = 1; allowed: a number in [0, 1)",
        "contact.seat_pan.",
    ),
    "contact K0 0": (
        lambda: dataclasses.replace(SEAT_PAN, K0=0.0),
        "[contact.seatback]\nK0 = 0.0",
        "K0 = 0.0; allowed: a number in (0, inf) [N/m]",
        "contact.seatback.",
    ),
    "contact links": (
        lambda: ContactSpec(SEAT_PAN, ["pelvis", "a b"]),
        '[contact.seat_pan]\nlinks = ["pelvis", "a b"]',
        "links = ['pelvis', 'a b']; allowed: a non-empty list of link names",
        "contact.seat_pan.",
    ),
    "belt slack 2": (
        lambda: BeltLaw(slack=2.0),
        "[belts.lap]\nslack = 2.0",
        "slack = 2.0; allowed: a number in [0, 1] [m]",
        "belts.lap.",
    ),
    "belt unloading 0": (
        lambda: BeltLaw(unloading=0.0),
        "[belts.lap]\nunloading = 0.0",
        "unloading = 0.0; allowed: a number in (0, 1]",
        "belts.lap.",
    ),
    "belt name": (
        lambda: BeltSpec("a b", BeltLaw(), LAP_PATH),
        '[belts."a b"]\npath = ' + LAP,
        "name = 'a b'; allowed: a belt name of letters",
        "belts.a b.",
    ),
    "belt on no link": (
        lambda: BeltSpec("lap", BeltLaw(), LAP_PATH[::3]),
        "[belts.lap]\npath = [{ anchor = [-0.10, 0.25, -0.12] }, "
        "{ anchor = [-0.10, -0.25, -0.12] }]",
        "path = (PointSpec(",
        "belts.lap.",
    ),
    "belt one point": (
        lambda: BeltSpec("lap", BeltLaw(), LAP_PATH[1:2]),
        '[belts.lap]\npath = [{ link = "pelvis", point = [0.10, 0.14, 0.02] }]',
        "path = (PointSpec(",
        "belts.lap.",
    ),
    "belt point link": (
        lambda: PointSpec((0.0, 0.0, 0.0), "a b"),
        '[belts.lap]\npath = [{ anchor = [0, 0, 0] }, { link = "a b", point = [0, 0, 0] }]',
        "link = 'a b'; allowed: a ",
        "belts.lap.path[1].",
    ),
    "integrator step 0": (
        lambda: IntegratorSettings(step=0.0),
        "[integrator]\nstep = 0.0",
        "step = 0.0; allowed: a number in (0, inf) [s]",
        "integrator.",
    ),
    "scenario step cap": (
        lambda: SCENARIO.replace(integrator=IntegratorSettings(step=0.02)),
        "[integrator]\nstep = 0.02",
        "integrator.step = 0.02; allowed: a number in (0, 0.01] [s]",
        "",
    ),
    "integrator method": (
        lambda: IntegratorSettings(method="euler"),
        '[integrator]\nmethod = "euler"',
        "method = 'euler'; allowed: one of rk4, dopri5",
        "integrator.",
    ),
    "integrator min_step": (
        lambda: IntegratorSettings("dopri5", min_step=1e-3, max_step=1e-3),
        '[integrator]\nmethod = "dopri5"\nmin_step = 1e-3\nmax_step = 1e-3',
        "min_step = 0.001; allowed: a step below max_step = 0.001 [s]",
        "integrator.",
    ),
    "pulse peak 200 g": (
        lambda: make_pulse("half_sine", peak_g=200.0, delta_v=4.2),
        "[pulse]\npeak_g = 200.0",
        "peak_g = 200.0; allowed: a number in (0, 100] [g]",
        "pulse.",
    ),
    "pulse peak text": (
        lambda: make_pulse("half_sine", peak_g="10", delta_v=4.2),
        '[pulse]\npeak_g = "10"',
        "peak_g = '10'; allowed: a number in (0, 100] [g]",
        "pulse.",
    ),
}


@pytest.mark.parametrize("case", CASES)
def test_python_and_file_refuse_the_same_value_with_the_same_message(tmp_path, case):
    build, snippet, tail, prefix = CASES[case]
    with pytest.raises(ScenarioError) as from_python:
        build()
    path = tmp_path / "child.toml"
    path.write_text(f'base = "{VIANO.as_posix()}"\n{snippet}\n')
    with pytest.raises(ScenarioError) as from_file:
        load_scenario(path)
    python, file = str(from_python.value), str(from_file.value)
    assert file.startswith(f"{path}: {prefix}{tail}"), file
    assert tail in python, python
    assert python.split(": ", 1)[1] == file.removeprefix(f"{path}: {prefix}"), (python, file)


def test_records_store_numbers_as_floats():
    """A whole number from Python or a file becomes a float, as the kernels expect."""
    assert isinstance(SeatSpec(back_angle_deg=22).back_angle_deg, float)
    assert isinstance(SCENARIO.replace(duration=1).duration, float)
    assert Posture(head_level=True).head_level == 1.0


AXIS = {
    "k1_neg": 1.0,
    "k1_pos": 1.0,
    "k3_neg": 0.0,
    "k3_pos": 0.0,
    "c": 0.1,
    "lower": -0.5,
    "upper": 0.5,
    "k_stop_lower": 10.0,
    "k_stop_upper": 10.0,
    "e_stop_lower": 0.2,
    "e_stop_upper": 0.2,
}


@pytest.mark.parametrize(
    ("key", "value", "tail"),
    [
        ("k1_neg", -1.0, "k1_neg = -1.0; allowed: a number in [0, inf) [N·m/rad]"),
        ("upper", -0.1, "upper = -0.1; allowed: a number in (0, inf) [rad]"),
        ("e_stop_upper", 1.0, "e_stop_upper = 1.0; allowed: a number in [0, 1)"),
    ],
)
def test_axis_law_refuses_the_same_value_from_python_and_a_joints_file(tmp_path, key, value, tail):
    with pytest.raises(ScenarioError) as from_python:
        AxisLaw(**{**AXIS, key: value})
    path = tmp_path / "joints.toml"
    path.write_text(
        "[knee_left]\n" + "".join(f"{k} = {value if k == key else v}\n" for k, v in AXIS.items())
    )
    with pytest.raises(ScenarioError) as from_file:
        load_joint_laws(path)
    assert str(from_python.value) == f"axis law: {tail}"
    assert str(from_file.value) == f"{path}: knee_left.{tail}"
