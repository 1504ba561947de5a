"""What build and the scenario records make of their inputs (found by an independent review).

- ``build(scenario, occupant_path)`` runs and records that occupant;
- a Scenario made in Python without contacts gets the default contacts, as a file does;
- a child scenario's ``[pulse]`` with its own ``shape`` replaces the base's pulse.
"""

import json
from pathlib import Path

import pytest

import rearimpact
from rearimpact.config.scenario import CONTACT_DEFAULTS, Scenario

ROOT = Path(__file__).resolve().parents[1]
SHORT = dict(duration=0.005, settle_time=0.0)


def test_another_occupant_is_the_one_recorded():
    scenario = rearimpact.load_scenario(ROOT / "scenarios" / "viano_22deg.toml").replace(**SHORT)
    other = ROOT / "urdf" / "occupant_95m.urdf"
    result = rearimpact.simulate(rearimpact.build(scenario, other))
    resolved = json.loads(result.metadata["scenario_resolved"])
    assert Path(resolved["occupant"]) == other.resolve()
    assert Path(result.metadata["occupant"]).resolve() == other.resolve()


def test_a_scenario_made_in_python_without_contacts_builds_with_the_defaults():
    shipped = rearimpact.load_scenario(ROOT / "scenarios" / "viano_22deg.toml")
    bare = Scenario(
        shipped.path, "bare", "", shipped.occupant, shipped.joints, shipped.pulse, **SHORT
    )
    assert set(bare.contacts) == set(CONTACT_DEFAULTS)
    assert bare.contacts["seat_pan"].law == CONTACT_DEFAULTS["seat_pan"][0]
    assert rearimpact.simulate(bare).time[-1] == pytest.approx(0.005)


def test_a_child_pulse_with_its_own_shape_replaces_the_base_pulse(tmp_path):
    child = tmp_path / "child.toml"
    child.write_text(
        f'base = "{(ROOT / "scenarios" / "viano_22deg.toml").as_posix()}"\n'
        'name = "child"\n[pulse]\nshape = "euroncap_low"\n'
    )
    pulse = rearimpact.load_scenario(child).pulse  # the Euro NCAP low pulse, 16 km/h
    assert pulse.describe().startswith("trapezoid") and pulse.delta_v == pytest.approx(
        16 / 3.6, abs=0.01
    )
    keeps = tmp_path / "keeps.toml"
    keeps.write_text(
        f'base = "{(ROOT / "scenarios" / "viano_22deg.toml").as_posix()}"\n'
        'name = "keeps"\n[pulse]\npeak_g = 8.0\n'
    )
    pulse = rearimpact.load_scenario(keeps).pulse
    assert pulse.delta_v == pytest.approx(4.2) and pulse.peak == pytest.approx(8.0 * 9.80665)
