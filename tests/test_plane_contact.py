"""Plane contact (Huang 1998 Eqs 1-7) against hand-computed values.

Unless stated, the plane is z = 0 with normal +z, 1 m x 1 m, and one sphere of radius
0.1 m sits at the origin of body joint 3, so the sphere height sets Xp = 0.1 - z.
Tolerances of 1e-12 relative are floating-point round-off on a few operations.

:meth:`PlaneContact.evaluate` gives one row per sphere (its normal and edge force, at its
centre) and then one per pair (its friction, at the pair's contact point).
"""

import dataclasses

import numpy as np
import pytest
from helpers.contacts import FLOOR, SPRING, contact, moment_about
from helpers.kinematics import kin_for

from rearimpact.exceptions import ScenarioError, UnboundElementError
from rearimpact.forces.contact_law import SEAT_PAN, SEATBACK, ContactLaw
from rearimpact.forces.plane_contact import PlaneContact, PlaneContactGroup
from rearimpact.model.plane import Plane

RTOL = 1e-12


def normal_force(element, z, vz, memory=None, x=0.0):
    memory = element.initial_memory() if memory is None else np.asarray(memory)
    out = element.evaluate(kin_for([x, 0.0, z], linear=[0.0, 0.0, vz]), memory)
    return out.forces[:, 2].sum()


def test_loading_below_s_is_k0_xp():
    # Xp = 0.01 m, approaching at 0.1 m/s: K0·Xp = 48 570 · 0.01
    assert normal_force(contact(), z=0.09, vz=-0.1) == pytest.approx(485.7, rel=RTOL)


def test_loading_above_s_adds_k1_term():
    # Xp = 0.03 m: 48 570·0.03 + 32 246 220·0.01²
    assert normal_force(contact(), z=0.07, vz=-0.1) == pytest.approx(4681.722, rel=RTOL)


def test_unloading_below_s_is_h_k0_xp():
    # Xp = 0.01 m, receding at 0.1 m/s, Smax = 0.015 < S: 0.44·485.7
    fz = normal_force(contact(), z=0.09, vz=0.1, memory=[0.015])
    assert fz == pytest.approx(213.708, rel=RTOL)


def test_unloading_above_s_uses_k2_from_smax():
    # Smax = 0.04, Xp = 0.03: K2 = (0.56·48 570·0.04 + K1·0.02²)/0.02³ = 1.748307e9,
    # Fn = 0.44·48 570·0.03 + K2·0.01³
    fz = normal_force(contact(), z=0.07, vz=0.1, memory=[0.04])
    assert fz == pytest.approx(2389.431, rel=RTOL)


def test_unloading_is_linear_when_smax_below_s():
    # Smax = 0.019 < S: no cubic term at all, 0.44·48 570·0.019
    fz = normal_force(contact(), z=0.081, vz=0.1, memory=[0.019])
    assert fz == pytest.approx(0.44 * 48_570 * 0.019, rel=RTOL)


def test_memory_keeps_maximum_and_feeds_k2():
    element = contact()
    deep = element.advance_memory(kin_for([0, 0, 0.06]), element.initial_memory())
    assert deep == pytest.approx([0.04], rel=RTOL)
    kept = element.advance_memory(kin_for([0, 0, 0.07]), deep)
    assert kept == pytest.approx([0.04], rel=RTOL)
    assert normal_force(element, z=0.07, vz=0.1, memory=kept) == pytest.approx(2389.431, rel=RTOL)
    free = element.advance_memory(kin_for([0, 0, 0.3]), kept)
    assert free == pytest.approx([0.04], rel=RTOL)


def test_memory_ignores_sphere_outside_rectangle():
    element = contact()
    assert element.advance_memory(kin_for([0.7, 0, 0.05]), np.zeros(1))[0] == 0.0


