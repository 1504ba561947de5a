"""Occupant roles: a URDF with other link and joint names runs once its ``<roles>`` map them.

The renamed occupant is ``occupant_50m.urdf`` with every link and joint name prefixed
``x_`` (collision names unchanged). With a ``<roles>`` mapping it must give exactly the
channels of the original (the same floating-point operations on the same numbers, so
equality is exact, not a tolerance): role-named channels keep their names, per-joint
element channels carry the file's joint names. Without the mapping it is refused in one
line naming the first missing role. The runs are 5 ms long with no settling.
"""

from __future__ import annotations

import pickle
import re
from pathlib import Path

import numpy as np
import pytest
from helpers.cli import SHORT, URDF, assert_clean_failure, write

import rearimpact
from rearimpact.analysis.criteria.sections import SECTION_LOADS
from rearimpact.analysis.injury import HEAD_LINK, T1_JOINT
from rearimpact.cli import main
from rearimpact.config.scenario import CONTACT_DEFAULTS
from rearimpact.engine.section_forces import SECTIONS
from rearimpact.exceptions import ModelError, ResultError
from rearimpact.io.playback import build_scene
from rearimpact.model.roles import JOINT_ROLES, LINK_ROLES, Roles
from rearimpact.model.scaling import measure
from rearimpact.model.seat import ARMS

TEXT_50M = URDF.read_text()
NAMES = re.findall(r'<(?:link|joint) name="([a-z_]+)"', TEXT_50M)
MAPPING = "\n".join(
    [f'    <role name="{r}" link="x_{r}"/>' for r in LINK_ROLES]
    + [f'    <role name="{r}" joint="x_{r}"/>' for r in JOINT_ROLES]
)
FIVE_MS = (
    SHORT.replace("duration = 0.02", "duration = 0.005")
    .replace("settle_time = 0.05", "settle_time = 0.0")
    .replace("output_interval = 1e-3", "output_interval = 5e-4")
    .replace("headrest = false", "headrest = true\nbackset = 0.01")
    .replace(
        "[posture]\n",
        "[posture]\nknee_left = 5.0\nlower_neck = [0.0, 3.0, 0.0]\n"
        "shoulder_right = [0.0, 10.0, 0.0]\n",
    )
)
"""The occupant with a posture by joint roles; the right upper arm swung back so its elbow
sphere lies behind the trunk, where only dropping the arms from the seatback placement
(by their roles) places the occupant as the original."""


def renamed(mapped: bool) -> str:
    """The 50M file with every link and joint renamed ``x_...``, with or without roles."""
    text = re.sub(
        r'(<(?:link|joint) name="|<(?:parent|child) link=")([a-z_]+)"', r'\1x_\2"', TEXT_50M
    )
    assert text.count('"x_') == len(NAMES) + 2 * TEXT_50M.count("<joint name=")
    if mapped:
        text = text.replace("</robot>", f"  <roles>\n{MAPPING}\n  </roles>\n</robot>")
    return text


def test_renaming_reaches_every_link_and_joint():
    assert len(NAMES) == 29 and not set(NAMES) & set(
        re.findall(r'<(?:link|joint) name="([a-z_]+)"', renamed(mapped=True))
    )


def run(tmp_path: Path, urdf_text: str) -> rearimpact.Result:
    urdf = write(tmp_path, urdf_text, "occupant.urdf")
    scenario = rearimpact.load_scenario(write(tmp_path, FIVE_MS))
    return rearimpact.simulate(rearimpact.build(scenario, urdf))


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    original = run(tmp_path_factory.mktemp("original"), TEXT_50M)
    return original, run(tmp_path_factory.mktemp("renamed"), renamed(mapped=True))


def test_five_ms_scenario_text_was_edited():
    assert {"duration = 0.005", "settle_time = 0.0", "headrest = true", "knee_left = 5.0"} <= {
        line.strip() for line in FIVE_MS.splitlines()
    }


def test_mapped_renamed_occupant_gives_exactly_the_channels_of_the_original(runs):
    original, mapped = runs
    assert len(original.time) == 11
    names = {name.removeprefix("x_"): name for name in mapped.channels}
    assert set(names) == set(original.channels)
    for name, values in original.channels.items():
        np.testing.assert_array_equal(mapped.channels[names[name]], values, err_msg=name)
    np.testing.assert_array_equal(mapped.q, original.q)
    assert list(mapped.body_names) == [f"x_{n}" for n in original.body_names]


def test_role_channels_keep_their_names_and_move(runs):
    """The role-named channels exist under their own names and are not trivially zero."""
    _, mapped = runs
    for name in (
        "head_chest_rotation_deg",
        "pelvis_ramp_mm",
        "upper_neck_fx_N",
        "lumbar_my_Nm",
        "t1_ax_vehicle_m_s2",
        "head_cg_ax_m_s2",
    ):
        assert np.ptp(mapped.channels[name]) > 0.0, name


def test_criteria_of_the_reloaded_renamed_result_equal_the_original(runs, tmp_path):
    original, mapped = runs
    mapped.save(tmp_path / "mapped")
    again = rearimpact.Result.load(tmp_path / "mapped")
    assert rearimpact.injury_criteria(again) == rearimpact.injury_criteria(original)


def test_unmapped_renamed_occupant_is_refused_naming_the_first_missing_role(tmp_path):
    urdf = write(tmp_path, renamed(mapped=False), "occupant.urdf")
    scenario = rearimpact.load_scenario(write(tmp_path, FIVE_MS))
    with pytest.raises(ModelError) as error:
        rearimpact.build(scenario, urdf)
    message = str(error.value)
    assert message.startswith(f"{urdf}: link role 'pelvis' needs a link named 'pelvis' ")
    assert "map another in <roles>" in message and "'x_head'" in message
    assert "\n" not in message


