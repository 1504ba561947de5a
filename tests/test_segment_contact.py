"""One contact law per segment-plane pair (``PlaneContact(segments=...)``, ``law_per``).

As in test_plane_contact.py the plane is z = 0 with normal +z, 1 m x 1 m, and the body is
joint 3 translating without rotation, so a sphere of radius 0.1 m centred at body height
``z`` penetrates by ``0.1 - z``. Table 2's seat pan: K0 = 48 570 N/m, K1 = 32 246 220
N/m², S = 0.02 m, H = 0.44. ``RTOL = 1e-12`` relative is round-off on a few operations.
"""

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from test_plane_contact import FLOOR, SPRING, kin_for

import rearimpact
from rearimpact.config.scenario import read_scenario_data, scenario_from_data
from rearimpact.exceptions import ScenarioError
from rearimpact.forces.plane_contact import SEAT_PAN, PlaneContact, PlaneContactGroup

RTOL = 1e-12
ROOT = Path(__file__).resolve().parent.parent
LEFT, RIGHT = (-0.05, 0.0, 0.0), (0.05, 0.0, 0.0)


def segment(centers, radii=None, law=SPRING, segments=True):
    """A contact of spheres on body 3; one segment ``pelvis`` unless ``segments=False``."""
    k = len(centers)
    element = PlaneContact("pan", FLOOR, law, [3] * k, centers,
                           [0.1] * k if radii is None else radii,
                           [f"s{i}" for i in range(k)],
                           segments=["pelvis"] * k if segments else None)
    element.bind({3: 0})
    return element


def evaluate(element, position, linear=(0.0, 0.0, 0.0), memory=None):
    memory = element.initial_memory() if memory is None else np.asarray(memory, float)
    return element.evaluate(kin_for(position, linear=linear), memory)


def test_splitting_a_sphere_into_coincident_halves_keeps_the_force():
    # Xp = 0.01 loading at 0.5 m/s while sliding at 1 m/s, with damping and friction:
    # Fn = 485.7 + 200·0.5 = 585.7 N, friction -0.65·585.7 along x, at (0, 0, -0.005)
    law = SEAT_PAN
    whole = evaluate(segment([(0, 0, 0)], law=law), [0, 0, 0.09], [1.0, 0, -0.5])
    halves = evaluate(segment([(0, 0, 0)] * 2, law=law), [0, 0, 0.09], [1.0, 0, -0.5])
    assert whole.forces[0] == pytest.approx([-0.65 * 585.7, 0.0, 585.7], rel=RTOL)
    assert halves.forces == pytest.approx(whole.forces, rel=RTOL)
    assert halves.points == pytest.approx(whole.points, rel=RTOL)
    # the law per sphere counts the halves twice
    per_sphere = evaluate(segment([(0, 0, 0)] * 2, law=law, segments=False), [0, 0, 0.09],
                          [1.0, 0, -0.5])
    assert per_sphere.forces[:, 2].sum() == pytest.approx(2 * 585.7, rel=RTOL)


def test_split_with_the_same_deepest_penetration_keeps_the_force():
    # left sphere 10 mm deep (point (-0.05, 0, -0.005)), right one 5 mm (centre 5 mm
    # higher; point (0.05, 0, -0.0025)): Xp = max = 0.01, Fn = 485.7 N at the
    # penetration-weighted mean ((-0.0005 + 0.00025)/0.015, 0, (-5e-5 - 1.25e-5)/0.015)
    element = segment([LEFT, (0.05, 0.0, 0.005)])
    out = evaluate(element, [0, 0, 0.09], [0, 0, -0.1])
    assert len(out.forces) == 1
    assert out.forces[0] == pytest.approx([0.0, 0.0, 485.7], rel=RTOL)
    assert out.points[0] == pytest.approx([-1 / 60, 0.0, -1 / 240], rel=RTOL)
    channels = element.channels(kin_for([0, 0, 0.09], linear=[0, 0, -0.1]),
                                element.initial_memory())
    # the law per segment also records the pair's contact point [m] and force [N] in B1
    assert channels == pytest.approx({"pan_force_N": 485.7, "pan_normal_force_N": 485.7,
                                      "pan_max_penetration_m": 0.01,
                                      "pan_pelvis_force_N": 485.7,
                                      "pan_pelvis_point_x_m": -1 / 60, "pan_pelvis_point_y_m": 0.0,
                                      "pan_pelvis_point_z_m": -1 / 240,
                                      "pan_pelvis_force_x_N": 0.0, "pan_pelvis_force_y_N": 0.0,
                                      "pan_pelvis_force_z_N": 485.7}, rel=RTOL)