def test_unloading_meets_loading_at_smax():
    # The (Xp - S) form of Eq 5 gives K0·Smax + K1·(Smax - S)² = 14 841.288 N on both
    # branches at Smax = 0.04; the paper's printed (S - Xp)³ would give
    # 0.44·48 570·0.04 - 13 986.456 = -13 131.624 N on unloading.
    element = contact()
    load = normal_force(element, z=0.06, vz=-0.1, memory=[0.04])
    unload = normal_force(element, z=0.06, vz=0.1, memory=[0.04])
    assert load == pytest.approx(14_841.288, rel=RTOL)
    assert unload == pytest.approx(load, rel=RTOL)
    # 1 µm below Smax the unloading slope (≈ 2.3e6 N/m) moves Fn by about 2.3 N.
    near = normal_force(element, z=0.06 + 1e-6, vz=0.1, memory=[0.04])
    assert abs(near - load) < 3.0


def test_unloading_beyond_memory_follows_loading_curve():
    # Xp = 0.03 > memory 0.025: Smax = Xp within the step, so unloading equals loading.
    fz = normal_force(contact(), z=0.07, vz=0.1, memory=[0.025])
    assert fz == pytest.approx(4681.722, rel=RTOL)


def test_damping_only_while_loading_and_blended():
    element = contact(law=dataclasses.replace(SPRING, c=200.0))
    # loading at 0.5 m/s: 485.7 + 200·0.5
    assert normal_force(element, z=0.09, vz=-0.5) == pytest.approx(585.7, rel=RTOL)
    # unloading at 0.5 m/s: no damping, 0.44·485.7 (Smax = Xp)
    assert normal_force(element, z=0.09, vz=0.5, memory=[0.01]) == pytest.approx(213.708, rel=RTOL)
    # half of v_switch = 25 mm/s: w = 0.5, 0.5·485.7 + 0.5·213.708 + 0.5·200·0.025
    fz = normal_force(element, z=0.09, vz=-0.025, memory=[0.01])
    assert fz == pytest.approx(352.204, rel=RTOL)
    # at rest: pure unloading curve
    assert normal_force(element, z=0.09, vz=0.0, memory=[0.01]) == pytest.approx(213.708, rel=RTOL)


def test_damping_builds_up_over_damping_depth():
    # depth 5 mm: at Xp = 2 mm only 2/5 of c·Δvn acts; from 5 mm on, all of it
    element = contact(law=dataclasses.replace(SPRING, c=200.0, damping_depth=0.005))
    # Xp = 0.002, approaching at 4 m/s: 48 570·0.002 + 200·4·0.4
    assert normal_force(element, z=0.098, vz=-4.0) == pytest.approx(97.14 + 320.0, rel=RTOL)
    # Xp = 0.008 beyond the depth: 48 570·0.008 + 200·4
    assert normal_force(element, z=0.092, vz=-4.0) == pytest.approx(388.56 + 800.0, rel=RTOL)
    # first touch carries no damping force: the normal force starts from zero
    assert normal_force(element, z=0.1 - 1e-9, vz=-4.0) == pytest.approx(0.0, abs=1e-3)


def test_normal_force_never_negative():
    element = contact(law=dataclasses.replace(SEAT_PAN, c=5_000.0))
    for z in (0.0999, 0.09, 0.05, 0.0):
        for vz in (-20.0, -1e-4, 0.0, 1e-4, 20.0):
            out = element.evaluate(kin_for([0, 0, z], linear=[3.0, 0, vz]), np.array([0.1]))
            assert out.forces[0, 2] >= 0.0, (z, vz)


def test_friction_opposes_sliding_with_coulomb_magnitude():
    # the bristles in their steady sliding state q = N_f·Δvt/|Δvt|, N_f = N: Coulomb exactly
    element = contact(law=dataclasses.replace(SEAT_PAN, c=0.0))
    sliding = [485.7, 0.0, 0.0, 485.7]
    out = element.evaluate(kin_for([0, 0, 0.09], linear=[2.0, 0, -0.1]), np.zeros(1), sliding)
    fx, fy, fz = out.forces.sum(axis=0)
    assert fz == pytest.approx(485.7, rel=RTOL)
    assert fy == 0.0
    assert fx == pytest.approx(-0.65 * 485.7, rel=RTOL)