def test_cli_refuses_the_unmapped_occupant_on_one_line(tmp_path, capsys):
    urdf = write(tmp_path, renamed(mapped=False), "occupant.urdf")
    out = tmp_path / "out"
    status = main(
        ["run", str(write(tmp_path, FIVE_MS)), "--occupant", str(urdf), "--out", str(out)]
    )
    message = assert_clean_failure(tmp_path, out, status, capsys.readouterr())
    assert "link role 'pelvis' needs a link named 'pelvis'" in message


def test_a_missing_joint_role_is_named(tmp_path):
    text = renamed(mapped=True).replace('<role name="ankle_right" joint="x_ankle_right"/>', "")
    urdf = write(tmp_path, text, "occupant.urdf")
    scenario = rearimpact.load_scenario(write(tmp_path, FIVE_MS))
    with pytest.raises(
        ModelError,
        match=r"joint role 'ankle_right' needs a joint named "
        r"'ankle_right' .*; the file has joints \['x_ankle_l",
    ):
        rearimpact.build(scenario, urdf)


BAD_ROLES = {
    "unknown role": (
        '<role name="tail" link="x_pelvis"/>',
        '<role name="tail" link="x_pelvis">: unknown link role; allowed '
        "link roles: pelvis, mid_torso",
    ),
    "joint role as a link": (
        '<role name="lumbar" link="x_pelvis"/>',
        "unknown link role; 'lumbar' is a joint role; write joint=",
    ),
    "mapped twice": (
        '<role name="head" link="x_head"/><role name="head" link="x_neck"/>',
        "role 'head' is mapped twice; map each role once",
    ),
    "name not in the file": (
        '<role name="neck" link="x_collar"/>',
        "the file has no link 'x_collar'; its links: ['x_chest'",
    ),
    "both kinds": (
        '<role name="neck" link="x_neck" joint="x_lumbar"/>',
        "attributes ['joint', 'link', 'name']; allowed: <role name=",
    ),
    "other element": ('<bone name="neck"/>', "<roles>: <bone>; allowed: <role name="),
}


@pytest.mark.parametrize("case", BAD_ROLES)
def test_bad_roles_are_refused_on_loading_with_one_line(tmp_path, case):
    entry, expected = BAD_ROLES[case]
    text = renamed(mapped=False).replace("</robot>", f"<roles>{entry}</roles></robot>")
    urdf = write(tmp_path, text, "occupant.urdf")
    with pytest.raises(ModelError) as error:
        rearimpact.load_occupant(urdf)
    assert str(error.value).startswith(f"{urdf}: ") and expected in str(error.value)
    assert "\n" not in str(error.value)


def test_two_roles_elements_are_refused(tmp_path):
    text = renamed(mapped=True).replace("</robot>", "  <roles/>\n</robot>")
    with pytest.raises(ModelError, match="<robot>: 2 <roles> elements; at most one"):
        rearimpact.load_occupant(write(tmp_path, text, "occupant.urdf"))


def test_the_shipped_occupants_play_every_role_by_its_own_name():
    for path in sorted(URDF.parent.glob("*.urdf")):
        occupant = rearimpact.load_occupant(path)
        assert occupant.roles == Roles.mapped()
        occupant.check_roles()


def test_every_name_the_code_looks_up_is_a_role():
    links = {link for _, (_, links) in CONTACT_DEFAULTS.items() for link in links}
    links |= {HEAD_LINK} | {arm for arm, _ in ARMS.values()}
    joints = {T1_JOINT, *SECTIONS, *SECTION_LOADS, *ARMS, *(e for _, e in ARMS.values())}
    assert links <= set(LINK_ROLES) and joints <= set(JOINT_ROLES)


def test_a_result_without_recorded_roles_reads_the_defaults_and_a_broken_one_is_refused():
    assert Roles.from_metadata({}) == Roles.mapped()
    with pytest.raises(ResultError, match="the result's metadata 'roles' is unusable"):
        Roles.from_metadata({"roles": {"links": {"head": "h"}, "joints": {}}})


def test_the_renamed_occupant_measures_as_the_original(tmp_path):
    """``rearimpact scale --from`` measures stature and sitting height by the roles."""
    mapped = rearimpact.load_occupant(write(tmp_path, renamed(mapped=True), "occupant.urdf"))
    assert measure(mapped) == measure(rearimpact.load_occupant(URDF))


def test_playback_draws_the_head_path_of_the_renamed_occupant(runs):
    _, mapped = runs
    scene = build_scene(mapped)
    paths = [command.path.lower() for command in scene.commands if hasattr(command, "path")]
    assert any(path.endswith("/overlays/head_path") for path in paths)


def test_roles_survive_pickling_for_worker_processes(tmp_path):
    roles = rearimpact.load_occupant(write(tmp_path, renamed(mapped=True), "o.urdf")).roles
    assert pickle.loads(pickle.dumps(roles)) == roles and roles.link("head") == "x_head"


def test_the_channel_catalogue_of_the_renamed_occupant_lists_what_it_records(tmp_path):
    from rearimpact.engine.channel_catalogue import channel_catalogue

    urdf = write(tmp_path, renamed(mapped=True), "occupant.urdf")
    sim = rearimpact.build(rearimpact.load_scenario(write(tmp_path, FIVE_MS)), urdf)
    listed = [c.name for c in channel_catalogue(sim)]
    assert listed == list(rearimpact.simulate(sim).channels)
    assert "upper_neck_fx_N" in listed and "head_chest_rotation_deg" in listed
