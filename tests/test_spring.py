"""The point-to-point spring-damper ``[springs.NAME]`` against its own equation.

Hand-computed geometry: the ``from`` end on joint 4 at (0.3, 0.4, 0) m, the ``to`` end an
anchor at the origin, so ``L = 0.5`` m and ``u = (-0.6, -0.8, 0)``; tolerances of 1e-12
relative are round-off on a few operations, 1e-6 those of central differences.
"""

from __future__ import annotations

import functools
import json

import numpy as np
import pytest
from helpers.cli import SHORT, write
from helpers.kinematics import kin_for as kinematics
from helpers.models import ConstantPulse, joint, link, write_urdf

import rearimpact
from rearimpact.cli import main
from rearimpact.config.integrator_settings import IntegratorSettings
from rearimpact.engine.drawing import Drawing, drawing_of
from rearimpact.engine.dynamics import OccupantDynamics
from rearimpact.engine.integrators import integrate
from rearimpact.engine.recording import record
from rearimpact.exceptions import ScenarioError
from rearimpact.forces.element_type import BodyPoint
from rearimpact.forces.registry import ELEMENT_TYPES, register
from rearimpact.forces.spring import Spring, SpringLaw, SpringType
from rearimpact.model.occupant import load_occupant
from rearimpact.model.seat import SeatSpec

RTOL = 1e-12
kin_for = functools.partial(kinematics, joint_ids=(4,))
"""Kinematics of slot joint 4 (the body these elements hang on) unless told otherwise."""
ENDS = (BodyPoint((0.0, 0.0, 0.0), body=4), BodyPoint((0.0, 0.0, 0.0)))
TINY = SHORT.replace("\nduration = 0.02\n", "\nduration = 0.005\n").replace(
    "settle_time = 0.05", "settle_time = 0.0"
)
TETHER = """
[springs.tether]
from = { link = "head", point = [-0.10, 0.0, 0.05] }
to = { anchor = [-0.45, 0.0, 0.80] }
stiffness = 2.0e4
damping = 30.0
tension_only = true
"""


def spring(**law) -> Spring:
    element = Spring(
        "s", SpringLaw(**{"stiffness": 1000.0, **law}), ENDS, law.get("rest_length", 0.4)
    )
    element.bind({4: 0})
    return element


def at(element, position=(0.3, 0.4, 0.0), velocity=(1.0, 0.0, 0.0)):
    kin = kin_for([position], linear=[velocity])
    return element.evaluate(kin, np.zeros(0)), element.channels(kin, np.zeros(0))


def test_force_vector_at_a_hand_computed_geometry():
    # T = k (L - L0) + P + c L' = 1000·0.1 + 5 + 10·0.6 = 111 N; L' = u·(0 - v) = 0.6 m/s
    out, channels = at(spring(damping=10.0, preload=5.0))
    assert channels["s_force_N"] == pytest.approx(111.0, rel=RTOL)
    assert channels["s_length_m"] == pytest.approx(0.5, rel=RTOL)
    assert out.slots.tolist() == [0]
    np.testing.assert_allclose(out.forces, [[-66.6, -88.8, 0.0]], rtol=RTOL)
    np.testing.assert_allclose(out.points, [[0.3, 0.4, 0.0]], rtol=RTOL)


def test_a_tether_is_off_when_slack_and_never_pushes():
    # L0 = 0.6 m > L: the elastic force 1000·(-0.1) + 5 = -95 N; a plain spring pushes
    _, plain = at(spring(rest_length=0.6, damping=10.0, preload=5.0))
    assert plain["s_force_N"] == pytest.approx(-89.0, rel=RTOL)
    slack, channels = at(spring(rest_length=0.6, damping=10.0, preload=5.0, tension_only=True))
    assert channels["s_force_N"] == 0.0 and np.all(slack.forces == 0.0)
    # taut by 1 mm (elastic +1 N) but shortening at 1 m/s: the damper would push (-29 N)
    _, shortening = at(
        spring(rest_length=0.499, damping=30.0, tension_only=True), velocity=(-0.6, -0.8, 0.0)
    )
    assert shortening["s_force_N"] == 0.0