def group_of(element):
    return PlaneContactGroup([element])


def bristle(element, kin, state):
    """Resultant force, friction state rates, bristle energy, the friction's booked
    dissipated power and the element's power."""
    group = group_of(element)
    wrench, power, rate = np.zeros((1, 6)), np.zeros(1), np.zeros(4)
    group.apply(kin, np.zeros(1), np.asarray(state, dtype=float), wrench, None, power, rate)
    lost = np.zeros((1, 3))
    group.booked_power(kin, np.zeros(1), lost)
    return group.out[0, 4:7].copy(), rate, group.out[0, 13], lost[0, 2], power[0]


N = 0.44 * 485.7  # [N] H·K0·Xp at Xp = 0.01 m: not approaching, the unloading curve


def test_bristle_force_and_rate():
    """F_t = -mu·q, dq/dt = (N_f·Δvt - |Δvt|·q)/δ, stored ½·mu·δ·|q|²/N_f, by hand."""
    element = contact(law=dataclasses.replace(SEAT_PAN, c=0.0))
    # sliding at 0.3 m/s along -y with the bristle half deflected along +x, N_f = N
    force, rate, energy, _, _ = bristle(
        element, kin_for([0, 0, 0.09], linear=[0, -0.3, 0.0]), [0.5 * N, 0.0, 0.0, N]
    )
    assert force == pytest.approx([-0.5 * 0.65 * N, 0.0, N], rel=RTOL)
    assert rate == pytest.approx(
        [-0.3 * 0.5 * N / 0.002, -0.3 * N / 0.002, 0.0, 0.0], rel=RTOL, abs=1e-9
    )
    # elastic energy of the presliding spring mu·N/δ at deflection δ·|q|/N: ½·mu·N·δ·(|q|/N)²
    assert energy == pytest.approx(0.5 * 0.65 * N * 0.002 * 0.25, rel=RTOL)
    # what loading adds: approaching at 0.1 m/s the normal force is K0·Xp
    force, _, _, _, _ = bristle(
        element, kin_for([0, 0, 0.09], linear=[0, -0.3, -0.1]), [0.5 * N, 0.0, 0.0, N]
    )
    assert force == pytest.approx([-0.5 * 0.65 * N, 0.0, 485.7], rel=RTOL)


def test_bristle_sticks_at_rest_and_saturates_at_coulomb():
    element = contact(law=dataclasses.replace(SEAT_PAN, c=0.0))
    # not sliding, the bristle keeps its deflection: a static friction force, no rate
    force, rate, _, lost, _ = bristle(element, kin_for([0, 0, 0.09]), [0.0, 0.4 * N, 0.0, N])
    assert force[1] == pytest.approx(-0.4 * 0.65 * N, rel=RTOL)
    assert rate == pytest.approx([0.0] * 4, abs=1e-9)
    assert lost == pytest.approx(0.0, abs=1e-12)
    # in steady sliding q = N_f·Δvt/|Δvt| is a fixed point: Coulomb's force, no rate
    force, rate, _, lost, power = bristle(
        element, kin_for([0, 0, 0.09], linear=[0.6, 0.8, 0]), [0.6 * N, 0.8 * N, 0.0, N]
    )
    assert force[:2] == pytest.approx([-0.6 * 0.65 * N, -0.8 * 0.65 * N], rel=RTOL)
    assert rate == pytest.approx([0.0] * 4, abs=1e-9)
    # all of Coulomb's power mu·N·|Δvt| is dissipated
    assert lost == pytest.approx(0.65 * N * 1.0, rel=RTOL)
    assert power == pytest.approx(-lost, rel=RTOL)


