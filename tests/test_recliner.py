"""The yielding seatback: the seatback body on its recliner joint, the recliner law, inputs."""

import dataclasses
import math

import numpy as np
import pinocchio as pin
import pytest
from helpers.models import ConstantPulse
from helpers.recliner import BACK_ANGLE, RK4, SCENARIOS, SPEC, YIELDING, seatback_alone

from rearimpact.config.scenario import load_scenario, read_scenario_data, scenario_from_data
from rearimpact.engine.dynamics import OccupantDynamics
from rearimpact.engine.integrators import integrate
from rearimpact.engine.simulation import build
from rearimpact.exceptions import ScenarioError
from rearimpact.forces.recliner import Recliner, ReclinerLaw


def about_pivot(spec=SPEC):
    """Mass centre in B1 at q = 0 [m] and moment of inertia about O [kg·m²], by hand."""
    b = math.radians(BACK_ANGLE)
    com = np.array(
        [
            -spec.com_height * math.sin(b) - spec.com_behind * math.cos(b),
            0.0,
            spec.com_height * math.cos(b) - spec.com_behind * math.sin(b),
        ]
    )
    return com, spec.pitch_inertia + spec.mass * float(com @ com)


def test_unloaded_seatback_swings_as_a_pendulum_under_pseudo_gravity(tmp_path):
    """Free seatback (no recliner), gravity off, constant sled acceleration a: the field
    -a·x̂ pulls the mass centre behind O, and small swings about there have the period
    2π·sqrt(I_O / (m·a·d)), d the distance of the mass centre from O."""
    model, _ = seatback_alone(tmp_path, elements=False)
    accel = 300.0  # [m/s²]: a period of 0.26 s
    dynamics = OccupantDynamics(
        model, [], ConstantPulse(value=accel, length=10.0), gravity=np.zeros(3)
    )
    com, inertia = about_pivot()
    # rotating rearward by θ moves the mass centre to z = c_x·sinθ + c_z·cosθ: zero at rest
    rest = math.atan2(-com[2], com[0]) % math.pi
    amplitude = 0.01  # [rad]: the small-angle period is then exact to (θ0²/16) ≈ 6e-6
    sample = 2e-4  # [s]
    times = np.arange(0.0, 1.2, sample)
    traj = integrate(dynamics, RK4, np.array([rest + amplitude]), np.zeros(1), times)
    swing = traj.q[:, 0] - rest
    up = np.flatnonzero((swing[:-1] < 0.0) & (swing[1:] >= 0.0))
    crossings = times[up] - swing[up] * sample / (swing[up + 1] - swing[up])
    period = float(np.mean(np.diff(crossings)))
    expected = 2 * math.pi * math.sqrt(inertia / (SPEC.mass * accel * np.linalg.norm(com)))
    assert len(crossings) >= 3
    # zero crossings interpolated linearly between 0.2 ms samples (error ~1e-7 s each)
    assert period == pytest.approx(expected, rel=1e-4)


def test_permanent_set_after_a_load_unload_cycle_is_the_laws(tmp_path):
    """An 8 g sled acceleration for 0.1 s rotates the seatback past yield; released, it
    comes to rest (no gravity: no preload) at the set φm - mL(φm)/k_u of the largest
    rotation φm, mL(φ) = M_y·tanh(k0·φ/M_y) + k_h·φ, worked out here by hand."""
    model, recliner = seatback_alone(tmp_path)
    dynamics = OccupantDynamics(
        model, [recliner], ConstantPulse(value=8 * 9.81, length=0.1), gravity=np.zeros(3)
    )
    q0, v0 = np.zeros(1), np.zeros(1)
    dynamics.kinematics(0.0, q0, v0)
    memory = dynamics.settled(dynamics.initial_memory())
    traj = integrate(dynamics, RK4, q0, v0, np.linspace(0.0, 1.0, 1001), memory)
    largest = float(np.max(traj.q[:, 0]))
    assert largest > 2 * SPEC.law.yield_moment / SPEC.law.stiffness, "did not yield"
    loading = 100.0 * math.tanh(2000.0 * largest / 100.0) + 200.0 * largest
    expected = largest - loading / 5000.0
    # at rest after 0.9 s of damped oscillation (ζ ≈ 0.3 at 60 rad/s: e^-16 left); the
    # largest rotation is sampled every ms near a peak where dφ/dt = 0 (error ~1e-7 rad)
    assert traj.q[-1, 0] == pytest.approx(expected, abs=1e-5)
    assert traj.memory[-1, 3] == pytest.approx(largest, abs=1e-5)
    assert 0.0 < expected < largest