@pytest.mark.parametrize(
    "law",
    [
        {"damping": 25.0, "preload": 40.0},
        {"damping": 25.0, "preload": -40.0, "rest_length": 0.45},
        {"damping": 25.0, "preload": 40.0, "tension_only": True},
    ],
)
def test_power_is_minus_the_stored_energy_rate_minus_the_damper(law):
    """Two bodies moving apart: power on them = -dV/dt - c·L'² (dV/dt by central difference)."""
    element = Spring(
        "s",
        SpringLaw(stiffness=3000.0, **law),
        (BodyPoint((0.1, 0.0, 0.0), body=4), BodyPoint((0.0, 0.2, 0.0), body=7)),
        law.get("rest_length", 0.4),
    )
    element.bind({4: 0, 7: 1})
    pos = np.array([[0.2, 0.1, 0.0], [0.1, 0.5, 0.3]])
    vel = np.array([[0.3, -0.2, 0.1], [-0.4, 0.5, 0.9]])
    kin = kin_for(pos, vel, joint_ids=(4, 7))
    out = element.evaluate(kin, np.zeros(0))
    power = out.power(np.zeros(0))
    assert abs(power) > 1.0
    h = 1e-6
    energy = [
        element.stored_energy(kin_for(pos + s * h * vel, joint_ids=(4, 7)), np.zeros(0))
        for s in (1, -1)
    ]
    length = [
        element.channels(kin_for(pos + s * h * vel, joint_ids=(4, 7)), np.zeros(0))["s_length_m"]
        for s in (1, -1)
    ]
    rate = (length[0] - length[1]) / (2 * h)
    v_rate = (energy[0] - energy[1]) / (2 * h)
    assert power == pytest.approx(-v_rate - law["damping"] * rate**2, rel=1e-6)
    tension = element.channels(kin, np.zeros(0))["s_force_N"]
    assert power == pytest.approx(-tension * rate, rel=1e-6)


def test_stored_energy_is_half_k_stretch_squared():
    element = spring()
    kin = kin_for([(0.3, 0.4, 0.0)])
    assert element.stored_energy(kin, np.zeros(0)) == pytest.approx(0.5 * 1000 * 0.01, rel=RTOL)
    tether = spring(tension_only=True, rest_length=0.6)
    assert tether.stored_energy(kin, np.zeros(0)) == 0.0


def test_no_force_at_zero_length():
    out, channels = at(spring(damping=10.0), position=(0.0, 0.0, 0.0))
    assert channels == {"s_force_N": 0.0, "s_length_m": 0.0}
    assert np.all(out.forces == 0.0)


@pytest.mark.parametrize(
    "law, key",
    [
        ({"stiffness": -1.0}, "stiffness"),
        ({"stiffness": 1.0, "damping": -1.0}, "damping"),
        ({"stiffness": 1.0, "rest_length": -0.1}, "rest_length"),
        ({"stiffness": 1.0, "preload": float("nan")}, "preload"),
        ({"stiffness": 1.0, "tension_only": 1}, "tension_only"),
    ],
)
def test_law_rejects_bad_values(law, key):
    with pytest.raises(ScenarioError, match=f"^spring: {key} = "):
        SpringLaw(**law)


def test_energy_balance_of_a_damped_double_pendulum(tmp_path):
    """No pulse, gravity and a damped spring from the lower link's tip to an anchor."""
    body = (
        link("base")
        + link("upper", com="0 0 -0.5", ixx=1e-3, iyy=1e-3, izz=1e-3)
        + link("lower", com="0 0 -0.5", ixx=1e-3, iyy=1e-3, izz=1e-3)
        + joint("j1", "base", "upper")
        + joint("j2", "upper", "lower", xyz="0 0 -1")
    )
    occ = load_occupant(write_urdf(tmp_path, body), floating=False)
    c = 20.0
    element = Spring(
        "s",
        SpringLaw(stiffness=400.0, damping=c, preload=10.0),
        (BodyPoint((0.0, 0.0, -1.0), body=occ.link_joint["lower"]), BodyPoint((0.8, 0.0, -1.5))),
        0.5,
    )
    dyn = OccupantDynamics(occ.model, [element], ConstantPulse())
    q = np.array([0.6, -0.4])
    times = np.linspace(0.0, 0.3, 301)
    traj = integrate(dyn, IntegratorSettings("rk4", 2e-4), q, np.zeros(2), times)
    result = record(dyn, traj, {1: "upper", 2: "lower"}, {}, SeatSpec())
    dissipated = result.channels["s_dissipated_J"]
    length = result.channels["s_length_m"]
    # the damper's c·∫L'² by the trapezoid rule on 1 ms samples (L' by central differences)
    rate = np.gradient(length, times)
    damper = c * np.concatenate(
        [[0.0], np.cumsum(0.5 * (rate[1:] ** 2 + rate[:-1] ** 2) * np.diff(times))]
    )
    assert dissipated[-1] > 0.5, "the damper works hard in this run"
    # the sampled quadrature differs from the integrated one by ~1 % here
    assert dissipated[-1] == pytest.approx(damper[-1], rel=0.03)
    moved = np.ptp(result.energy["kinetic"])
    # RK4 at 0.2 ms: the work quadrature and the motion agree to ~1e-6 of what moved
    assert np.max(np.abs(result.energy["residual"])) < 1e-5 * moved