@pytest.mark.parametrize("lagged", [200.0, N, 800.0])
def test_bristle_energy_rate_plus_dissipation_is_minus_friction_power(lagged):
    """dE/dt + D = -F_t·Δv for any friction state, D > 0, the normal load rising or falling.

    dE/dt is the central difference of ``½·mu·δ·|q|²/N_f`` along the state rates: E is
    smooth in the state, so the error is ~h²·E‴/6, below 1e-9 relative at h = 1e-7 s.
    The normal force does no work here (the sphere only slides).
    """
    element = contact(law=dataclasses.replace(SEAT_PAN, c=0.0))
    kin = kin_for([0, 0, 0.09], linear=[0.2, -0.3, 0.0])
    state = np.array([0.3 * lagged, 0.5 * lagged, 0.0, lagged])
    _, rate, _, lost, power = bristle(element, kin, state)
    h = 1e-7

    def energy(x):
        return 0.5 * 0.65 * 0.002 * (x[0] ** 2 + x[1] ** 2 + x[2] ** 2) / x[3]

    slope = (energy(state + h * rate) - energy(state - h * rate)) / (2 * h)
    assert lost > 0.0
    assert slope + lost == pytest.approx(-power, rel=1e-7)


def test_bristle_rising_load_adds_unloaded_bristles_falling_load_scales_them():
    """Rising load: no shrink term in dq/dt (new bristles carry nothing, so q/N_f falls);
    falling load: q shrinks with N_f (bristles leave with their share), q·(dN_f/dt)/N_f."""
    element = contact(law=dataclasses.replace(SEAT_PAN, c=0.0))
    kin = kin_for([0, 0, 0.09])
    _, rate, _, _, _ = bristle(element, kin, [100.0, 0.0, 0.0, 200.0])
    assert rate == pytest.approx([0.0, 0.0, 0.0, (N - 200.0) / 1e-3], rel=RTOL)
    _, rate, _, _, _ = bristle(element, kin, [100.0, 0.0, 0.0, 800.0])
    fall = (N - 800.0) / 1e-3
    assert rate == pytest.approx([fall * 100.0 / 800.0, 0.0, 0.0, fall], rel=RTOL)


def test_rolling_sphere_has_no_friction():
    # contact point 0.095 m below the centre: v = 0.095·ω cancels the slip there
    element = contact(law=dataclasses.replace(SEAT_PAN, c=0.0))
    kin = kin_for([0, 0, 0.09], linear=[0.095, 0, -0.1], angular=[0, 1.0, 0])
    out = element.evaluate(kin, np.zeros(1))
    assert abs(out.forces[1, 0]) < 1e-9
    assert out.point_velocities[1] == pytest.approx([0, 0, -0.1], abs=1e-15)


def test_no_force_above_plane_or_outside_rectangle():
    element = contact(law=SEAT_PAN)
    for x, z in ((0.0, 0.11), (0.51, 0.09), (-0.6, 0.05)):
        kin = kin_for([x, 0, z], linear=[1.0, 0, -1.0])
        assert np.all(element.evaluate(kin, np.zeros(1)).forces == 0.0), (x, z)
        channels = element.channels(kin, np.zeros(1))
        assert channels["pan_force_N"] == 0.0
        assert channels["pan_max_penetration_m"] == 0.0
    assert normal_force(element, z=0.09, vz=-0.1, x=0.49) > 0.0


def test_taper_fades_penetration_near_border():
    """y = w·x with w = smoothstep(margin / taper); the force is -K0·y·∇y."""
    plane = dataclasses.replace(FLOOR, taper=0.1)
    element = contact(plane=plane)
    # x = 0.45: margin 0.05 = taper/2, w = smoothstep(0.5) = 0.5, y = 0.005 m, so
    # Fz = K0·y·w = 121.425 N and, along +x (off the rim), K0·y·x·dw/dmargin = 242.85·0.15
    out = element.evaluate(kin_for([0.45, 0.0, 0.09], linear=[0.0, 0.0, -0.1]), np.zeros(1))
    assert out.forces.sum(axis=0) == pytest.approx([242.85 * 0.15, 0.0, 121.425], rel=RTOL)
    assert normal_force(element, z=0.09, vz=-0.1, x=0.40) == pytest.approx(485.7, rel=RTOL)
    assert normal_force(element, z=0.09, vz=-0.1, x=0.50) == 0.0


