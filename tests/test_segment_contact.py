"""One contact law per segment-plane pair (``PlaneContact(segments=...)``, ``law_per``).

As in test_plane_contact.py the plane is z = 0 with normal +z, 1 m x 1 m, and the body is
joint 3 translating without rotation, so a sphere of radius 0.1 m centred at body height
``z`` penetrates by ``0.1 - z``. Table 2's seat pan: K0 = 48 570 N/m, K1 = 32 246 220
N/m², S = 0.02 m, H = 0.44. ``RTOL = 1e-12`` relative is round-off on a few operations.
The segment's penetration is the smooth maximum ``Y = (Σ y_i^p)^(1/p)``, p = 16, of its
spheres' ``y_i``; sphere ``i`` carries the share ``∂Y/∂y_i = (y_i/Y)^(p-1)`` of the force.
"""

import dataclasses
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import pytest
from helpers.contacts import FLOOR, SPRING, moment_about
from helpers.kinematics import kin_for
from helpers.messages import one_line

import rearimpact
from rearimpact.config.scenario import read_scenario_data, scenario_from_data
from rearimpact.exceptions import ScenarioError
from rearimpact.forces.contact_law import SEAT_PAN
from rearimpact.forces.plane_contact import PlaneContact, PlaneContactGroup

RTOL = 1e-12
ROOT = Path(__file__).resolve().parent.parent
LEFT, RIGHT = (-0.05, 0.0, 0.0), (0.05, 0.0, 0.0)


def segment(centers, radii=None, law=SPRING, segments=True):
    """A contact of spheres on body 3; one segment ``pelvis`` unless ``segments=False``."""
    k = len(centers)
    element = PlaneContact(
        "pan",
        FLOOR,
        law,
        [3] * k,
        centers,
        [0.1] * k if radii is None else radii,
        [f"s{i}" for i in range(k)],
        segments=["pelvis"] * k if segments else None,
    )
    element.bind({3: 0})
    return element


def evaluate(element, position, linear=(0.0, 0.0, 0.0), memory=None, state=None):
    memory = element.initial_memory() if memory is None else np.asarray(memory, float)
    return element.evaluate(kin_for(position, linear=linear), memory, state)


P = 16.0  # SMOOTH_MAX_POWER
K0, K1, S = 48_570.0, 32_246_220.0, 0.02


def smooth_max(depths):
    """Y = (Σ y_i^p)^(1/p) and the shares (y_i/Y)^(p-1), by hand."""
    depths = np.asarray(depths, dtype=float)
    y = np.sum(depths**P) ** (1 / P)
    return y, (depths / y) ** (P - 1)


def test_one_sphere_segment_is_the_sphere_law():
    # a segment of one sphere: Y = Xp exactly, the law per sphere's force
    # Fn = 485.7 + 200·0.5 = 585.7 N, friction -0.65·585.7 along x (the bristles in their
    # steady sliding state q = N·Δvt/|Δvt|, N_f = N)
    out = evaluate(
        segment([LEFT], law=SEAT_PAN), [0, 0, 0.09], [1.0, 0, -0.5], state=[585.7, 0.0, 0.0, 585.7]
    )
    assert out.forces.sum(axis=0) == pytest.approx([-0.65 * 585.7, 0.0, 585.7], rel=RTOL)