def scenario_with(tmp_path, text=TETHER):
    return write(tmp_path, TINY + text)


def test_a_scenario_names_a_tether(tmp_path):
    scenario = rearimpact.load_scenario(scenario_with(tmp_path))
    (spec,) = scenario.springs
    assert spec.law == SpringLaw(stiffness=2.0e4, damping=30.0, tension_only=True)
    sim = rearimpact.build(scenario)
    tether = next(e for e in sim.elements if e.name == "tether")
    result = rearimpact.simulate(sim)
    # the default rest length is the distance in the posed configuration, where t = 0
    # starts with no settling: the same two rigid_points evaluations, round-off only
    assert result.channel("tether_length_m")[0] == pytest.approx(tether.rest_length, rel=1e-12)
    assert result.channel("tether_force_N")[0] == 0.0
    assert "tether_dissipated_J" in result.channels
    assert scenario.replace(springs=()).springs == ()


@pytest.mark.parametrize(
    "edit, message",
    [
        (
            ("stiffness = 2.0e4", "stiffness = -2.0e4"),
            "springs.tether.stiffness = -20000.0; allowed: a number in [0, inf) [N/m]",
        ),
        (("to = { anchor", "to = { anchr"), "missing key 'springs.tether.to.link'"),
        (
            (
                'from = { link = "head", point = [-0.10, 0.0, 0.05] }',
                "from = { anchor = [0, 0, 1] }",
            ),
            "from and to are both anchors; allowed: at least one end on a link",
        ),
        (("[springs.tether]", "[springs.lap]"), "springs.lap: allowed: an element name"),
        (("stiffness = 2.0e4", "stiffness = 2.0e4\nstrength = 1"), "unknown key 'springs.tether"),
        (("damping = 30.0", "damping = true"), "springs.tether.damping = True; allowed: a number"),
        (
            ("tension_only = true", "tension_only = 1"),
            "springs.tether.tension_only = 1; allowed: true",
        ),
    ],
)
def test_bad_spring_tables_are_one_line_naming_file_and_key(tmp_path, capsys, edit, message):
    path = scenario_with(tmp_path, TETHER.replace(*edit))
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(path) in err[0] and message in err[0], err
    assert not (tmp_path / "out").exists()


def test_an_unknown_link_names_the_scenario_key_and_the_links_allowed(tmp_path):
    path = scenario_with(tmp_path, TETHER.replace('link = "head"', 'link = "hat"'))
    with pytest.raises(ScenarioError) as info:
        rearimpact.build(rearimpact.load_scenario(path))
    message = str(info.value)
    assert message.startswith(
        f"{path}: [springs.tether] from.link = 'hat'; allowed: a link of the occupant (chest, "
    ), message
    assert "head, " in message and message.endswith("or a link role")


def test_the_drawing_carries_the_spring_and_playback_draws_it(tmp_path):
    pytest.importorskip("meshcat")
    from helpers.playback import frames

    from rearimpact.io import playback

    sim = rearimpact.build(rearimpact.load_scenario(scenario_with(tmp_path)))
    result = rearimpact.simulate(sim)
    tether = next(e for e in sim.elements if e.name == "tether")
    drawing = drawing_of(sim.occupant, sim.planes, sim.elements)
    entry = {
        "kind": "path",
        "group": "springs",
        "name": "tether",
        "points": [p.to_json() for p in tether.ends],
        "force_channel": "tether_force_N",
    }
    assert entry in drawing.elements
    stored = json.loads(json.dumps(drawing.to_json()))
    assert (
        Drawing.of_result(type("R", (), {"metadata": {"drawing": stored}})).elements
        == drawing.elements
    )
    scene = playback.build_scene(result, drawing)
    paths = {c.lower()["path"] for c in scene.commands if "path" in c.lower()}
    assert "/meshcat/springs/tether/0" in paths and "/meshcat/belts/lap/0" in paths
    # the drawn segment spans the simulated length (frame k is sample k, 1 ms apart);
    # playback stores float32 tracks: 1e-6 m
    length = frames(scene, "springs/tether/0", "scale")[:, 1]
    np.testing.assert_allclose(length, result.channel("tether_length_m"), atol=1e-6)


