"""Generated and scaled occupants: totals, inertias, reproducibility, bad inputs."""

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

import rearimpact
from rearimpact.cli import main
from rearimpact.engine.simulation import build
from rearimpact.exceptions import ModelError
from rearimpact.model.anthropometry import REFERENCE
from rearimpact.model.joint_laws import load_joint_laws
from rearimpact.model.occupant import load_occupant
from rearimpact.model.occupant_generator import urdf_text
from rearimpact.model.scaling import (
    FEMALE_05,
    MALE_95,
    ScaleFactors,
    factors,
    joint_laws_text,
    measure,
    scale_urdf,
    scaled_anthropometry,
    write_scaled,
)

ROOT = Path(__file__).resolve().parent.parent
URDF = ROOT / "urdf"
CASES = [
    (1.753, 78.2, "male"),
    (1.50, 48.0, "female"),
    (1.95, 110.0, "male"),
    (1.70, 62.0, "female"),
    (1.60, 95.0, "male"),
]


def _elements(text: str) -> list[tuple[str, dict]]:
    """Elements in document order (comments and the robot name dropped)."""
    root = ET.fromstring(text)
    return [
        (e.tag, {k: v for k, v in e.attrib.items() if e is not root})
        for e in root.iter()
        if isinstance(e.tag, str)
    ]


def test_reference_regenerates_the_shipped_50m_byte_for_byte():
    assert urdf_text(REFERENCE) == (URDF / "occupant_50m.urdf").read_text(encoding="utf-8")


@pytest.mark.parametrize("a", [FEMALE_05, MALE_95], ids=lambda a: a.name)
def test_shipped_scaled_occupants_are_up_to_date(a):
    assert urdf_text(a) == (URDF / f"{a.name}.urdf").read_text(encoding="utf-8")
    expected = joint_laws_text(factors(a.stature, a.mass), note=f"Joint laws for {a.name}.urdf.")
    assert expected == (URDF / f"{a.name}.joints.toml").read_text(encoding="utf-8")


@pytest.mark.parametrize(("stature", "mass", "sex"), CASES)
def test_scaled_model_has_requested_mass_and_stature(tmp_path, stature, mass, sex):
    path, _ = write_scaled(tmp_path / "o.urdf", stature, mass, sex)
    m = measure(load_occupant(path))
    # masses are written to 5 decimals: well inside the 0.5 % the issue asks
    assert m.mass == pytest.approx(mass, rel=5e-3)
    # the head's upper contact sphere may reach a few mm above the vertex: within 1 %
    assert m.stature == pytest.approx(stature, rel=1e-2)
    assert m.sitting_height == pytest.approx(REFERENCE.sitting_height * stature / 1.753, rel=1e-2)


@pytest.mark.parametrize(("stature", "mass", "sex"), CASES)
def test_every_inertia_is_positive_definite_and_triangle_consistent(tmp_path, stature, mass, sex):
    path, _ = write_scaled(tmp_path / "o.urdf", stature, mass, sex)
    model = load_occupant(path).model
    for j in range(1, model.njoints):
        moments = np.linalg.eigvalsh(model.inertias[j].inertia)
        assert moments[0] > 0.0, model.names[j]
        # triangle inequality, to the 6 significant digits the file carries
        assert moments[0] + moments[1] >= moments[2] * (1 - 1e-5), model.names[j]


def test_scale_to_the_reference_size_reproduces_the_reference(tmp_path):
    generated, _ = write_scaled(tmp_path / "g.urdf", 1.753, 78.2, "male")
    reference = _elements((URDF / "occupant_50m.urdf").read_text(encoding="utf-8"))
    # all factors are exactly 1.0: every element and attribute is identical
    assert _elements(generated.read_text(encoding="utf-8")) == reference
    text, f = scale_urdf(URDF / "occupant_50m.urdf", 1.753, 78.2)
    # --from: the measured stature is the file's, to its 5-decimal rounding
    assert f.length == pytest.approx(1.0, abs=1e-5) and f.mass == pytest.approx(1.0, abs=1e-9)
    for (tag, got), (_, want) in zip(_elements(text), reference, strict=True):
        for key, value in want.items():
            try:
                expected = [float(v) for v in value.split()]
            except ValueError:
                assert got[key] == value, (tag, key)
                continue
            # rescaled by a factor within 1e-5 of one and rounded again to 5 decimals
            assert [float(v) for v in got[key].split()] == pytest.approx(
                expected, rel=2e-5, abs=2e-5
            ), (tag, key)