def test_split_with_a_shallower_sphere_shares_by_the_gradient():
    # left sphere 10 mm deep (point (-0.05, 0, -0.005)), right one 5 mm (centre 5 mm
    # higher; point (0.05, 0, -0.0025)); below S, Fn = K0·Y, each sphere's normal force
    # Fn·s_i, the pair's point the mean of the points weighted by s_i
    element = segment([LEFT, (0.05, 0.0, 0.005)])
    out = evaluate(element, [0, 0, 0.09], [0, 0, -0.1])
    y, share = smooth_max([0.01, 0.005])
    assert y == pytest.approx(0.01 * (1 + 2**-16) ** (1 / 16), rel=RTOL)
    assert out.forces[:2, 2] == pytest.approx(K0 * y * share, rel=RTOL)
    point = share[0] * np.array([-0.05, 0, -0.005]) + share[1] * np.array([0.05, 0, -0.0025])
    assert out.points[2] == pytest.approx(point / share.sum(), rel=RTOL)
    channels = element.channels(
        kin_for([0, 0, 0.09], linear=[0, 0, -0.1]), element.initial_memory()
    )
    total = K0 * y * share.sum()
    assert channels == pytest.approx(
        {
            "pan_force_N": total,
            "pan_normal_force_N": total,
            "pan_max_penetration_m": y,
            "pan_pelvis_force_N": total,
            "pan_pelvis_point_x_m": point[0] / share.sum(),
            "pan_pelvis_point_y_m": 0.0,
            "pan_pelvis_point_z_m": point[2] / share.sum(),
            "pan_pelvis_force_x_N": 0.0,
            "pan_pelvis_force_y_N": 0.0,
            "pan_pelvis_force_z_N": total,
        },
        rel=RTOL,
    )


def test_two_spheres_pressing_equally_are_stiffer_by_m_to_the_2_over_p():
    # both 10 mm deep: Y = 2^(1/p)·0.01, each share 2^(-(p-1)/p), total K0·0.01·2^(2/p)
    # (9 % above one sphere), at the middle (0, 0, -0.005); the law per sphere gives
    # 485.7 N on each
    out = evaluate(segment([LEFT, RIGHT]), [0, 0, 0.09], [0, 0, -0.1])
    assert out.forces[:2, 2].sum() == pytest.approx(485.7 * 2 ** (2 / P), rel=RTOL)
    assert out.points[2] == pytest.approx([0.0, 0.0, -0.005], rel=RTOL, abs=1e-15)
    old = evaluate(segment([LEFT, RIGHT], segments=False), [0, 0, 0.09], [0, 0, -0.1])
    assert old.forces[:2, 2] == pytest.approx([485.7, 485.7], rel=RTOL)


def test_smax_is_kept_per_pair_through_load_unload_reload():
    element = segment([LEFT, RIGHT])
    memory = element.initial_memory()
    assert memory.shape == (1,)
    c = 2 ** (1 / P)  # Y of two equal spheres over their depth; the normal force is Fn·c

    def unload(y, smax):
        k2 = (0.56 * K0 * smax + K1 * (smax - S) ** 2) / (smax - S) ** 3
        return 0.44 * K0 * y + k2 * (y - S) ** 3

    # load both to 0.04 (Eq 4 on Y = 0.04·c)
    y = 0.04 * c
    out = evaluate(element, [0, 0, 0.06], [0, 0, -0.1], memory)
    assert out.forces[:2, 2].sum() == pytest.approx((K0 * y + K1 * (y - S) ** 2) * c, rel=RTOL)
    memory = element.advance_memory(kin_for([0, 0, 0.06]), memory)
    assert memory == pytest.approx([y], rel=RTOL)
    # unload to 0.03 (Eq 5 with K2 of Eq 7 at Smax = 0.04·c)
    out = evaluate(element, [0, 0, 0.07], [0, 0, 0.1], memory)
    assert out.forces[:2, 2].sum() == pytest.approx(unload(0.03 * c, y) * c, rel=1e-9)
    # the left sphere slid off the rectangle (x = -0.53): the right one alone, 0.03 deep,
    # unloads on the pair's Smax, not a fresh one of its own
    out = evaluate(element, [-0.48, 0, 0.07], [0, 0, 0.1], memory)
    assert out.forces[:2, 2].sum() == pytest.approx(unload(0.03, y), rel=1e-9)


