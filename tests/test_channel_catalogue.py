"""The channel catalogue: every channel's name, unit, frame and meaning, known before a run.

The runs are 5 ms with no settling: enough to record every channel once; the values do
not matter here, only the names.
"""

from __future__ import annotations

import dataclasses
import pickle
import re
from pathlib import Path

import numpy as np
import pytest
from helpers.cli import SHORT

import rearimpact
from rearimpact.cli import main
from rearimpact.engine.channel_catalogue import channel_catalogue
from rearimpact.forces.base import Contribution, ForceElement

ROOT = Path(__file__).resolve().parents[1]
UNIT_OF_SUFFIX = {
    "_m_s2": "m/s²",
    "_m_s": "m/s",
    "_Nm": "N·m",
    "_N": "N",
    "_deg": "deg",
    "_mm": "mm",
    "_m": "m",
    "_J": "J",
    "_g": "g",
    "_strain": "1",
}
"""The naming convention, independent of the catalogue: a name ends in its unit."""


def _scenario(name: str, **changes):
    return rearimpact.load_scenario(ROOT / f"scenarios/{name}.toml").replace(
        duration=0.005, settle_time=0.0, **changes
    )


@pytest.fixture(scope="module", params=["headrest_and_belt", "neither", "law_per_sphere"])
def built_and_run(request):
    if request.param == "headrest_and_belt":
        scenario = _scenario("headrest_22deg")
        assert scenario.seat.headrest and scenario.belts
    elif request.param == "law_per_sphere":
        scenario = _scenario("headrest_22deg", contact_law_per="sphere")
    else:
        scenario = _scenario("no_headrest_22deg", belts=())
        assert not scenario.seat.headrest
    sim = rearimpact.build(scenario)
    return request.param, channel_catalogue(sim), rearimpact.simulate(sim)


def test_the_catalogue_lists_exactly_the_channels_a_run_records(built_and_run):
    case, catalogue, result = built_and_run
    assert [c.name for c in catalogue] == list(result.channels)
    names = {c.name for c in catalogue}
    expected_optional = {"headrest_force_N", "lap_force_N", "lap_dissipated_J"}
    if case != "neither":
        assert expected_optional <= names
    else:
        assert not expected_optional & names


def test_every_channel_is_described_with_the_unit_its_name_ends_in(built_and_run):
    _, catalogue, _ = built_and_run
    for info in catalogue:
        suffix = next(s for s in UNIT_OF_SUFFIX if info.name.endswith(s))
        assert info.unit == UNIT_OF_SUFFIX[suffix], info
        assert info.frame and info.description, info
        assert "declares no description" not in info.description, info
        assert "{" not in info.description and "\n" not in info.description, info


def test_the_law_per_segment_lists_each_pairs_force_contact_point_and_force_vector(built_and_run):
    case, catalogue, _ = built_and_run
    info = {c.name: c for c in catalogue}
    located = {name for name in info if re.fullmatch(r".+_(point_[xyz]_m|force_[xyz]_N)", name)}
    if case == "law_per_sphere":
        assert not located, "the law per sphere records no contact points"
        return
    # six channels per segment-plane pair: three point and three force components
    pairs = {re.sub(r"_(point_[xyz]_m|force_[xyz]_N)$", "", name) for name in located}
    assert len(located) == 6 * len(pairs) and pairs
    if case != "headrest_and_belt":
        return
    chest = "seatback_chest"
    assert info[f"{chest}_force_N"].unit == "N" and "chest" in info[f"{chest}_force_N"].description
    for axis in "xyz":
        point, force = info[f"{chest}_point_{axis}_m"], info[f"{chest}_force_{axis}_N"]
        assert (point.unit, point.frame, force.unit, force.frame) == ("m", "B1", "N", "B1")
        assert f"{axis} coordinate of the contact point of chest on the seatback" in (
            point.description
        )
        assert f"{axis} component of the force of the seatback plane on chest" in (
            force.description
        )
    # headrest_22deg's pairs per segment: seat pan 3, seatback 5, headrest 1, floor 2
    assert len(located) == 6 * 11
    assert not any(name.startswith("seatback_back_upper") for name in info)


def test_an_element_that_describes_nothing_says_so_rather_than_guessing():
    class Tether(ForceElement):
        name = "tether"

        def evaluate(self, kin, memory):
            return Contribution(
                slots=np.zeros(0, dtype=int),
                forces=np.zeros((0, 3)),
                points=np.zeros((0, 3)),
                point_velocities=np.zeros((0, 3)),
            )

        def stored_energy(self, kin, memory):
            return 0.0

        def channels(self, kin, memory):
            return {"tether_force_N": 0.0}

        channel_names = ("tether_force_N",)

    sim = rearimpact.build(_scenario("no_headrest_22deg", belts=()))
    extended = dataclasses.replace(sim, elements=[*sim.elements, Tether()])
    info = {c.name: c for c in channel_catalogue(extended)}["tether_force_N"]
    assert info.unit == "" and "Tether declares no description" in info.description


def test_result_channels_are_read_only(built_and_run, tmp_path):
    _, _, result = built_and_run
    with pytest.raises(TypeError):
        result.channels["new_N"] = np.zeros(len(result.time))  # type: ignore[index]
    with pytest.raises(ValueError, match="read-only"):
        result.channels["neck_rotation_deg"][0] = 1.0
    for copy in (
        pickle.loads(pickle.dumps(result)),
        rearimpact.Result.load(result.save(tmp_path / "run")),
    ):
        assert list(copy.channels) == list(result.channels)
        assert not copy.channels["neck_rotation_deg"].flags.writeable


def test_given_arrays_stay_the_callers_and_new_channels_come_as_a_copy(built_and_run):
    _, _, result = built_and_run
    mine = np.arange(len(result.time), dtype=float)
    extended = result.with_channels({"mine_m": mine})
    mine[0] = -1.0  # the caller's array stays writeable; the result holds a view of it
    assert extended.channels["mine_m"][0] == -1.0 and "mine_m" not in result.channels
    with pytest.raises(rearimpact.RearImpactError, match="already channels: neck_rotation"):
        result.with_channels({"neck_rotation_deg": mine})


def test_cli_lists_name_unit_frame_and_description(capsys):
    scenario = ROOT / "scenarios/headrest_22deg.toml"
    assert main(["channels", str(scenario)]) == 0
    lines = capsys.readouterr().out.splitlines()
    catalogue = channel_catalogue(rearimpact.build(rearimpact.load_scenario(scenario)))
    assert lines[0].split() == ["name", "unit", "frame", "description"]
    assert [line.split()[0] for line in lines[1:]] == [c.name for c in catalogue]
    row = next(line for line in lines if line.startswith("upper_neck_fx_N "))
    assert row.split()[1] == "N" and "SAE J211 section axes" in row


def test_cli_refuses_a_bad_scenario_in_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text(SHORT.replace("back_angle_deg = 22.0", "back_angle_deg = 95.0"))
    assert main(["channels", str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "back_angle_deg" in err[0] and "95" in err[0]


def test_cli_lists_the_shipped_default_scenario_from_a_checkout(monkeypatch, capsys):
    monkeypatch.chdir(ROOT)
    assert main(["channels"]) == 0
    names = [line.split()[0] for line in capsys.readouterr().out.splitlines()[1:]]
    default = rearimpact.load_scenario(ROOT / "scenarios/viano_22deg.toml")
    assert names == [c.name for c in channel_catalogue(rearimpact.build(default))]
    assert "lap_force_N" in names and "headrest_force_N" not in names  # viano: belt, no rest