@pytest.mark.parametrize("phi", [-0.05, 0.0, 0.02, 0.3])
@pytest.mark.parametrize("largest", [0.0, 0.1, 0.4])
def test_recliner_dissipates_on_every_branch(phi, largest):
    """Work in minus stored energy never falls: M·dφ >= dV on loading and unloading."""
    law, step = SPEC.law, 1e-6
    seen = max(largest, phi)
    moment = law.moment(phi, seen)
    stored = law.energy(phi + step, max(seen, phi + step)) - law.energy(phi, seen)
    # first-order difference: the curvature term is ~k_u·step² = 5e-9 J
    assert moment * step - stored >= -1e-8


def test_bad_recliner_values_are_refused_in_one_line(tmp_path):
    data = read_scenario_data(YIELDING)
    data["seat"]["recliner"]["unloading_stiffness"] = 1000.0
    with pytest.raises(ScenarioError) as err:
        scenario_from_data(data, YIELDING)
    message = str(err.value)
    assert message.startswith(f"{YIELDING}: seat.recliner.unloading_stiffness = 1000.0; allowed:")
    assert "stiffness + hardening = 12000" in message and "\n" not in message
    data["seat"]["recliner"] = {**read_scenario_data(YIELDING)["seat"]["recliner"], "yeild": 1}
    with pytest.raises(ScenarioError, match=r"unknown key 'seat\.recliner\.yeild'"):
        scenario_from_data(data, YIELDING)


def test_rigid_seat_has_no_seatback_body():
    rigid = build(load_scenario(SCENARIOS / "typical_modern_rigid.toml"))
    yielding = build(load_scenario(YIELDING))
    assert "seatback" not in rigid.occupant.link_joint
    assert yielding.occupant.model.nv == rigid.occupant.model.nv + 1
    joint = yielding.occupant.model.getJointId("seatback")
    assert yielding.occupant.model.parents[joint] == 0
    # the occupant's joints keep their ids and configuration indices
    assert list(yielding.occupant.model.names)[:-1] == list(rigid.occupant.model.names)
    mass = yielding.occupant.mass - rigid.occupant.mass
    assert mass == pytest.approx(8.0, rel=1e-12)


def test_settled_state_is_keyed_on_the_recliner():
    scenario = load_scenario(YIELDING)
    stiffer = dataclasses.replace(
        scenario.recliner[0], law=dataclasses.replace(scenario.recliner[0].law, yield_moment=2000.0)
    )
    keys = {
        build(s).settling_key()
        for s in (
            scenario,
            scenario.replace(recliner=(stiffer,)),
            scenario.replace(recliner=()),
            load_scenario(SCENARIOS / "typical_modern_rigid.toml"),
        )
    }
    assert None not in keys and len(keys) == 3
    assert (
        build(scenario.replace(recliner=())).settling_key()
        == build(load_scenario(SCENARIOS / "typical_modern_rigid.toml")).settling_key()
    )


def test_recliner_moment_holds_the_settled_load_about_the_pivot():
    """At t = 0 the recliner moment equals the load moment about O of everything else on
    the seatback (the contacts' reaction and its own weight), within 1 %."""
    from rearimpact.engine.simulation import _settle

    sim = build(load_scenario(YIELDING))
    q, v, memory, _ = _settle(sim)
    model = sim.occupant.model
    others = [e for e in sim.elements if not isinstance(e, Recliner)]
    recliner = next(e for e in sim.elements if isinstance(e, Recliner))
    dynamics = OccupantDynamics(model, others, ConstantPulse())
    assert sim.elements[-1] is recliner  # its memory is the last four entries
    # the settled state as it is: the contacts' memory (Smax, friction bristles) and the
    # residual motion of settling (|v| up to 0.05 m/s in the arms), whose contact damping
    # is in the preload too (at v = 0 the load is 1.2 % lower)
    dynamics.evaluate(0.0, q, v, memory[:-4])
    joint = model.getJointId("seatback")
    contacts = -dynamics._wrench[joint, 4]  # about -y at O: rearward positive [N·m]
    weight = -pin.computeGeneralizedGravity(model, model.createData(), q)[model.idx_vs[joint]]
    load = contacts + weight
    own = OccupantDynamics(model, [recliner], ConstantPulse())
    own.kinematics(0.0, q, v)
    moment = recliner.moment(own.kin, memory[-4:])[0]
    assert abs(load) > 50.0
    assert moment == pytest.approx(load, rel=0.01)