def test_from_scaling_reaches_the_requested_size(tmp_path):
    path, _ = write_scaled(tmp_path / "big.urdf", 1.90, 95.0, source=URDF / "occupant_50m.urdf")
    m = measure(load_occupant(path))
    assert m.mass == pytest.approx(95.0, rel=5e-3)
    assert m.stature == pytest.approx(1.90, rel=1e-2)
    # uniform scaling keeps the 50M's sitting/stature ratio 0.884/1.753
    assert m.sitting_height / m.stature == pytest.approx(0.884 / 1.753, rel=1e-3)


def test_scaling_law_known_answers():
    unit = ScaleFactors(1.0, 1.0)
    assert (unit.breadth, unit.inertia, unit.stiffness, unit.damping) == (1.0, 1.0, 1.0, 1.0)
    # geometric similarity (mass ~ L^3): Mertz's dummy scaling, moment ~ L^3 and, with time
    # ~ L, damping ~ L^4 (rounding only)
    f = ScaleFactors(1.1, 1.1**3)
    assert f.breadth == pytest.approx(1.1, rel=1e-12)
    assert f.stiffness == pytest.approx(1.1**3, rel=1e-12)
    assert f.damping == pytest.approx(1.1**4, rel=1e-12)


def test_scaled_joint_laws_follow_the_factors(tmp_path):
    f = factors(1.501, 48.99)
    path = tmp_path / "j.toml"
    path.write_text(joint_laws_text(f), encoding="utf-8")
    scaled, base = load_joint_laws(path), load_joint_laws()
    assert scaled.keys() == base.keys()
    got, want = scaled["lower_neck"][1], base["lower_neck"][1]
    # repr() of the floats: exact to the last bit but for one rounding
    for key in ("k1_neg", "k1_pos", "k_stop_lower", "k_stop_upper"):
        assert getattr(got, key) == pytest.approx(getattr(want, key) * f.stiffness, rel=1e-12)
    assert got.c == pytest.approx(want.c * f.damping, rel=1e-12)
    assert (got.lower, got.upper, got.e_stop_lower) == (want.lower, want.upper, want.e_stop_lower)
    assert scaled["knee_left"].k3_pos == pytest.approx(
        base["knee_left"].k3_pos * f.stiffness, rel=1e-12
    )


def test_female_table_is_used_for_female_occupants():
    a = scaled_anthropometry(1.6, 60.0, "female")
    assert a.table.sex == "female"
    # de Leva female thigh 0.3685 m at 1.735 m stature
    assert math.isclose(a.table.segments["thigh"][1] * a.scale, 0.3685 * 1.6 / 1.735)


@pytest.mark.parametrize(
    ("stature", "mass", "message"),
    [
        (-1.7, 70.0, "stature = -1.7 m; allowed: a human stature from 0.5 to 2.5 m"),
        (1.7, 0.0, "mass = 0 kg; allowed: a human mass from 10 to 300 kg"),
        (float("nan"), 70.0, "stature = nan m"),
        (0.3, 70.0, "stature = 0.3 m"),
        (1.7, 1e300, "mass = 1e[+]300 kg"),
    ],
)
def test_bad_scale_inputs_are_rejected(tmp_path, stature, mass, message):
    with pytest.raises(ModelError, match=message.replace("(", r"\(")):
        write_scaled(tmp_path / "o.urdf", stature, mass)
    assert not (tmp_path / "o.urdf").exists()