def test_force_acts_at_contact_point_with_moment():
    # body origin (0, 0, 0.29), sphere centre (0.05, 0, -0.2) in the body: Xp = 0.01,
    # p = (0.05, 0, -0.005); F = (-0.65·485.7, 0, 485.7) (Coulomb, steady sliding);
    # moment about the origin: My = 0.295·315.705 - 0.05·485.7
    element = contact(law=dataclasses.replace(SEAT_PAN, c=0.0), center=(0.05, 0.0, -0.2))
    out = element.evaluate(
        kin_for([0, 0, 0.29], linear=[1.0, 0, -0.1]), np.zeros(1), [485.7, 0.0, 0.0, 485.7]
    )
    assert out.points[1] == pytest.approx([0.05, 0.0, -0.005], abs=1e-15)
    assert out.forces.sum(axis=0) == pytest.approx([-315.705, 0.0, 485.7], rel=1e-12)
    moment = moment_about(out, [0, 0, 0.29])
    assert moment == pytest.approx([0.0, 68.847975, 0.0], rel=1e-12, abs=1e-12)


def test_spheres_on_two_bodies_use_their_own_slots():
    element = PlaneContact(
        "back", FLOOR, SPRING, [7, 2], [[0, 0, 0], [0, 0, -0.05]], [0.1, 0.1], ["a", "b"]
    )
    assert element.bodies == (2, 7)
    element.bind({7: 0, 2: 1})
    kin = kin_for([[0, 0, 0.09], [0, 0, 0.07]], linear=[[0, 0, -1], [0, 0, -1]], joint_ids=(7, 2))
    out = element.evaluate(kin, element.initial_memory())
    # sphere a: Xp = 0.01 -> 485.7 N; sphere b: centre z = 0.02, Xp = 0.08 -> beyond S
    assert out.slots.tolist() == [0, 1, 0, 1]
    assert out.forces[:2, 2] == pytest.approx([485.7, 48_570 * 0.08 + 32_246_220 * 0.06**2])
    channels = element.channels(kin, element.initial_memory())
    assert set(channels) == {
        "back_force_N",
        "back_normal_force_N",
        "back_max_penetration_m",
        "back_a_force_N",
        "back_b_force_N",
    }
    assert channels["back_max_penetration_m"] == pytest.approx(0.08, rel=RTOL)
    assert channels["back_normal_force_N"] == pytest.approx(out.forces[:2, 2].sum(), rel=RTOL)
    assert channels["back_a_force_N"] == pytest.approx(485.7, rel=RTOL)


def test_stored_energy_closed_form():
    # Smax = 0.04, Xp = 0.03: 0.44·48 570·0.03²/2 + K2·0.01⁴/4
    element = contact(law=SEAT_PAN)
    assert element.stored_energy(kin_for([0, 0, 0.07]), np.array([0.04])) == pytest.approx(
        13.9876275, rel=RTOL
    )
    assert element.stored_energy(kin_for([0, 0, 0.2]), np.array([0.04])) == 0.0


def central_difference(element, memory, kin_at, h):
    plus = element.stored_energy(kin_at(h), memory)
    minus = element.stored_energy(kin_at(-h), memory)
    return (plus - minus) / (2 * h)


def test_conservative_case_energy_is_minus_work():
    # E = 0, c = 0, mu = 0 below S: V = K0·Xp²/2 is quadratic, so the central difference is
    # exact up to round-off (1e-7 relative for h = 1e-6 m on V ~ 1 J).
    law = ContactLaw(K0=48_570.0, K1=32_246_220.0, S=0.02, E=0.0, mu=0.0, c=0.0)
    element = contact(law=law)
    memory = np.zeros(1)
    force = element.evaluate(kin_for([0, 0, 0.088], linear=[0, 0, -0.1]), memory).forces[0, 2]
    slope = central_difference(element, memory, lambda h: kin_for([0, 0, 0.088 + h]), 1e-6)
    assert slope == pytest.approx(-force, rel=1e-7)