@pytest.fixture(scope="module")
def short_yielding_run():
    """20 ms of the yielding scenario with no settling: the unloaded seatback tips back."""
    from rearimpact.engine.simulation import simulate

    return simulate(load_scenario(YIELDING).replace(duration=0.02, settle_time=0.0))


def test_seatback_rotation_channels_agree(short_yielding_run):
    """The seatback body's recorded sagittal rotation is the recliner's own angle."""
    result = short_yielding_run
    rotation = result.channels["seatback_rotation_deg"]
    assert rotation[-1] > 0.01, "the seatback did not move"
    # two computations of one angle (body rotation matrix vs the element's): rounding
    np.testing.assert_allclose(rotation, result.channels["recliner_rotation_deg"], atol=1e-9)


def test_head_headrest_distance_follows_the_moving_face(short_yielding_run):
    """Distance d such that the head CG moved rearward by d lies on the headrest face,
    ``(c - o)·n / n_x``, with the face rotated by the seatback body."""
    result = short_yielding_run
    plane = result.metadata["drawing"]["planes"]["headrest"]
    b = list(result.body_names).index("seatback")
    rotation = result.body_rotation[:, b]
    origin = np.einsum("tij,j->ti", rotation, plane["origin"])
    normal = np.einsum("tij,j->ti", rotation, plane["normal"])
    head = result.com_position[:, list(result.body_names).index("head")]
    expected = np.sum((head - origin) * normal, axis=1) / normal[:, 0]
    # the same plane written two ways (normal projection vs line intersection): rounding
    np.testing.assert_allclose(result.channels["head_headrest_distance_m"], expected, atol=1e-12)
    moved = (
        expected - np.sum((head - plane["origin"]) * plane["normal"], axis=1) / plane["normal"][0]
    )
    assert abs(moved[-1]) > 1e-5, "the face did not move with the seatback"


def test_assess_prints_the_seat_table(short_yielding_run, tmp_path, capsys):
    from rearimpact.cli import main

    short_yielding_run.save(tmp_path / "run")
    assert main(["assess", str(tmp_path / "run")]) == 0
    out = capsys.readouterr().out
    for row in (
        "NIC",
        "Nkm",
        "T1 x-acceleration",
        "upper_neck fx max",
        "upper_neck fz max",
        "seatback dynamic opening",
        "seatback permanent set",
    ):
        assert row in out, row
    opening = next(line for line in out.splitlines() if "seatback dynamic opening" in line)
    peak = float(np.max(short_yielding_run.channels["seatback_rotation_deg"]))
    assert f"{peak:10.4g}" in opening


