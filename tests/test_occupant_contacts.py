"""Contacts and joint laws that do not fit the occupant: exit 2 on one line, before simulating.

Each case ran before (a ValueError from an empty reduction while placing the occupant in
the seat, or exit 0 with a seat pan that carried only the sacrum sphere) or named no file
(the joint law of a fixed joint, the posture errors).
The runs are 5 ms long with no settling; the error comes before the first step.
"""

from __future__ import annotations

import re

import pytest
from helpers.cli import LAP, SHORT, URDF, assert_clean_failure, write

from rearimpact.cli import main

FIVE_MS = SHORT.replace("duration = 0.02", "duration = 0.005").replace(
    "settle_time = 0.05", "settle_time = 0.0"
)
TEXT_50M = URDF.read_text()


def without_spheres(prefixes: str) -> str:
    """The 50M file without the collision spheres whose names start with ``prefixes``."""
    text, count = re.subn(
        rf'<collision name="({prefixes})[a-z_]*">.*?</collision>', "", TEXT_50M, flags=re.S
    )
    assert count > 0
    return text


def test_five_ms_scenario_text_was_edited():
    assert "duration = 0.005" in FIVE_MS and "settle_time = 0.0" in FIVE_MS


CASES = {
    "neck_on_seat_pan": (
        FIVE_MS.replace(LAP, f'[contact.seat_pan]\nlinks = ["neck"]\n\n{LAP}'),
        None,
        f"{URDF}: the seat_pan contact uses link 'neck', which has no collision sphere; "
        "links with spheres: ['chest', ",
    ),
    "no_seat_spheres": (
        FIVE_MS,
        without_spheres("buttock|thigh"),
        "the seat_pan contact uses link 'thigh_left', which has no collision sphere",
    ),
    "no_foot_spheres": (
        FIVE_MS,
        without_spheres("heel|toe"),
        "the floor contact uses link 'foot_left', which has no collision sphere",
    ),
    "no_head_spheres": (
        FIVE_MS.replace("headrest = false", "headrest = true"),
        without_spheres("head"),
        "the headrest contact uses link 'head', which has no collision sphere",
    ),
    "arms_only_on_seatback": (
        FIVE_MS.replace(LAP, f'[contact.seatback]\nlinks = ["upper_arm_left"]\n\n{LAP}'),
        None,
        "[contact.seatback] links = ['upper_arm_left']; the seat places the occupant by its "
        "trunk: name a link other than upper_arm_left and upper_arm_right",
    ),
    "law_for_fixed_knee": (
        FIVE_MS,
        TEXT_50M.replace(
            '<joint name="knee_left" type="revolute">', '<joint name="knee_left" type="fixed">'
        ),
        "joints_calibrated.toml: joint law(s) for ['knee_left'], which {urdf} makes fixed",
    ),
    "posture_joint_not_in_urdf": (
        FIVE_MS.replace("[posture]\n", "[posture]\ntail = 5.0\n"),
        None,
        "{scenario}: posture.tail: the occupant {urdf} has no such joint",
    ),
    "posture_of_a_fixed_joint": (
        FIVE_MS.replace("[posture]\n", "[posture]\nknee_left = 5.0\n"),
        TEXT_50M.replace(
            '<joint name="knee_left" type="revolute">', '<joint name="knee_left" type="fixed">'
        ),
        "{scenario}: posture.knee_left: the occupant {urdf} has no such joint",
    ),
    "posture_vector_for_a_hinge": (
        FIVE_MS.replace("[posture]\n", "[posture]\nknee_left = [1.0, 2.0, 3.0]\n"),
        None,
        "{scenario}: posture.knee_left = [1.0, 2.0, 3.0]; joint 'knee_left' needs one angle",
    ),
    "nan_joint_origin": (
        FIVE_MS,
        re.sub(
            r'(<joint name="shoulder_left".*?<origin xyz=")[^"]*',
            r"\1nan 0 0",
            TEXT_50M,
            count=1,
            flags=re.S,
        ),
        "{urdf}: joint 'shoulder_left' <origin> xyz: 'nan 0 0'",
    ),
}


@pytest.mark.parametrize("case", CASES)
def test_unfit_occupant_exits_2_on_one_line(tmp_path, capsys, case):
    text, urdf_text, expected = CASES[case]
    scenario_path = write(tmp_path, text).resolve()
    argv = ["run", str(scenario_path), "--out", str(tmp_path / "out")]
    urdf = URDF
    if urdf_text is not None:
        urdf = write(tmp_path, urdf_text, "edited.urdf").resolve()
        argv += ["--occupant", str(urdf)]
    status = main(argv)
    message = assert_clean_failure(tmp_path, tmp_path / "out", status, capsys.readouterr())
    assert expected.format(urdf=urdf, scenario=scenario_path) in message


def test_default_contacts_of_the_50m_still_run(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", str(write(tmp_path, FIVE_MS)), "--out", str(out)]) == 0
    assert (out / "result.npz").is_file()
