"""Reuse of settled states (rearimpact.engine.settled_states): same inputs, same state, fewer runs.

Settling is deterministic, so a reused state must equal a recomputed one exactly (no
tolerance), and anything settling reads must change the key.
"""

import dataclasses
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import rearimpact
from rearimpact.engine import settled_states, simulation
from rearimpact.model.joint_laws import load_joint_laws

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = ROOT / "scenarios" / "viano_22deg.toml"
SHORT = dict(duration=0.01, settle_time=0.05)


@pytest.fixture
def settling_runs(monkeypatch):
    """Count the integrations that settle (pulse at rest) as opposed to event runs."""
    calls = []
    integrate = simulation.integrate

    def counting(dynamics, *args, **kwargs):
        calls.append(isinstance(dynamics.pulse, simulation._RestPulse))
        return integrate(dynamics, *args, **kwargs)

    monkeypatch.setattr(simulation, "integrate", counting)
    return lambda: sum(calls)


def key_of(sim):
    return sim.settling_key()


def test_a_reused_state_gives_the_identical_result_without_settling_again(cache, settling_runs):
    scenario = rearimpact.load_scenario(SCENARIO).replace(**SHORT)
    first = rearimpact.simulate(scenario)
    assert settling_runs() == 1
    assert len(list(cache.glob("*.npz"))) == 1
    second = rearimpact.simulate(scenario)
    assert settling_runs() == 1
    settled_states._memory.clear()  # from disk, as a new process would
    third = rearimpact.simulate(scenario)
    assert settling_runs() == 1
    for other in (second, third):
        np.testing.assert_array_equal(other.q, first.q)
        for name in first.channels:
            np.testing.assert_array_equal(other.channels[name], first.channels[name])


def test_the_pulse_and_the_event_do_not_change_the_key():
    scenario = rearimpact.load_scenario(SCENARIO).replace(**SHORT)
    other = scenario.replace(
        pulse=rearimpact.load_scenario(ROOT / "scenarios" / "dv_9.6.toml").pulse, duration=0.02
    )
    assert key_of(rearimpact.build(scenario)) == key_of(rearimpact.build(other))


def test_everything_settling_reads_changes_the_key():
    scenario = rearimpact.load_scenario(SCENARIO).replace(**SHORT)
    sim = rearimpact.build(scenario)
    base = key_of(sim)
    seat = dataclasses.replace(scenario.seat, back_angle_deg=14.9)
    posture = dataclasses.replace(scenario.posture, head_level=0.5)
    changed = {
        "seatback angle": rearimpact.build(scenario.replace(seat=seat)),
        "posture": rearimpact.build(scenario.replace(posture=posture)),
        "settle time": rearimpact.build(scenario.replace(settle_time=0.06)),
        "occupant": rearimpact.build(
            scenario.replace(occupant=ROOT / "urdf" / "occupant_05f.urdf")
        ),
    }
    laws = load_joint_laws(scenario.joints)
    x, y, z = laws["lower_neck"]
    laws["lower_neck"] = (x, dataclasses.replace(y, k1_neg=y.k1_neg * 1.01), z)
    changed["a neck stiffness"] = sim.with_joint_laws(laws)
    for what, other in changed.items():
        assert key_of(other) != base, what


def test_running_does_not_change_the_key():
    # the elements keep scratch buffers; the key must come from the inputs only
    sim = rearimpact.build(rearimpact.load_scenario(SCENARIO).replace(**SHORT))
    before = key_of(sim)
    rearimpact.simulate(sim)
    assert key_of(sim) == before
    assert key_of(sim.with_joint_laws(sim.joint_laws)) == before


def test_an_edited_urdf_at_the_same_path_changes_the_key(tmp_path):
    urdf = tmp_path / "occupant.urdf"
    text = (ROOT / "urdf" / "occupant_50m.urdf").read_text()
    urdf.write_text(text)
    scenario = rearimpact.load_scenario(SCENARIO).replace(occupant=urdf, **SHORT)
    before = key_of(rearimpact.build(scenario))
    assert text.count('<mass value="4.22566" />') == 1  # the head
    urdf.write_text(text.replace('<mass value="4.22566" />', '<mass value="4.3" />'))
    assert key_of(rearimpact.build(scenario)) != before


def test_the_key_is_the_same_in_another_process():
    scenario = rearimpact.load_scenario(SCENARIO).replace(**SHORT)
    code = (
        "import rearimpact\n"
        f"sim = rearimpact.build(rearimpact.load_scenario({str(SCENARIO)!r}).replace("
        "duration=0.01, settle_time=0.05))\n"
        "print(sim.settling_key())\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout.strip()
    assert out == key_of(rearimpact.build(scenario))


@pytest.mark.parametrize("content", [b"", b"not a zip file", b"PK\x03\x04broken"])
def test_an_unreadable_cache_file_is_settled_again_and_replaced(cache, settling_runs, content):
    scenario = rearimpact.load_scenario(SCENARIO).replace(**SHORT)
    first = rearimpact.simulate(scenario)
    (entry,) = cache.glob("*.npz")
    entry.write_bytes(content)
    settled_states._memory.clear()
    again = rearimpact.simulate(scenario)
    assert settling_runs() == 2
    np.testing.assert_array_equal(again.q, first.q)
    assert settled_states._read(entry.stem) is not None


def test_off_keeps_states_in_memory_only(cache, monkeypatch, settling_runs):
    monkeypatch.setenv(settled_states.CACHE_ENV, "off")
    scenario = rearimpact.load_scenario(SCENARIO).replace(**SHORT)
    rearimpact.simulate(scenario)
    rearimpact.simulate(scenario)
    assert settling_runs() == 1
    assert not list(cache.iterdir())


def test_an_unwritable_cache_directory_does_not_fail_the_run(tmp_path, monkeypatch):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    monkeypatch.setenv(settled_states.CACHE_ENV, str(blocker / "cache"))
    monkeypatch.setattr(settled_states, "_memory", type(settled_states._memory)())
    result = rearimpact.simulate(rearimpact.load_scenario(SCENARIO).replace(**SHORT))
    assert np.isfinite(result.q).all()


def test_a_simulation_whose_built_parts_were_replaced_is_settled_afresh(cache, settling_runs):
    sim = rearimpact.build(rearimpact.load_scenario(SCENARIO).replace(**SHORT))
    rearimpact.simulate(sim)
    assert settling_runs() == 1
    changed = dataclasses.replace(sim, elements=list(sim.elements))
    changed.elements.append(changed.elements.pop())  # same elements, another list and order
    assert changed.settling_key() is None
    rearimpact.simulate(changed)
    assert settling_runs() == 2  # not the state settled for the built elements
    assert len(list(cache.glob("*.npz"))) == 1  # and nothing kept for it


def test_the_key_is_that_of_the_urdf_as_loaded(tmp_path):
    urdf = tmp_path / "occupant.urdf"
    text = (ROOT / "urdf" / "occupant_50m.urdf").read_text()
    urdf.write_text(text)
    sim = rearimpact.build(rearimpact.load_scenario(SCENARIO).replace(occupant=urdf, **SHORT))
    before = key_of(sim)
    urdf.write_text(text.replace('<mass value="4.22566" />', '<mass value="4.3" />'))
    assert key_of(sim) == before  # the model in memory did not change
    urdf.unlink()
    assert key_of(sim) == before  # and the file is not needed any more
