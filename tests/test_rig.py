"""The test rig (rearimpact/model/rig.py): a body held on the sled, the rest free.

Known answers:

- a pendulum hung from a held base under a constant sled acceleration ``a`` and gravity
  swings in the uniform field ``g - a x̂`` about its equilibrium ``atan(a/g)`` rearward: it
  turns at exactly twice that angle, after half the exact (elliptic-integral) period of a
  compound pendulum of that amplitude;
- the held body of a real occupant moves with the sled: the T1 acceleration (a point of the
  held chest) equals the pulse at every sample;
- the held body sits at the orientation the rig asks for and the head is levelled by the
  neck.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from helpers.models import ConstantPulse, joint, link, write_urdf
from scipy.special import ellipk

from rearimpact.config.integrator_settings import IntegratorSettings
from rearimpact.config.scenario import load_scenario
from rearimpact.constants import G
from rearimpact.engine.dynamics import OccupantDynamics
from rearimpact.engine.integrators import integrate
from rearimpact.engine.simulation import build, simulate
from rearimpact.exceptions import ScenarioError
from rearimpact.model.occupant import load_occupant
from rearimpact.model.rig import RigSpec, held_on_sled, rig_configuration, welded_joints
from rearimpact.model.seat import Posture

ROOT = Path(__file__).resolve().parents[1]
STEMPER = ROOT / "rearimpact" / "data" / "validation" / "stemper2004_1.8" / "scenario.toml"

MASS, LENGTH, I_CM = 4.0, 0.25, 0.002  # [kg], [m] hinge to mass centre, [kg m^2] about it


def _pendulum(tmp_path: Path) -> Path:
    """A base (the root) with a bob hanging below a hinge about y at the base origin."""
    body = (
        link("base", mass=10.0)
        + joint("hinge", "base", "bob", xyz="0 0 0")
        + link("bob", mass=MASS, com=f"0 0 {-LENGTH}", ixx=I_CM, iyy=I_CM, izz=I_CM)
    )
    return write_urdf(tmp_path, body, "pendulum")


def test_pendulum_on_the_rig_swings_as_the_closed_form(tmp_path):
    """Turning angle 2·atan(a/g) and the time to reach it, T/2 = 2·sqrt(I_O/(m d g'))·K(k).

    RK4 at 0.05 ms on a 0.9 s period: the error of the angle is far below 1e-6 rad, so
    the turning angle is held to 1e-4 rad (the sampled maximum lies within 0.1 ms of the
    true turn, where the angle is flat to second order) and its time to one sample.
    """
    occupant = load_occupant(_pendulum(tmp_path))
    q = pin.neutral(occupant.model)
    held, q0 = held_on_sled(occupant, q, "base")
    assert held.model.nq == 1 and list(held.model.names) == ["universe", "hinge"]
    a = 0.3 * G
    pulse = ConstantPulse(value=a, length=2.0)
    dynamics = OccupantDynamics(held.model, [], pulse)
    times = np.arange(0.0, 0.8, 1e-4)
    traj = integrate(dynamics, IntegratorSettings(method="rk4", step=5e-5), q0, np.zeros(1), times)
    angle = traj.q[:, 0]
    theta_e = np.arctan(a / G)
    # the pseudo-force -m·a·x̂ pushes the bob rearward; R_y(t)·(0, 0, -1) = (-sin t, 0, -cos t),
    # so a bob below the hinge goes rearward for a positive angle
    turn = int(np.argmax(angle))
    assert angle[turn] == pytest.approx(2 * theta_e, abs=1e-4)
    g_eff = np.hypot(G, a)
    inertia = I_CM + MASS * LENGTH**2
    half_period = 2 * np.sqrt(inertia / (MASS * LENGTH * g_eff)) * ellipk(np.sin(theta_e / 2) ** 2)
    assert times[turn] == pytest.approx(half_period, abs=1.5e-4)


def test_welded_joints_are_all_but_those_the_held_body_carries():
    occupant = load_occupant(ROOT / "urdf" / "occupant_50m.urdf")
    names = [occupant.model.names[j] for j in welded_joints(occupant, "chest")]
    assert set(names) == {
        "root",
        "lumbar",
        "thoracic",
        "hip_left",
        "knee_left",
        "ankle_left",
        "hip_right",
        "knee_right",
        "ankle_right",
    }
    assert [occupant.model.names[j] for j in welded_joints(occupant, "pelvis")] == ["root"]


def test_held_chest_at_its_pitch_with_the_head_level():
    """pitch 25° forward: chest frame R_y(25°); head_level = 1 puts the head frame level."""
    occupant = load_occupant(ROOT / "urdf" / "occupant_50m.urdf")
    q = rig_configuration(occupant, RigSpec("chest", 25.0), Posture())
    held, q_held = held_on_sled(occupant, q, "chest")
    c, s = np.cos(np.radians(25)), np.sin(np.radians(25))
    assert held.link_joint["chest"] == 0
    np.testing.assert_allclose(
        held.link_placement["chest"][:3, :3], [[c, 0, s], [0, 1, 0], [-s, 0, c]], atol=1e-12
    )
    np.testing.assert_allclose(held.link_placement["chest"][:3, 3], 0.0, atol=1e-12)
    data = held.model.createData()
    pin.forwardKinematics(held.model, data, q_held)
    head = data.oMi[held.link_joint["head"]]
    np.testing.assert_allclose(head.rotation, np.eye(3), atol=1e-12)
    # T1 (lower_neck centre, (0.02, 0, 0.21427) in the chest frame) is where the chest puts it
    t1 = data.oMi[held.model.getJointId("lower_neck")].translation
    np.testing.assert_allclose(t1, [c * 0.02 + s * 0.21427, 0, -s * 0.02 + c * 0.21427], atol=1e-9)


def test_stemper_rig_t1_moves_with_the_pulse(tmp_path):
    """The held chest's T1 acceleration is the pulse, sample by sample (to 1e-9 m/s²)."""
    scenario = load_scenario(_stemper_copy(tmp_path)).replace(duration=0.05, settle_time=0.05)
    sim = build(scenario)
    assert sim.planes == {}
    assert "lumbar" not in sim.occupant.model.names
    result = simulate(sim)
    t1 = result.channels["t1_ax_vehicle_m_s2"]
    np.testing.assert_allclose(t1, scenario.pulse.acceleration_array(result.time), atol=1e-9)
    assert scenario.pulse.peak == pytest.approx(2.78 * G, rel=0.01)
    assert scenario.pulse.delta_v == pytest.approx(1.86, abs=0.01)


def _stemper_copy(tmp_path: Path, rig: str | None = None, extra: str = "") -> Path:
    """Copy the Stemper 1.8 m/s scenario and pulse into ``tmp_path``, its [rig] replaced."""
    text = STEMPER.read_text().replace(
        "[occupant]", f'[occupant]\nurdf = "{ROOT / "urdf" / "occupant_50m.urdf"}"\n#', 1
    )
    if rig is not None:
        head, tail = text.split("[rig]")
        text = f"{head}[rig]\n{rig}\n\n[simulation]{tail.split('[simulation]')[1]}"
    (tmp_path / "t1_pulse_1.8.csv").write_bytes((STEMPER.parent / "t1_pulse_1.8.csv").read_bytes())
    path = tmp_path / "scenario.toml"
    path.write_text(text + extra)
    return path


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ('held = "spleen"', "rig.held = 'spleen': the occupant"),
        ('held = "chest"\npitch_deg = 120', "rig.pitch_deg = 120"),
        ('held = "chest"\nyaw = 1', "unknown key 'rig.yaw'"),
        ("pitch_deg = 1", "missing key 'rig.held'"),
        (
            'held = "head"',
            "rig.held = 'head': it carries no joint, so holding it welds the whole occupant",
        ),
    ],
)
def test_bad_rig_tables_are_refused_in_one_line(tmp_path, text, message):
    path = _stemper_copy(tmp_path, text)
    with pytest.raises(ScenarioError, match=message) as info:
        build(load_scenario(path))
    assert "\n" not in str(info.value)