def test_force_is_continuous_as_the_deepest_sphere_changes():
    # Both spheres 10 mm deep, the right one 1 nm less, then 1 nm more (loading at
    # 0.1 m/s): the shares move by ~p·1e-7, the point by ~0.1 m·(p-1)·1e-7/2, where the
    # deepest sphere's point would jump by 0.1 m
    shallower = evaluate(segment([LEFT, (0.05, 0.0, 1e-9)]), [0, 0, 0.09], [0, 0, -0.1])
    deeper = evaluate(segment([LEFT, (0.05, 0.0, -1e-9)]), [0, 0, 0.09], [0, 0, -0.1])
    assert deeper.forces == pytest.approx(shallower.forces, rel=5e-6)
    assert deeper.points == pytest.approx(shallower.points, abs=1e-6)
    assert abs(deeper.points[2, 0] - shallower.points[2, 0]) > 1e-9


def rotation(vector):
    """Rotation matrix of a rotation vector [rad] (Rodrigues)."""
    theta = np.linalg.norm(vector)
    k = (
        np.array(
            [[0, -vector[2], vector[1]], [vector[2], 0, -vector[0]], [-vector[1], vector[0], 0]]
        )
        / theta
    )
    return np.eye(3) + np.sin(theta) * k + (1 - np.cos(theta)) * k @ k


@pytest.mark.parametrize("memory", [0.0, 0.06])
def test_segment_force_is_minus_the_gradient_of_its_stored_energy(memory):
    """Three spheres of a turned body, one near a tapered edge: the wrench equals -∇V.

    V is the stored energy at fixed memory; the body is moved along each of 6 directions
    (translation, small rotation about the body origin) and V differenced centrally with
    h = 1e-6 (error ~h²·V‴/6, ~1e-8 relative here). Memory 0: loading beyond S with
    E = 0, K1 = 0 (the loading curve is the unloading one); memory 0.06: unloading beyond
    S with the full Table 2 law below its Smax (Fn = dV/dY on the unloading curve).
    """
    law = dataclasses.replace(SPRING, E=0.0, K1=0.0) if memory == 0.0 else SPRING
    plane = dataclasses.replace(FLOOR, taper=0.08)
    # centres about 57, 56 and 60 mm up, 43, 34 and 50 mm deep, the second 7 mm inside
    # the tapered band of the border x = 0.5
    element = PlaneContact(
        "pan",
        plane,
        law,
        [3] * 3,
        [(0.38, 0.0, 0.0), (0.42, 0.03, -0.01), (0.30, -0.05, 0.02)],
        [0.1, 0.09, 0.11],
        ["a", "b", "c"],
        segments=["pelvis"] * 3,
    )
    element.bind({3: 0})
    origin, turn = np.array([0.0, 0.0, 0.0]), rotation(np.array([0.1, -0.15, 0.05]))
    mem = np.array([memory])
    # unloading, so Fn is the unloading curve at either memory (E = 0: one curve)
    kin = kin_for(origin, linear=[0, 0, 0.2], rotations=turn[None])
    out = element.evaluate(kin, mem)
    force, moment = out.forces.sum(axis=0), moment_about(out, origin)
    assert np.linalg.norm(force) > 100.0
    h = 1e-6
    for axis in range(3):
        step = np.eye(3)[axis] * h
        up = element.stored_energy(kin_for(origin + step, rotations=turn[None]), mem)
        down = element.stored_energy(kin_for(origin - step, rotations=turn[None]), mem)
        assert (up - down) / (2 * h) == pytest.approx(-force[axis], rel=1e-6, abs=1e-6)
        up = element.stored_energy(kin_for(origin, rotations=(rotation(step) @ turn)[None]), mem)
        down = element.stored_energy(kin_for(origin, rotations=(rotation(-step) @ turn)[None]), mem)
        assert (up - down) / (2 * h) == pytest.approx(-moment[axis], rel=1e-6, abs=1e-6)