def test_unloading_branch_is_potential_of_stored_energy():
    # Fixed Smax = 0.04, unloading at Xp = 0.03 (beyond S, E = 0.56): Fn = dV/dXp. V is
    # quartic in Xp; the central-difference error h²·V'''/6 is ~1e-9 relative at h = 1e-6.
    element = contact(law=dataclasses.replace(SEAT_PAN, c=0.0, mu=0.0))
    memory = np.array([0.04])
    force = element.evaluate(kin_for([0, 0, 0.07], linear=[0, 0, 0.1]), memory).forces[0, 2]
    slope = central_difference(element, memory, lambda h: kin_for([0, 0, 0.07 + h]), 1e-6)
    assert slope == pytest.approx(-force, rel=1e-7)


def test_rotation_work_matches_moment():
    # Rotating the body about y moves an offset sphere; dV/dθ = -(r × F)·y at the
    # contact point (same round-off reasoning, V quadratic in Xp below S, Xp(θ) smooth).
    law = ContactLaw(K0=48_570.0, K1=0.0, S=0.02, E=0.0, mu=0.0, c=0.0)
    element = contact(law=law, center=(0.05, 0.0, -0.2))
    memory = np.zeros(1)
    origin = [0.0, 0.0, 0.29]

    def rot_y(theta):
        c, s = np.cos(theta), np.sin(theta)
        return np.array([[[c, 0, s], [0, 1, 0], [-s, 0, c]]])

    theta0 = 0.03
    kin = kin_for(origin, angular=[0, -1.0, 0], rotations=rot_y(theta0))
    out = element.evaluate(kin, memory)
    moment = moment_about(out, origin)[1]
    slope = central_difference(
        element, memory, lambda h: kin_for(origin, rotations=rot_y(theta0 + h)), 1e-6
    )
    assert moment != 0.0
    assert slope == pytest.approx(-moment, rel=1e-6)


def test_table_2_constants():
    assert (SEAT_PAN.K0, SEAT_PAN.K1, SEAT_PAN.S, SEAT_PAN.E, SEAT_PAN.mu) == (
        48_570.0,
        32_246_220.0,
        0.02,
        0.56,
        0.65,
    )
    assert SEATBACK.S == 0.06 and SEATBACK.K0 == SEAT_PAN.K0 and SEATBACK.H == pytest.approx(0.44)


@pytest.mark.parametrize(
    "changes",
    [
        {"K0": 0.0},
        {"K1": -1.0},
        {"S": 0.0},
        {"E": 1.0},
        {"E": -0.1},
        {"mu": -0.1},
        {"c": -1.0},
        {"v_switch": 0.0},
        {"slip_distance": 0.0},
        {"K0": float("nan")},
    ],
)
def test_contact_law_rejects_bad_values(changes):
    with pytest.raises(ScenarioError, match=next(iter(changes))):
        dataclasses.replace(SEAT_PAN, **changes)


def test_plane_validation_and_normalisation():
    plane = Plane(origin=(0, 0, 0), normal=(0, 0, 2), u_axis=(3, 0, 0), half_u=1, half_v=np.inf)
    assert plane.normal == pytest.approx([0, 0, 1]) and plane.v_axis == pytest.approx([0, 1, 0])
    with pytest.raises(ScenarioError, match="perpendicular"):
        Plane(origin=(0, 0, 0), normal=(0, 0, 1), u_axis=(1, 0, 1), half_u=1, half_v=1)
    with pytest.raises(ScenarioError, match="half_u"):
        Plane(origin=(0, 0, 0), normal=(0, 0, 1), u_axis=(1, 0, 0), half_u=0, half_v=1)
    with pytest.raises(ScenarioError, match="taper"):
        Plane(origin=(0, 0, 0), normal=(0, 0, 1), u_axis=(1, 0, 0), half_u=1, half_v=0.5, taper=0.6)