def test_pitch_defaults_to_zero_without_a_seat(tmp_path):
    """The documented default (scenarios/README.md, docs/validation.md, RigSpec)."""
    assert load_scenario(_stemper_copy(tmp_path, 'held = "chest"')).rig.pitch_deg == 0.0


def test_a_seat_sets_the_orientation_so_pitch_is_refused(tmp_path):
    path = _stemper_copy(tmp_path, extra="\n[seat]\nback_angle_deg = 20.0\n")
    with pytest.raises(ScenarioError, match="rig.pitch_deg = 0.0; allowed: no pitch with a"):
        load_scenario(path)


def test_a_seated_rig_welds_the_chest_where_it_sits(tmp_path):
    """With a [seat] the occupant is seated as usual, then the chest is welded there."""
    path = _stemper_copy(tmp_path, 'held = "chest"', extra="\n[seat]\nback_angle_deg = 20.0\n")
    sim = build(load_scenario(path))
    assert set(sim.planes) == {"seat_pan", "seatback", "headrest", "floor"}
    rotation = sim.occupant.link_placement["chest"][:3, :3]
    assert np.degrees(np.arctan2(rotation[0, 2], rotation[2, 2])) == pytest.approx(-20.0)


@pytest.mark.parametrize(
    ("pulse", "message"),
    [
        ('columns = ["time_ms"]\nunits = ["ms", "mm/ms^2"]', "pulse.columns"),
        (
            'columns = ["time_ms", "T1_xacc_mm_per_ms2(=1000 m/s2)"]\nunits = ["ms", "ft/s^2"]',
            "pulse.units",
        ),
        (
            'columns = ["time_s", "T1_xacc_mm_per_ms2(=1000 m/s2)"]\nunits = ["s", "mm/ms^2"]',
            "needs time_s",
        ),
    ],
)
def test_bad_pulse_columns_or_units_are_refused(tmp_path, pulse, message):
    path = _stemper_copy(tmp_path)
    text = path.read_text()
    start = text.index("columns =")
    path.write_text(text[:start] + pulse + "\n")
    with pytest.raises(ScenarioError, match=message.replace("^", r"\^")) as info:
        load_scenario(path)
    assert "\n" not in str(info.value)
