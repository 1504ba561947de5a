"""The lxml URDF reader: same model as independent readers, and one-line refusals.

Two independent references: yourdfpy (the reader the loader used before, and a general
URDF library) for every element read, and Pinocchio's own URDF parser
(``pin.buildModelFromXML``, urdfdom) for the built model, on the files with their
spherical joints written as revolute joints (urdfdom rejects ``spherical``) and, in a
second variant, with the elbows and ankles made fixed (so the fixed-joint merge is compared
too).

Tolerances: zero between the readers (both turn the same decimal strings into floats and
build a roll-pitch-yaw rotation by the same formula, so any difference is a bug; the model
is built from the reader's values by the same code as before, so equal values give the
same model). 1e-15 [m, kg m^2] from the file's values to the model's and against
Pinocchio's parser: ``appendBodyToJoint`` moves an inertia by its (identity) placement and
the parser composes placements through SE3 products and merges fixed links in its own
order of operations (seen: 3e-17 on 0.06 m levers), so only round-off of O(0.1) values may
differ.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy
from helpers.models import joint, link, write_urdf

from rearimpact.exceptions import ModelError
from rearimpact.model.anthropometry import REFERENCE
from rearimpact.model.occupant import load_occupant
from rearimpact.model.occupant_generator import urdf_text
from rearimpact.model.scaling import FEMALE_05, MALE_95, scale_urdf, scaled_anthropometry
from rearimpact.model.urdf_reader import read_urdf

URDF_DIR = Path(__file__).resolve().parents[1] / "urdf"
URDF_50M = URDF_DIR / "occupant_50m.urdf"
SHIPPED = sorted(URDF_DIR.glob("*.urdf"))
PIN_TOL = 1e-15  # [m, kg, kg m^2] Pinocchio's parser: round-off of O(0.1) values


def generated_texts() -> dict[str, str]:
    """URDFs the generators write: the 50M, the shipped sizes, a scaled and a --from one."""
    return {
        "reference_50m": urdf_text(REFERENCE),
        "female_05": urdf_text(FEMALE_05),
        "male_95": urdf_text(MALE_95),
        "scaled_female_1.65m_60kg": urdf_text(scaled_anthropometry(1.65, 60.0, "female")),
        "from_50m_1.9m_95kg": scale_urdf(URDF_50M, 1.9, 95.0)[0],
    }


@pytest.fixture(scope="module")
def every_urdf(tmp_path_factory) -> list[Path]:
    folder = tmp_path_factory.mktemp("generated")
    paths = list(SHIPPED)
    for name, text in generated_texts().items():
        path = folder / f"{name}.urdf"
        path.write_text(text)
        paths.append(path)
    return paths


def test_shipped_and_generated_files_are_all_compared(every_urdf):
    assert len(SHIPPED) == 3 and len(every_urdf) == 8


def yourdfpy_robot(path: Path) -> yourdfpy.Robot:
    return yourdfpy.URDF.load(str(path), build_scene_graph=False, load_meshes=False).robot


def eye_if_none(matrix):
    return np.eye(4) if matrix is None else matrix


@pytest.fixture(scope="module")
def readings(every_urdf):
    """``(path, ours, yourdfpy's)`` for every file; link and joint names already match."""
    pairs = []
    for path in every_urdf:
        mine, ref = read_urdf(path), yourdfpy_robot(path)
        assert [lk.name for lk in mine.links] == [lk.name for lk in ref.links], path
        assert [j.name for j in mine.joints] == [j.name for j in ref.joints], path
        pairs.append((path, mine, ref))
    return pairs


def linked(readings):
    """``(where, our link, yourdfpy's link)`` over every link of every file."""
    return [
        (f"{path.name}: {a.name}", a, b)
        for path, mine, ref in readings
        for a, b in zip(mine.links, ref.links, strict=True)
    ]


def test_reader_reads_the_robot_name_yourdfpy_reads(readings):
    assert [mine.name for _, mine, _ in readings] == [ref.name for _, _, ref in readings]


def test_reader_reads_the_inertials_yourdfpy_reads(readings):
    for where, a, b in linked(readings):
        assert a.inertial.mass == b.inertial.mass, where
        assert np.array_equal(a.inertial.origin, b.inertial.origin), where
        assert np.array_equal(a.inertial.inertia, b.inertial.inertia), where


def test_reader_reads_the_collision_spheres_yourdfpy_reads(readings):
    for where, a, b in linked(readings):
        assert len(a.spheres) == len(b.collisions), where
        for s, c in zip(a.spheres, b.collisions, strict=True):
            assert (s.name, s.radius) == (c.name, c.geometry.sphere.radius), where
            assert np.array_equal(s.origin, eye_if_none(c.origin)), where


def test_reader_reads_the_visuals_yourdfpy_reads(readings):
    for where, a, b in linked(readings):
        assert len(a.visuals) == len(b.visuals), where
        for v, w in zip(a.visuals, b.visuals, strict=True):
            shape = getattr(w.geometry, v.kind)
            size = {
                "box": lambda g: tuple(g.size),
                "cylinder": lambda g: (g.radius, g.length),
                "sphere": lambda g: (g.radius,),
            }[v.kind](shape)
            assert v.size == size, where
            assert np.array_equal(v.origin, eye_if_none(w.origin)), where
            assert v.rgba == tuple(w.material.color.rgba), where


def test_reader_reads_the_joints_yourdfpy_reads(readings):
    for path, mine, ref in readings:
        for a, b in zip(mine.joints, ref.joints, strict=True):
            where = f"{path.name}: {a.name}"
            assert (a.type, a.parent, a.child) == (b.type, b.parent, b.child), where
            assert np.array_equal(a.origin, b.origin), where
            assert np.array_equal(a.axis, b.axis), where


def test_model_carries_yourdfpy_values(every_urdf):
    for path in every_urdf:
        occupant, ref = load_occupant(path), yourdfpy_robot(path)
        model = occupant.model
        for urdf_link in ref.links:
            inertia = model.inertias[occupant.link_joint[urdf_link.name]]
            where = f"{path.name}: {urdf_link.name}"
            assert inertia.mass == urdf_link.inertial.mass, where
            np.testing.assert_allclose(
                inertia.lever, urdf_link.inertial.origin[:3, 3], rtol=0, atol=PIN_TOL, err_msg=where
            )
            np.testing.assert_allclose(
                inertia.inertia, urdf_link.inertial.inertia, rtol=0, atol=PIN_TOL, err_msg=where
            )
        for urdf_joint in ref.joints:
            jid = model.getJointId(urdf_joint.name)
            assert np.array_equal(model.jointPlacements[jid].homogeneous, urdf_joint.origin)
            expected = {
                "spherical": "JointModelSpherical",
                "revolute": "JointModelRevoluteUnaligned",
            }[urdf_joint.type]
            assert model.joints[jid].shortname() == expected, urdf_joint.name


def as_urdfdom(text: str, fixed: tuple[str, ...] = ()) -> str:
    """The file with spherical joints as revolute (urdfdom has no spherical) and ``fixed``."""
    text = text.replace(
        'type="spherical">',
        'type="revolute">\n    <limit lower="-1" upper="1" effort="1" velocity="1"/>',
    )
    for name in fixed:
        text = text.replace(
            f'<joint name="{name}" type="revolute">', f'<joint name="{name}" type="fixed">'
        )
    return text


def renamed(joint_name: str) -> str:
    """Pinocchio's parser names the free flyer ``root_joint``; the loader ``root``."""
    return {"root_joint": "root"}.get(joint_name, joint_name)


@pytest.mark.parametrize(
    "fixed",
    [(), ("elbow_left", "elbow_right", "ankle_left", "ankle_right")],
    ids=["moving", "fixed_merge"],
)
def test_model_equals_pinocchio_urdf_parser(every_urdf, tmp_path, fixed):
    for source in every_urdf:
        text = as_urdfdom(source.read_text(), fixed)
        path = tmp_path / source.name
        path.write_text(text)
        ref = pin.buildModelFromXML(text, pin.JointModelFreeFlyer())
        occupant = load_occupant(path)
        mine = occupant.model
        assert occupant.fixed_joints == frozenset(fixed)
        assert (mine.njoints, mine.nq, mine.nv) == (ref.njoints, ref.nq, ref.nv)
        for j in range(1, ref.njoints):
            name = renamed(ref.names[j])
            k = mine.getJointId(name)
            where = f"{source.name}: {name}"
            assert k < mine.njoints, where
            assert mine.names[mine.parents[k]] == renamed(ref.names[ref.parents[j]]), where
            np.testing.assert_allclose(
                mine.jointPlacements[k].homogeneous,
                ref.jointPlacements[j].homogeneous,
                rtol=0,
                atol=PIN_TOL,
                err_msg=where,
            )
            a, b = mine.inertias[k], ref.inertias[j]
            assert a.mass == pytest.approx(b.mass, rel=0, abs=PIN_TOL), where
            np.testing.assert_allclose(a.lever, b.lever, rtol=0, atol=PIN_TOL, err_msg=where)
            np.testing.assert_allclose(a.inertia, b.inertia, rtol=0, atol=PIN_TOL, err_msg=where)
            if ref.joints[j].nv == 1:
                axis = np.zeros(3)
                axis["XYZ".index(ref.joints[j].shortname()[-1])] = 1.0
                np.testing.assert_array_equal(mine.joints[k].extract().axis, axis)


def test_loading_imports_neither_yourdfpy_nor_trimesh():
    code = (
        "import sys\nfrom rearimpact.model.occupant import load_occupant\n"
        f"load_occupant({str(URDF_50M)!r})\n"
        "print(sorted(m for m in ('yourdfpy', 'trimesh') if m in sys.modules))"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "[]"


def test_1500_link_fixed_chain_loads(tmp_path):
    """A long fixed chain is built without recursion (it raised RecursionError)."""
    n = 1500
    body = "".join(link(f"l{i}") for i in range(n))
    body += "".join(
        joint(f"j{i}", f"l{i}", f"l{i + 1}", type="fixed", xyz="0 0 0.001") for i in range(n - 1)
    )
    occupant = load_occupant(write_urdf(tmp_path, body, "chain"))
    assert (occupant.model.njoints, occupant.model.nv) == (2, 6)
    assert occupant.mass == pytest.approx(n * 1.0, rel=1e-12)
    assert occupant.link_placement[f"l{n - 1}"][2, 3] == pytest.approx((n - 1) * 0.001, rel=1e-12)
    assert len(occupant.fixed_joints) == n - 1


# --- refusals: one line naming the file, the element and the value ---------------------

TEXT_50M = URDF_50M.read_text()


def first(pattern: str, replacement: str, text: str = TEXT_50M) -> str:
    edited, count = re.subn(pattern, replacement, text, count=1, flags=re.S)
    assert count == 1, pattern
    return edited


BAD_50M = {
    "nan_joint_origin": (
        first(r'(<joint name="lumbar".*?<origin xyz=")[^"]*', r"\1nan 0 0.1"),
        "joint 'lumbar' <origin> xyz: 'nan 0 0.1'; allowed: 3 finite numbers in [-10, 10] [m]",
    ),
    "inf_joint_origin": (
        first(r'(<joint name="knee_left".*?<origin xyz=")[^"]*', r"\g<1>0 inf 0"),
        "joint 'knee_left' <origin> xyz: '0 inf 0'",
    ),
    "nan_inertia": (
        first(r'(<link name="head">.*?ixx=")[^"]*', r"\1nan"),
        "link 'head' <inertial> <inertia> ixx: 'nan'; allowed: 1 finite number in "
        "[-1000, 1000] [kg m^2]",
    ),
    "inf_inertial_origin": (
        first(r'(<link name="chest">.*?<inertial>\s*<origin xyz=")[^"]*', r"\g<1>0 0 inf"),
        "link 'chest' <inertial> <origin> xyz: '0 0 inf'",
    ),
    "nan_inertial_rpy": (
        first(
            r'(<link name="chest">.*?<inertial>\s*<origin xyz="[^"]*" rpy=")[^"]*', r"\g<1>0 nan 0"
        ),
        "link 'chest' <inertial> <origin> rpy: '0 nan 0'",
    ),
    "nan_collision_origin": (
        first(r'(<collision name="head_back">\s*<origin xyz=")[^"]*', r"\g<1>nan 0 0"),
        "collision 'head_back' of link 'head' <origin> xyz: 'nan 0 0'",
    ),
    "400_digit_mass": (
        first(r'(<link name="neck">.*?<mass value=")[^"]*', r"\g<1>" + "9" * 400),
        "link 'neck' <inertial> <mass> value: '99999",
    ),
    "joint_rpy": (
        first(r'(<joint name="thoracic".*?<origin xyz="[^"]*" rpy=")[^"]*', r"\g<1>0 0.2 0"),
        "joint 'thoracic' <origin> rpy: '0 0.2 0'; only \"0 0 0\" is allowed",
    ),
    "mesh_visual": (
        first(
            r'(<link name="head">.*?<visual>.*?<geometry>).*?(</geometry>)',
            r'\1<mesh filename="head.stl"/>\2',
        ),
        "link 'head' visual 1: geometry = 'mesh'; allowed: a primitive: box, cylinder, sphere",
    ),
    "100_m_sphere": (
        first(r'(<collision name="head_back">.*?<sphere radius=")[^"]*', r"\g<1>100"),
        "collision 'head_back' (link 'head') radius = 100.0; allowed: a number in (0, 0.5] [m]",
    ),
    "0.6_m_sphere": (
        first(r'(<collision name="buttock_left">.*?<sphere radius=")[^"]*', r"\g<1>0.6"),
        "collision 'buttock_left' (link 'pelvis') radius = 0.6; allowed: a number in (0, 0.5] [m]",
    ),
    "empty_robot": (
        '<?xml version="1.0"?>\n<robot name="empty"/>\n',
        "<robot> has no <link>; an occupant needs at least one",
    ),
    "not_robot_root": (
        TEXT_50M.replace("<robot name", "<model name").replace("</robot>", "</model>"),
        "root element = 'model'; allowed: 'robot' (a URDF's root is <robot>)",
    ),
    "doctype_entity": (
        TEXT_50M.replace(
            '<robot name="occupant_50m">',
            '<!DOCTYPE robot [<!ENTITY m "1.0">]>\n<robot name="occupant_50m">',
        ),
        "allowed: a URDF without one (entities are refused)",
    ),
    "two_inertials": (
        first(r'(<link name="neck">.*?)(<inertial>.*?</inertial>)', r"\1\2\2"),
        "link 'neck': 2 <inertial> elements; at most one is allowed",
    ),
    "joint_without_child": (
        first(r'(<joint name="upper_neck".*?)<child link="head" />', r"\1"),
        "joint 'upper_neck': no <child link=...>",
    ),
    "missing_izz": (
        first(r'(<link name="neck">.*?)izz="[^"]*"', r"\1"),
        "link 'neck' <inertial> <inertia> izz: missing",
    ),
}


def test_bad_50m_cases_really_edit_the_file():
    for text, _ in BAD_50M.values():
        assert text != TEXT_50M


@pytest.mark.parametrize("case", BAD_50M)
def test_bad_urdf_is_refused_on_one_line_naming_file_and_element(tmp_path, case):
    text, expected = BAD_50M[case]
    path = tmp_path / f"{case}.urdf"
    path.write_text(text)
    with pytest.raises(ModelError) as info:
        load_occupant(path)
    message = str(info.value)
    assert message.startswith(f"{path}: "), message
    assert "\n" not in message
    assert expected in message


def test_scale_from_touches_only_what_the_model_reads(tmp_path):
    """Elements the reader ignores (here a simulator block) are copied, not scaled or parsed.

    Before, every ``<origin>`` and ``<sphere>`` anywhere was scaled, so this file raised a
    ValueError (``float('a')``) from ``rearimpact scale --from``.
    """
    extra = '<gazebo><origin xyz="a b c"/><sphere/></gazebo>'
    source = tmp_path / "with_gazebo.urdf"
    source.write_text(TEXT_50M.replace("</robot>", f"{extra}\n</robot>"))
    text, factors = scale_urdf(source, 1.9, 95.0)
    assert extra in text
    assert factors.length != 1.0