def test_a_version_1_drawing_still_reads():
    old = {
        "version": 1,
        "bodies": 0,
        "visuals": [],
        "spheres": [],
        "planes": {},
        "belts": [
            {
                "name": "lap",
                "path": [{"position": [0, 0, 0], "body": None}, {"position": [0, 0, 1], "body": 1}],
            }
        ],
        "contacts": [{"name": "seatback", "spheres": ["back_upper"]}],
    }
    drawing = Drawing.of_result(type("R", (), {"metadata": {"drawing": old}}))
    assert [e["kind"] for e in drawing.elements] == ["plane_contact", "path"]
    assert drawing.elements[1]["force_channel"] == "lap_force_N"


def test_register_refuses_a_taken_or_reserved_table():
    assert ELEMENT_TYPES["springs"] is SpringType
    twin = type("Twin", (SpringType,), {})
    with pytest.raises(ValueError, match="already that of SpringType"):
        register(twin)
    with pytest.raises(ValueError, match="table = 'seat'"):
        register(type("Seat", (SpringType,), {"table": "seat"}))
    assert ELEMENT_TYPES["springs"] is SpringType


def test_scenario_elements_are_those_of_registered_tables(tmp_path):
    scenario = rearimpact.load_scenario(scenario_with(tmp_path))
    assert list(scenario.elements) == list(ELEMENT_TYPES)
    with pytest.raises(ScenarioError, match="elements of table 'airbags'; allowed: the element"):
        scenario.replace(elements={"airbags": ()})
    with pytest.raises(AttributeError, match="airbags"):
        scenario.airbags  # noqa: B018


class _Push(rearimpact.ForceElement):
    """A constant B1 force [N] at a body point (a test's own element type)."""

    def __init__(self, name, point, force):
        self.name, self.point, self.force = name, point, np.array(force)
        self.bodies = (point.body,)

    channel_names = property(lambda self: (f"{self.name}_x_m",))

    def evaluate(self, kin, memory):
        where = kin.points(self.slots, self.point.position[None])
        return rearimpact.Contribution(
            slots=self.slots,
            forces=self.force[None],
            points=where,
            point_velocities=kin.point_velocities(self.slots, where),
        )

    def stored_energy(self, kin, memory):
        return -float(self.force @ kin.points(self.slots, self.point.position[None])[0])

    def channels(self, kin, memory):
        return {f"{self.name}_x_m": float(kin.points(self.slots, self.point.position[None])[0, 0])}


class _PushType(rearimpact.ElementType):
    table = "pushes"

    @classmethod
    def read(cls, name, table):
        from rearimpact.forces.element_type import read_point

        spec = (name, read_point(table.table("at")), table.vector("force"))
        table.done()
        return spec

    @classmethod
    def build(cls, spec, context):
        name, point, force = spec
        return _Push(name, context.attach(point, f"[push.{name}] at"), force)


def test_an_element_type_of_ones_own_is_read_built_and_run_once_registered(tmp_path, monkeypatch):
    monkeypatch.setitem(ELEMENT_TYPES, "pushes", _PushType)
    path = scenario_with(
        tmp_path,
        '\n[pushes.hand]\nat = { link = "head", point = [0, 0, 0] }\nforce = [-50.0, 0.0, 0.0]\n',
    )
    scenario = rearimpact.load_scenario(path)
    assert scenario.pushes == (("hand", scenario.pushes[0][1], (-50.0, 0.0, 0.0)),)
    result = rearimpact.simulate(scenario)
    assert "hand_x_m" in result.channels and "hand_dissipated_J" in result.channels
    # a conservative force: what it did is its stored-energy change (energy check passed)
    assert np.max(np.abs(result.channel("hand_dissipated_J"))) < 1e-6