def test_two_spheres_pressing_equally_give_one_law():
    # both 10 mm deep: 485.7 N once, at the middle (0, 0, -0.005); the law per sphere
    # gives 485.7 N on each
    out = evaluate(segment([LEFT, RIGHT]), [0, 0, 0.09], [0, 0, -0.1])
    assert out.forces == pytest.approx(np.array([[0.0, 0.0, 485.7]]), rel=RTOL)
    assert out.points[0] == pytest.approx([0.0, 0.0, -0.005], rel=RTOL, abs=1e-15)
    old = evaluate(segment([LEFT, RIGHT], segments=False), [0, 0, 0.09], [0, 0, -0.1])
    assert old.forces[:, 2] == pytest.approx([485.7, 485.7], rel=RTOL)


def test_smax_is_kept_per_pair_through_load_unload_reload():
    element = segment([LEFT, RIGHT])
    memory = element.initial_memory()
    assert memory.shape == (1,)
    # load to Xp = 0.04 (Eq 4): 48 570·0.04 + K1·0.02² = 14 841.288 N
    out = evaluate(element, [0, 0, 0.06], [0, 0, -0.1], memory)
    assert out.forces[0, 2] == pytest.approx(14_841.288, rel=RTOL)
    memory = element.advance_memory(kin_for([0, 0, 0.06]), memory)
    assert memory == pytest.approx([0.04], rel=RTOL)
    # unload to 0.03 (Eq 5 with K2 of Eq 7 at Smax = 0.04): 2389.431 N
    assert evaluate(element, [0, 0, 0.07], [0, 0, 0.1], memory).forces[0, 2] == pytest.approx(
        2389.431, rel=RTOL)
    # the left sphere slid off the rectangle (x = -0.53): the right one alone, 0.03 deep,
    # unloads on the pair's Smax = 0.04, not a fresh one of its own
    assert evaluate(element, [-0.48, 0, 0.07], [0, 0, 0.1], memory).forces[0, 2] == (
        pytest.approx(2389.431, rel=RTOL))
    # reload to 0.05 (Eq 4): 48 570·0.05 + K1·0.03² = 31 450.098 N, Smax becomes 0.05
    assert evaluate(element, [0, 0, 0.05], [0, 0, -0.1], memory).forces[0, 2] == (
        pytest.approx(31_450.098, rel=RTOL))
    memory = element.advance_memory(kin_for([0, 0, 0.05]), memory)
    # unload to 0.04: K2 = (0.56·48 570·0.05 + K1·0.03²)/0.03³, Fn = 0.44·48 570·0.04
    # + K2·0.02³ = 854.832 + 9001.943111... N
    k2 = (0.56 * 48_570 * 0.05 + 32_246_220 * 0.03**2) / 0.03**3
    assert k2 * 0.02**3 == pytest.approx(9001.943111, rel=1e-9)
    assert evaluate(element, [0, 0, 0.06], [0, 0, 0.1], memory).forces[0, 2] == pytest.approx(
        854.832 + 9001.943111, rel=1e-9)


