"""The three shipped occupants run the 22° scenarios for 300 ms: energy, placement, trend."""

from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import rearimpact
from rearimpact.engine.simulation import ENERGY_TOLERANCE, build, simulate
from rearimpact.model.seat import seatback_up

ROOT = Path(__file__).resolve().parent.parent
OCCUPANTS = ("occupant_05f", "occupant_50m", "occupant_95m")
SCENARIOS = ("viano_22deg", "headrest_22deg")


def _run(occupant: str, scenario: str) -> dict:
    """Run one occupant (with its scaled joint laws, if any) in one scenario; summarise."""
    sc = rearimpact.load_scenario(ROOT / "scenarios" / f"{scenario}.toml")
    joints = ROOT / "urdf" / f"{occupant}.joints.toml"
    sc = sc.replace(
        occupant=ROOT / "urdf" / f"{occupant}.urdf", joints=joints if joints.exists() else sc.joints
    )
    sim = build(sc)
    occ = sim.occupant
    data = occ.model.createData()
    pin.forwardKinematics(occ.model, data, sim.q_initial)
    head = data.oMi[occ.joint_id("head", "the test")].act(
        occ.model.inertias[occ.joint_id("head", "the test")].lever
    )

    def gap(contact: str, plane: str) -> float:
        spheres = occ.spheres_on(sc.contacts[contact].links)
        p = sim.planes[plane]
        return float(
            min(
                (data.oMi[s.joint_id].act(s.center) - p.origin) @ p.normal - s.radius
                for s in spheres
            )
        )

    gaps = {
        "pan": gap("seat_pan", "seat_pan"),
        "back": gap("seatback", "seatback"),
        "floor": gap("floor", "floor"),
    }
    r = simulate(sim)
    return {
        "time_end": float(r.time[-1]),
        "pulse_work": float(r.energy["pulse_work"][-1]),
        "residual": float(np.max(np.abs(r.energy["residual"]))),
        "dissipated_min": {
            e: float(r.channel(f"{e}_dissipated_J").min()) for e in r.metadata["elements"]
        },
        "head_chest_peak": float(r.channel("head_chest_rotation_deg").max()),
        "head_up_seatback": float(head @ seatback_up(sc.seat)),
        "head_top_gap": float(head @ seatback_up(sc.seat) - sc.seat.headrest_top),
        "gaps": gaps,
        "mass": occ.mass,
    }


@pytest.fixture(scope="module")
def runs():
    cases = [(o, s) for o in OCCUPANTS for s in SCENARIOS]
    with ProcessPoolExecutor(max_workers=2) as pool:
        results = list(pool.map(_run, *zip(*cases, strict=True)))
    return dict(zip(cases, results, strict=True))


@pytest.mark.parametrize("scenario", SCENARIOS)
@pytest.mark.parametrize("occupant", OCCUPANTS)
def test_runs_300_ms_with_closed_energy_balance(runs, occupant, scenario):
    r = runs[occupant, scenario]
    assert r["time_end"] == pytest.approx(0.3)
    # RK4 at 0.4 ms: the work-energy residual stays within the energy check's allowance
    # (simulation.ENERGY_TOLERANCE, 1e-4 of the pulse work; 2.5e-5 measured for the 5F in
    # viano_22deg, whose neck stops are stiffer relative to its head inertia)
    assert r["residual"] < ENERGY_TOLERANCE * r["pulse_work"]
    # no element creates energy beyond that allowance
    for element, value in r["dissipated_min"].items():
        assert value > -ENERGY_TOLERANCE * r["pulse_work"], element


@pytest.mark.parametrize("scenario", SCENARIOS)
@pytest.mark.parametrize("occupant", OCCUPANTS)
def test_occupant_is_placed_in_the_seat_with_feet_on_the_floor(runs, occupant, scenario):
    gaps = runs[occupant, scenario]["gaps"]
    # place_in_seat closes the pan and seatback gaps geometrically (60 alternations: far
    # below 1 um); the floor is put at the lowest foot sphere
    for name in ("pan", "back", "floor"):
        assert gaps[name] == pytest.approx(0.0, abs=1e-6), name


def test_taller_occupant_head_sits_higher_and_rotates_less_into_the_headrest(runs):
    """The headrest face is put the same backset (140 mm, headrest_22deg.toml) behind every
    head.

    Geometry: the taller the occupant, the higher its head up the (same) seatback. Dynamics:
    closing the same backset takes a head-to-chest rotation of about backset / lever, the
    lever being the height of the head's contact above the neck; it is longest for the 95M
    and shortest for the 5F, so the peak rotation must fall as size grows.
    """
    hr = {o: runs[o, "headrest_22deg"] for o in OCCUPANTS}
    up = [hr[o]["head_up_seatback"] for o in OCCUPANTS]
    # stature difference 5F-50M 0.25 m, 50M-95M 0.13 m: seated head heights differ by
    # well over 2 cm
    assert up[1] - up[0] > 0.02 and up[2] - up[1] > 0.02
    peaks = [hr[o]["head_chest_peak"] for o in OCCUPANTS]
    # a 10 % margin between neighbours keeps the order from being an integration accident
    assert peaks[0] > 1.1 * peaks[1] > 1.21 * peaks[2]