def test_one_friction_state_per_pair():
    # the bristle load of the one pair along +x: -mu·q, once
    element = segment([LEFT, RIGHT], law=dataclasses.replace(SEAT_PAN, c=0.0))
    group = PlaneContactGroup([element])
    assert group.initial_state().shape == (4,)
    wrench, power, rate = np.zeros((1, 6)), np.zeros(1), np.zeros(4)
    group.apply(
        kin_for([0, 0, 0.09], linear=[0, 0, -0.1]),
        np.zeros(1),
        np.array([100.0, 0.0, 0.0, 400.0]),
        wrench,
        None,
        power,
        rate,
    )
    assert wrench[0, :3] == pytest.approx([-0.65 * 100.0, 0.0, 485.7 * 2 ** (2 / P)], rel=RTOL)


def test_segments_must_be_one_body_each_and_one_label_per_sphere():
    with pytest.raises(
        ScenarioError, match=r"bodies of segment 'pelvis' = \[\d+, \d+\]; allowed: one body"
    ):
        PlaneContact(
            "pan",
            FLOOR,
            SPRING,
            [2, 3],
            [LEFT, RIGHT],
            [0.1, 0.1],
            ["a", "b"],
            segments=["pelvis", "pelvis"],
        )
    with pytest.raises(ScenarioError, match="segments"):
        PlaneContact(
            "pan", FLOOR, SPRING, [3, 3], [LEFT, RIGHT], [0.1, 0.1], ["a", "b"], segments=["pelvis"]
        )


def _scenario(**contact):
    data = read_scenario_data(ROOT / "scenarios/viano_22deg.toml")
    data["contact"] = {**data.get("contact", {}), **contact}
    return scenario_from_data(data, ROOT / "scenarios/viano_22deg.toml")


@pytest.mark.parametrize("contact, law_per", [({}, "segment"), ({"law_per": "sphere"}, "sphere")])
def test_law_per_is_segment_unless_the_file_says_sphere(contact, law_per):
    assert _scenario(**contact).contact_law_per == law_per


def test_an_unknown_law_per_is_one_line_naming_the_file_the_key_and_the_choices():
    with pytest.raises(ScenarioError) as error:
        _scenario(law_per="body")
    one_line(
        str(error.value),
        "viano_22deg.toml",
        "contact.law_per = 'body'",
        "allowed: one of sphere, segment",
    )


def test_replace_refuses_an_unknown_law_per():
    with pytest.raises(ScenarioError, match="contact.law_per"):
        _scenario().replace(contact_law_per="body")


@pytest.fixture(scope="module")
def seatbacks():
    """The seatback contact of viano_22deg built with the law per sphere and per segment,
    and the two simulations' settling keys."""
    per_sphere, per_segment = (
        rearimpact.build(_scenario(law_per="sphere")),
        rearimpact.build(_scenario()),
    )
    back = {
        name: {e.name: e for e in sim.elements}["seatback"]
        for name, sim in (("sphere", per_sphere), ("segment", per_segment))
    }
    return back, {"sphere": per_sphere.settling_key(), "segment": per_segment.settling_key()}


def test_the_segment_law_pairs_the_seatback_with_its_five_segments(seatbacks):
    assert seatbacks[0]["segment"].pair_names == (
        "pelvis",
        "mid_torso",
        "chest",
        "upper_arm_left",
        "upper_arm_right",
    )


def test_the_segment_law_keeps_one_friction_state_per_segment(seatbacks):
    assert seatbacks[0]["segment"].initial_memory().shape == (5,)


def test_the_segment_law_records_a_force_per_segment(seatbacks):
    assert "seatback_chest_force_N" in seatbacks[0]["segment"].channel_names


def test_the_sphere_law_pairs_each_of_the_ten_spheres(seatbacks):
    back = seatbacks[0]["sphere"]
    assert back.segments is None and len(back.pair_names) == 10


def test_the_law_per_choice_changes_the_settling_key(seatbacks):
    assert seatbacks[1]["sphere"] != seatbacks[1]["segment"]