def test_force_is_continuous_as_the_deepest_sphere_changes():
    # Both spheres 10 mm deep, the right one 1 nm less, then 1 nm more (loading at
    # 0.1 m/s). Fn moves by K0·1 nm = 5e-5 N (1e-7 relative) and the point by
    # 2·0.05 m·1e-9/0.02 = 5e-9 m, where the deepest sphere's point would jump by 0.1 m;
    # a sphere entering adds its point with weight x_i = 0, so the point is continuous
    # there too.
    shallower = evaluate(segment([LEFT, (0.05, 0.0, 1e-9)]), [0, 0, 0.09], [0, 0, -0.1])
    deeper = evaluate(segment([LEFT, (0.05, 0.0, -1e-9)]), [0, 0, 0.09], [0, 0, -0.1])
    assert deeper.forces == pytest.approx(shallower.forces, rel=2e-7)
    assert deeper.points == pytest.approx(shallower.points, abs=1e-8)
    assert abs(deeper.points[0, 0] - shallower.points[0, 0]) > 1e-9


def test_one_bristle_state_per_pair():
    # the bristle of the one pair, half deflected along +x: -0.5·0.65·485.7 along x, once
    element = segment([LEFT, RIGHT], law=dataclasses.replace(SEAT_PAN, c=0.0))
    group = PlaneContactGroup([element])
    assert group.initial_state().shape == (3,)
    wrench, power, rate = np.zeros((1, 6)), np.zeros(1), np.zeros(3)
    group.apply(kin_for([0, 0, 0.09], linear=[0, 0, -0.1]), np.zeros(1),
                np.array([0.5, 0.0, 0.0]), wrench, None, power, rate)
    assert wrench[0, :3] == pytest.approx([-0.5 * 0.65 * 485.7, 0.0, 485.7], rel=RTOL)


def test_segments_must_be_one_body_each_and_one_label_per_sphere():
    with pytest.raises(ScenarioError, match="segment 'pelvis' has spheres on bodies"):
        PlaneContact("pan", FLOOR, SPRING, [2, 3], [LEFT, RIGHT], [0.1, 0.1], ["a", "b"],
                     segments=["pelvis", "pelvis"])
    with pytest.raises(ScenarioError, match="segments"):
        PlaneContact("pan", FLOOR, SPRING, [3, 3], [LEFT, RIGHT], [0.1, 0.1], ["a", "b"],
                     segments=["pelvis"])


def _scenario(**contact):
    data = read_scenario_data(ROOT / "scenarios/viano_22deg.toml")
    data["contact"] = {**data.get("contact", {}), **contact}
    return scenario_from_data(data, ROOT / "scenarios/viano_22deg.toml")


def test_law_per_key_default_choice_and_refusal():
    assert _scenario().contact_law_per == "segment"
    assert _scenario(law_per="sphere").contact_law_per == "sphere"
    with pytest.raises(ScenarioError) as error:
        _scenario(law_per="body")
    message = str(error.value)
    assert "viano_22deg.toml" in message and "contact.law_per = 'body'" in message
    assert "allowed: one of sphere, segment" in message and "\n" not in message
    with pytest.raises(ScenarioError, match="contact.law_per"):
        _scenario().replace(contact_law_per="body")


def test_segment_build_pairs_channels_and_settling_key():
    per_sphere = rearimpact.build(_scenario(law_per="sphere"))
    per_segment = rearimpact.build(_scenario())
    back = {e.name: e for e in per_segment.elements}["seatback"]
    assert back.pair_names == ("pelvis", "mid_torso", "chest", "upper_arm_left",
                               "upper_arm_right")
    assert back.initial_memory().shape == (5,)
    assert "seatback_chest_force_N" in back.channel_names
    old = {e.name: e for e in per_sphere.elements}["seatback"]
    assert old.segments is None and len(old.pair_names) == 10
    assert per_sphere.settling_key() != per_segment.settling_key()


def test_segment_run_completes_with_energy_check():
    # 20 ms with a short settle: simulate() refuses a run whose energy balance does not
    # close or whose elements create energy (check_energy)
    scenario = _scenario().replace(duration=0.02, settle_time=0.05,
                                                    output_interval=1e-3)
    result = rearimpact.simulate(scenario)
    assert np.all(np.isfinite(result.channel("seatback_force_N")))
    assert result.channel("seat_pan_pelvis_force_N").max() > 100.0