def test_bad_scale_factor_is_rejected():
    with pytest.raises(
        ModelError, match="scale factor: length = -1.0; allowed: a finite number > 0"
    ):
        ScaleFactors(-1.0, 1.0)


def test_a_squat_heavy_occupant_gives_a_non_physical_model_and_no_file(tmp_path):
    # in range each, but 300 kg on 0.5 m makes the head's inertia non-positive-definite
    with pytest.raises(ModelError, match="give a non-physical model, not written"):
        write_scaled(tmp_path / "o.urdf", 0.5, 300.0)
    assert not (tmp_path / "o.urdf").exists()


def _edited_50m(tmp_path: Path, old: str, new: str, count: int = 1) -> Path:
    text = (URDF / "occupant_50m.urdf").read_text(encoding="utf-8")
    assert text.count(old) >= count
    path = tmp_path / "edited.urdf"
    path.write_text(text.replace(old, new, count), encoding="utf-8")
    return path


def test_urdf_without_a_head_names_the_missing_role_and_the_links(tmp_path):
    text = (URDF / "occupant_50m.urdf").read_text(encoding="utf-8")
    root = ET.fromstring(text)
    for element in list(root):
        if element.get("name") in ("head", "upper_neck"):
            root.remove(element)
    path = tmp_path / "headless.urdf"
    path.write_text(ET.tostring(root, encoding="unicode"), encoding="utf-8")
    scenario = rearimpact.load_scenario(ROOT / "scenarios" / "headrest_22deg.toml")
    with pytest.raises(
        ModelError,
        match=r"headless.urdf: link role 'head' needs a link named "
        r"'head' .*; the file has links \[.*'neck'.*\]",
    ):
        build(scenario, path)


def test_urdf_with_zero_mass_is_rejected(tmp_path):
    path = _edited_50m(tmp_path, '<mass value="4.22566" />', '<mass value="0" />')
    with pytest.raises(ModelError, match=r"link 'head' mass = 0.0; allowed: a number in \(0, "):
        load_occupant(path)


def test_urdf_with_a_negative_length_is_rejected(tmp_path):
    # what a negative scale factor would write: a negative sphere radius
    path = _edited_50m(tmp_path, '<sphere radius="0.08500" />', '<sphere radius="-0.08500" />')
    with pytest.raises(
        ModelError, match=r"collision 'buttock_left' \(link 'pelvis'\) radius = -0.085; allowed"
    ):
        load_occupant(path)


def test_cli_scale_writes_urdf_and_joint_laws(tmp_path, capsys):
    out = tmp_path / "tall.urdf"
    assert main(["scale", "--stature", "1.85", "--mass", "90", "-o", str(out)]) == 0
    assert "stature 1.850 m" in capsys.readouterr().out
    assert load_occupant(out).mass == pytest.approx(90.0, rel=5e-3)
    assert load_joint_laws(tmp_path / "tall.joints.toml").keys() == load_joint_laws().keys()
    assert main(["scale", "--stature", "-1", "--mass", "90", "-o", str(out)]) == 2
    assert "stature = -1 m; allowed: " in capsys.readouterr().err


@pytest.mark.parametrize(
    "option, value",
    [
        ("--mass", "1e300"),
        ("--mass", "nan"),
        ("--mass", "5"),
        ("--stature", "1e300"),
        ("--stature", "-1.8"),
        ("--sitting-height", "inf"),
    ],
)
def test_scale_refuses_a_non_human_size_in_one_line(tmp_path, capsys, option, value):
    from rearimpact.cli import main

    args = {"--stature": "1.8", "--mass": "80", option: value}
    out = tmp_path / "me.urdf"
    assert main(["scale", *(x for kv in args.items() for x in kv), "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    name = option[2:].replace("-", " ")
    assert len(err) == 1 and f"{name} = " in err[0] and "allowed: a human" in err[0], err
    assert not out.exists()