STANDARD_G = 9.80665  # [m/s²]
VIANO_PEAK, VIANO_DELTA_V = 10.0 * STANDARD_G, 4.2
"""viano_22deg's half-sine pulse as its header states it: 10 g peak [m/s²], ΔV [m/s]."""
PAIRS = {
    "seat_pan": ("pelvis", "thigh_left", "thigh_right"),
    "seatback": ("pelvis", "mid_torso", "chest", "upper_arm_left", "upper_arm_right"),
    "floor": ("foot_left", "foot_right"),
}
"""The contact pairs of viano_22deg (bases/huang1998.toml) by plane: every force from outside
the occupant but the lap belt, gravity and the pulse."""


def urdf_masses(path: Path) -> dict[str, float]:
    """Link masses [kg] read from the URDF's XML itself, not through the package's loader."""
    links = ElementTree.parse(path).getroot().iter("link")
    return {
        link.get("name"): float(link.find("inertial/mass").get("value"))
        for link in links
        if link.find("inertial") is not None
    }


def half_sine_velocity(t: np.ndarray, peak: float, delta_v: float) -> np.ndarray:
    """Vehicle velocity change [m/s] of a half-sine pulse: a = A·sin(πt/T), T = π·ΔV/(2A)."""
    length = np.pi * delta_v / (2 * peak)
    u = np.clip(t, 0.0, length)
    return peak * length / np.pi * (1.0 - np.cos(np.pi * u / length))


@pytest.fixture(scope="module")
def segment_run():
    """20 ms of viano_22deg, one law per segment (the default), after a 50 ms settle, sampled
    at every 0.4 ms RK4 step so that the force channels can be integrated in time; simulate()
    itself refuses a run whose energy balance does not close (check_energy)."""
    scenario = _scenario()
    return rearimpact.simulate(
        scenario.replace(duration=0.02, settle_time=0.05, output_interval=scenario.integrator.step)
    )


@pytest.mark.parametrize("axis", [0, 2], ids=["x", "z"])
def test_segment_run_momentum_change_is_the_impulse_of_the_seat_gravity_and_pulse(
    segment_run, axis
):
    """Newton for the whole occupant in the vehicle frame B1, whose forward acceleration a(t)
    acts as the field -a·x̂: Σ m_i Δv_i = ∫ (Σ F_contact - M·g·ẑ) dt - M·ΔV_sled(t) x̂, with
    the masses from the URDF text, the pulse from its closed form, and the contact forces from
    the pair channels (trapezoid rule over the 0.4 ms samples). Joint elements and muscle
    tone are internal and drop out.

    Tolerance 0.02 N·s: the trapezoid rule on the sampled forces is off by 0.004 N·s (x) and
    0.0004 N·s (z) here, while the smallest term, the seat pan's or the floor's 0.2 N·s along
    x, or a sign error in g (2·M·g·t = 31 N·s), or the pulse in g instead of m/s² (66 N·s)
    are all far outside it."""
    r = segment_run
    assert not r.channel("lap_force_N").any(), "the lap belt loaded: the balance needs it"
    masses = urdf_masses(Path(r.metadata["occupant"]))
    m = np.array([masses[name] for name in r.body_names])
    momentum = np.einsum("b,nb->n", m, r.com_velocity[:, :, axis])
    force = sum(
        r.channel(f"{plane}_{pair}_force_{'xyz'[axis]}_N")
        for plane, pairs in PAIRS.items()
        for pair in pairs
    )
    contact = np.concatenate([[0.0], np.cumsum(np.diff(r.time) * (force[1:] + force[:-1]) / 2)])
    field = (
        -m.sum() * half_sine_velocity(r.time, VIANO_PEAK, VIANO_DELTA_V)
        if axis == 0
        else -m.sum() * STANDARD_G * r.time
    )
    np.testing.assert_allclose(momentum - momentum[0], contact + field, rtol=0, atol=0.02)