def test_assess_of_a_missing_result_is_one_line(tmp_path, capsys):
    from rearimpact.cli import main

    assert main(["assess", str(tmp_path / "nothing")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no saved result here" in err[0]


@pytest.fixture(scope="module")
def yielding_run():
    from rearimpact.engine.simulation import simulate

    return simulate(load_scenario(YIELDING))


def test_energy_balance_closes_with_the_yielding_recliner(yielding_run):
    """The occupant yields the recliner (a permanent set), and the balance still closes:
    the residual within ENERGY_TOLERANCE of the pulse work, the recliner's dissipated energy
    never falling (the check simulate() runs), and most of its work dissipated."""
    from rearimpact.engine.simulation import ENERGY_TOLERANCE

    result = yielding_run
    assert result.channels["recliner_permanent_set_deg"][-1] > 1.0
    residual = np.max(np.abs(result.energy["residual"]))
    assert residual <= ENERGY_TOLERANCE * np.max(np.abs(result.energy["pulse_work"]))
    dissipated = result.channels["recliner_dissipated_J"]
    # a passive law; the samples between two 0.4 ms steps use the step end's largest
    # rotation, which dips the dissipated energy by ~1 mJ where loading turns to unloading
    assert np.max(np.maximum.accumulate(dissipated) - dissipated) < 0.01
    # yield: the work the occupant did on the recliner is mostly not given back
    assert dissipated[-1] > 10.0


def test_a_very_stiff_recliner_reproduces_the_rigid_seat():
    """A recliner of 4e7 N·m/rad that never yields: the seatback turns < 0.01° (0.006°: a
    peak moment of about 4 kN·m), and the
    peak head-chest rotation is the rigid seat's within 0.1° (the difference falls as 1/k:
    0.22° at 1e7, 0.09° at 2e7, 0.044° at 4e7 N·m/rad)."""
    from rearimpact.engine.simulation import simulate

    scenario = load_scenario(YIELDING)
    stiff = dataclasses.replace(
        scenario.recliner[0],
        law=ReclinerLaw(yield_moment=1e8, stiffness=4e7, unloading_stiffness=4e7),
    )
    yielding = simulate(scenario.replace(recliner=(stiff,)))
    rigid = simulate(load_scenario(SCENARIOS / "typical_modern_rigid.toml"))
    assert np.max(np.abs(yielding.channels["seatback_rotation_deg"])) < 0.01
    assert np.max(yielding.channels["head_chest_rotation_deg"]) == pytest.approx(
        np.max(rigid.channels["head_chest_rotation_deg"]), abs=0.1
    )


def test_seatback_yield_study_cases_are_valid_and_its_metrics_exist():
    """Every case of the shipped study is a valid scenario; its metrics are recorded."""
    from rearimpact.config.study import load_study
    from rearimpact.studies.study_check import check_metrics

    study = load_study(SCENARIOS / "studies" / "seatback_yield.toml")
    yields = [study.scenario(case).recliner[0].law.yield_moment for case in study.cases]
    assert yields == sorted(yields) and yields[-1] >= 1e7  # the last is the rigid stand-in
    check_metrics(study)


def test_recliner_fast_path_applies_what_its_couple_does(tmp_path):
    """``Recliner.apply`` (the moment written into the wrench) against the generic path
    through ``evaluate`` (a force couple at points on the body): same wrench and power."""
    from rearimpact.forces.base import ForceElement

    model, recliner = seatback_alone(tmp_path)
    dynamics = OccupantDynamics(model, [recliner], ConstantPulse())
    kin = dynamics.kinematics(0.0, np.array([0.2]), np.array([-1.5]))
    memory = np.array([0.0, 0.05, 40.0, 0.1])
    fast, generic = np.zeros((2, 6)), np.zeros((2, 6))
    power = recliner.apply(kin, memory, fast, np.zeros(1))
    expected = ForceElement.apply(recliner, kin, memory, generic, np.zeros(1))
    # a couple of 1 m lever against the moment itself: rounding only
    np.testing.assert_allclose(fast, generic, atol=1e-9)
    assert power == pytest.approx(expected, rel=1e-12)
    assert generic[1, 4] > 0.0  # loaded past φm = 0.1: the moment resists rearward rotation


def test_assess_of_a_rigid_seat_says_why_the_seatback_rows_are_missing(tmp_path, capsys):
    """A rigid seat's table names the seatback rows as not available, not silently short."""
    from rearimpact.cli import main
    from rearimpact.engine.simulation import simulate

    rigid = load_scenario(SCENARIOS / "typical_modern_rigid.toml")
    simulate(rigid.replace(duration=0.005, settle_time=0.0)).save(tmp_path / "run")
    assert main(["assess", str(tmp_path / "run")]) == 0
    out = capsys.readouterr().out
    for row in ("seatback dynamic opening", "seatback permanent set"):
        line = next((line for line in out.splitlines() if row in line), "")
        assert "not available: a rigid seatback (no [seat.recliner])" in line, out


def test_assess_of_a_result_without_a_recorded_pulse_prints_its_table(
    short_yielding_run, tmp_path, capsys
):
    """A result saved from Python without the ``pulse`` metadata: no KeyError traceback."""
    import dataclasses

    from rearimpact.cli import main

    metadata = {k: v for k, v in short_yielding_run.metadata.items() if k != "pulse"}
    dataclasses.replace(short_yielding_run, metadata=metadata).save(tmp_path / "run")
    assert main(["assess", str(tmp_path / "run")]) == 0
    out = capsys.readouterr().out
    assert out.startswith("euroncap_medium_yielding: pulse not recorded\n"), out
    assert "seatback dynamic opening" in out