@pytest.mark.parametrize(
    "args, match",
    [
        (([3], [[0, 0, 0]], [0.1], ["a", "b"]), "sphere_names"),
        (([3], [[0, 0]], [0.1], ["a"]), "centers"),
        (([3], [[0, 0, 0]], [-0.1], ["a"]), "radii"),
        (([0], [[0, 0, 0]], [0.1], ["a"]), "body_ids"),
        (([3, 3], [[0, 0, 0]] * 2, [0.1] * 2, ["a", "a"]), "sphere_names"),
    ],
)
def test_plane_contact_rejects_bad_spheres(args, match):
    with pytest.raises(ScenarioError, match=match):
        PlaneContact("pan", FLOOR, SEAT_PAN, *args)


@pytest.mark.parametrize("taper", [0.05, 0.0])
def test_elastic_sphere_sliding_off_an_edge_gets_back_its_stored_energy(taper):
    """Slid 10 mm deep from x = 0.3 m off the border x = 0.5 m: work = stored energy lost.

    Elastic law (E = K1 = c = mu = 0): V = K0·y²/2 with y = w·x faded over ``taper``.
    The work of the contact force on the sphere along the path is Simpson's rule over
    4001 points (error ~1e-10 J on a C¹ force whose band is 100 intervals wide). With the
    taper it equals V at the start, K0·0.01²/2 = 2.4285 J, to 1e-6 relative: nothing is
    dissipated. A hard edge (taper 0) pushes only normally, so all 2.4285 J vanish at the
    border: the cut the taper replaces.
    """
    law = ContactLaw(K0=48_570.0, K1=0.0, S=0.02, E=0.0, mu=0.0, c=0.0)
    element = contact(law=law, plane=dataclasses.replace(FLOOR, taper=taper))
    xs = np.linspace(0.3, 0.6, 4001)
    fx = np.array(
        [element.evaluate(kin_for([x, 0.0, 0.09]), np.zeros(1)).forces[:, 0].sum() for x in xs]
    )
    h = xs[1] - xs[0]
    work = h / 3 * (fx[0] + fx[-1] + 4 * fx[1:-1:2].sum() + 2 * fx[2:-1:2].sum())
    start = element.stored_energy(kin_for([0.3, 0.0, 0.09]), np.zeros(1))
    assert start == pytest.approx(0.5 * 48_570.0 * 0.01**2, rel=RTOL)
    assert element.stored_energy(kin_for([0.6, 0.0, 0.09]), np.zeros(1)) == 0.0
    if taper:
        assert work == pytest.approx(start, rel=1e-6)
        assert np.max(np.abs(np.diff(fx))) < 1.0  # continuous: < 1 N per 75 µm
    else:
        assert work == 0.0


def test_evaluating_an_unbound_contact_is_a_named_error():
    """Before bind() there are no body slots: a named error, not an AttributeError."""
    element = PlaneContact("pan", FLOOR, SPRING, [3], [(0.0, 0.0, 0.0)], [0.1], ["pelvis"])
    with pytest.raises(UnboundElementError, match=r"PlaneContact 'pan': evaluated before bind"):
        element.evaluate(kin_for([0, 0, 0.09]), element.initial_memory())
    with pytest.raises(UnboundElementError, match="grouped before bind"):
        PlaneContactGroup([element])


def test_evaluate_applies_what_the_simulator_does_with_its_friction_state():
    """evaluate() runs the simulator's kernel: relaxed bristles (the start of a run) give
    no friction however fast the sphere slides, and a given bristle load q gives -mu·q."""
    element = contact(law=dataclasses.replace(SEAT_PAN, c=0.0))
    kin = kin_for([0, 0, 0.09], linear=[2.0, 0, 0.0])
    relaxed = element.evaluate(kin, np.zeros(1)).forces.sum(axis=0)
    assert relaxed == pytest.approx([0.0, 0.0, 0.44 * 485.7], rel=RTOL)
    loaded = element.evaluate(kin, np.zeros(1), [100.0, -50.0, 0.0, 200.0])
    assert loaded.forces.sum(axis=0) == pytest.approx([-65.0, 32.5, 0.44 * 485.7], rel=RTOL)
