"""Occupant URDF loader: round trip against the file, fixed/revolute joints, bad files.

Tolerances: 1e-12 where the loader only copies numbers from the file (inertial data,
origins, spheres: any difference is a bug, not round-off); 1e-12 for the fixed-joint merge
and the revolute rotation (a handful of floating-point operations on O(1) values);
1e-4 kg on the 78.2 kg total (15 masses written with 5 decimals, at most 15 x 0.5e-5 kg).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy
from helpers.models import joint, link, write_urdf

from rearimpact.exceptions import ModelError
from rearimpact.model.occupant import Occupant, load_occupant

URDF_DIR = Path(__file__).resolve().parents[1] / "urdf"
URDF_50M = URDF_DIR / "occupant_50m.urdf"
COPY = 1e-12  # [-] pure copies of the file's numbers
ROUND_OFF = 1e-12  # [-] a few floating-point operations on O(1) values
MASS_50M = 78.2  # [kg] Hybrid III 50th male, urdf/README.md
MASS_TOL = 1e-4  # [kg] 15 masses rounded to 5 decimals in the file
NV_50M = 36  # the paper's degrees of freedom relative to the sled: 6 + 8 x 3 + 6 x 1
NQ_NV = {"spherical": (4, 3), "revolute": (1, 1), "continuous": (1, 1)}


def parse(path: Path) -> yourdfpy.Robot:
    return yourdfpy.URDF.load(str(path), build_scene_graph=False, load_meshes=False).robot


def link_full(name, mass=1.0, inertia="0.01 0.01 0.01 0 0 0", extra=""):
    """A link whose inertia is given as 'ixx iyy izz ixy ixz iyz' (off-diagonals allowed)."""
    ixx, iyy, izz, ixy, ixz, iyz = inertia.split()
    return link(name, mass, ixx=ixx, iyy=iyy, izz=izz, ixy=ixy, ixz=ixz, iyz=iyz, extra=extra)


def sphere(name, xyz="0 0 0", radius=0.05):
    return f"""
    <collision name="{name}">
      <origin xyz="{xyz}" rpy="0 0 0"/>
      <geometry><sphere radius="{radius}"/></geometry>
    </collision>"""


def parallel_axis(mass: float, inertia: np.ndarray, offset: np.ndarray) -> np.ndarray:
    """Inertia about a point ``offset`` away from the CM (Steiner) [kg m^2]."""
    return inertia + mass * (offset @ offset * np.eye(3) - np.outer(offset, offset))


def rodrigues(axis: np.ndarray, angle: float) -> np.ndarray:
    k = axis / np.linalg.norm(axis)
    skew = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * skew + (1 - np.cos(angle)) * skew @ skew


def assert_valid_inertia(inertia: pin.Inertia, where: str) -> None:
    principal = np.linalg.eigvalsh(inertia.inertia)
    assert inertia.mass > 0.0, where
    assert np.allclose(inertia.inertia, inertia.inertia.T, rtol=0, atol=1e-15), where
    assert principal[0] > 0.0, f"{where}: principal moments {principal}"
    assert principal[0] + principal[1] >= principal[2] * (1 - 1e-9), f"{where}: {principal}"


@pytest.fixture(scope="module")
def occupant() -> Occupant:
    return load_occupant(URDF_50M)


@pytest.fixture(scope="module")
def robot() -> yourdfpy.Robot:
    return parse(URDF_50M)


# --- 1. round trip against occupant_50m.urdf -------------------------------------------


def test_every_link_inertial_is_copied(occupant, robot):
    assert len(robot.links) == 15
    joint_above = {j.child: j.name for j in robot.joints} | {occupant.root: "root"}
    for urdf_link in robot.links:
        jid = occupant.link_joint[urdf_link.name]
        inertia = occupant.model.inertias[jid]
        assert occupant.model.names[jid] == joint_above[urdf_link.name]
        assert inertia.mass == pytest.approx(urdf_link.inertial.mass, rel=COPY)
        np.testing.assert_allclose(
            inertia.lever,
            urdf_link.inertial.origin[:3, 3],
            rtol=0,
            atol=COPY,
            err_msg=urdf_link.name,
        )
        np.testing.assert_allclose(
            inertia.inertia,
            urdf_link.inertial.inertia,
            rtol=COPY,
            atol=COPY,
            err_msg=urdf_link.name,
        )


def test_joint_placements_and_parents_equal_the_file(occupant, robot):
    for urdf_joint in robot.joints:
        jid = occupant.model.getJointId(urdf_joint.name)
        assert jid < occupant.model.njoints, urdf_joint.name
        np.testing.assert_allclose(
            occupant.model.jointPlacements[jid].homogeneous,
            urdf_joint.origin,
            rtol=0,
            atol=COPY,
            err_msg=urdf_joint.name,
        )
        assert occupant.model.parents[jid] == occupant.link_joint[urdf_joint.parent]
        assert occupant.link_joint[urdf_joint.child] == jid


def test_joint_types_and_dimensions(occupant, robot):
    model = occupant.model
    root = model.joints[model.getJointId("root")]
    assert (root.shortname(), root.nq, root.nv) == ("JointModelFreeFlyer", 7, 6)
    assert occupant.root == "pelvis" and occupant.link_joint["pelvis"] == 1
    for urdf_joint in robot.joints:
        jm = model.joints[model.getJointId(urdf_joint.name)]
        assert (jm.nq, jm.nv) == NQ_NV[urdf_joint.type], urdf_joint.name
        if urdf_joint.type == "revolute":
            assert jm.shortname() == "JointModelRevoluteUnaligned"
            np.testing.assert_allclose(jm.extract().axis, urdf_joint.axis, rtol=0, atol=COPY)
        else:
            assert jm.shortname() == "JointModelSpherical"
    assert model.njoints == 1 + 1 + len(robot.joints)
    assert model.nv == NV_50M
    assert model.nq == 7 + 8 * 4 + 6


def test_total_mass(occupant, robot):
    assert occupant.mass == pytest.approx(MASS_50M, abs=MASS_TOL)
    assert occupant.mass == pytest.approx(sum(lk.inertial.mass for lk in robot.links), rel=COPY)


def test_frames_for_links_and_spheres(occupant, robot):
    model = occupant.model
    for urdf_link in robot.links:
        assert model.existFrame(urdf_link.name), urdf_link.name
        frame = model.frames[model.getFrameId(urdf_link.name)]
        assert frame.type == pin.FrameType.BODY
        assert frame.parentJoint == occupant.link_joint[urdf_link.name]
        for collision in urdf_link.collisions:
            name = f"{urdf_link.name}/{collision.name}"
            assert model.existFrame(name), name
            frame = model.frames[model.getFrameId(name)]
            assert frame.parentJoint == occupant.link_joint[urdf_link.name]
            np.testing.assert_allclose(
                frame.placement.translation, collision.origin[:3, 3], rtol=0, atol=COPY
            )


def test_spheres_equal_the_file(occupant, robot):
    expected = {(lk.name, c.name): c for lk in robot.links for c in lk.collisions}
    assert len(occupant.spheres) == len(expected) == 22
    for s in occupant.spheres:
        collision = expected.pop((s.link, s.name))
        assert s.joint_id == occupant.link_joint[s.link]
        np.testing.assert_allclose(s.center, collision.origin[:3, 3], rtol=0, atol=COPY)
        assert s.radius == pytest.approx(collision.geometry.sphere.radius, rel=COPY)
    assert not expected
    back = occupant.spheres_on(("head",))
    assert [s.name for s in back] == ["head_back", "head_back_upper"]


def test_spheres_are_in_file_order(occupant, robot):
    in_file = [(lk.name, c.name) for lk in robot.links for c in lk.collisions]
    assert [(s.link, s.name) for s in occupant.spheres] == in_file


# --- 2. fixed-joint merge and revolute axis ---------------------------------------------


def test_fixed_joint_merges_inertia_into_parent(tmp_path):
    m1, c1, d1 = 2.0, np.array([0.1, 0.0, 0.05]), np.array([0.02, 0.03, 0.04])
    m2, c2, d2 = 0.5, np.array([0.0, 0.02, -0.03]), np.array([0.004, 0.006, 0.005])
    offset = np.array([0.3, -0.1, 0.2])
    body = (
        link("a", mass=m1, com=" ".join(map(str, c1)), ixx=d1[0], iyy=d1[1], izz=d1[2])
        + link("b", mass=m2, com=" ".join(map(str, c2)), ixx=d2[0], iyy=d2[1], izz=d2[2])
        + joint("weld", "a", "b", type="fixed", xyz=" ".join(map(str, offset)))
    )
    occ = load_occupant(write_urdf(tmp_path, body))
    assert occ.model.njoints == 2 and occ.model.nv == 6
    assert occ.link_joint == {"a": 1, "b": 1}
    np.testing.assert_allclose(occ.link_placement["b"][:3, 3], offset, rtol=0, atol=COPY)

    mass = m1 + m2
    cm2 = offset + c2
    cm = (m1 * c1 + m2 * cm2) / mass
    inertia = parallel_axis(m1, np.diag(d1), c1 - cm) + parallel_axis(m2, np.diag(d2), cm2 - cm)
    merged = occ.model.inertias[1]
    assert merged.mass == pytest.approx(mass, rel=ROUND_OFF)
    assert occ.mass == pytest.approx(mass, rel=ROUND_OFF)
    np.testing.assert_allclose(merged.lever, cm, rtol=0, atol=ROUND_OFF)
    np.testing.assert_allclose(merged.inertia, inertia, rtol=0, atol=ROUND_OFF)
    assert abs(inertia[0, 1]) > 1e-3  # the offsets make the combined inertia non-diagonal
    frame = occ.model.frames[occ.model.getFrameId("b")]
    assert frame.parentJoint == 1
    np.testing.assert_allclose(frame.placement.translation, offset, rtol=0, atol=COPY)


@pytest.mark.parametrize("kind", ["revolute", "continuous"])
def test_revolute_rotates_about_normalised_axis(tmp_path, kind):
    origin = np.array([0.1, 0.2, 0.3])
    body = (
        link("a")
        + link("b", extra=sphere("tip", xyz="0.4 -0.1 0.2"))
        + joint("hinge", "a", "b", type=kind, xyz="0.1 0.2 0.3", axis="1 1 0")
    )
    occ = load_occupant(write_urdf(tmp_path, body), floating=False)
    model, data = occ.model, occ.model.createData()
    assert (model.nq, model.nv) == (1, 1)
    angle = 0.7  # [rad]
    pin.forwardKinematics(model, data, np.array([angle]))
    pin.updateFramePlacements(model, data)
    rotation = rodrigues(np.array([1.0, 1.0, 0.0]), angle)
    np.testing.assert_allclose(data.oMi[1].rotation, rotation, rtol=0, atol=ROUND_OFF)
    np.testing.assert_allclose(data.oMi[1].translation, origin, rtol=0, atol=ROUND_OFF)
    tip = data.oMf[model.getFrameId("b/tip")].translation
    np.testing.assert_allclose(tip, origin + rotation @ [0.4, -0.1, 0.2], rtol=0, atol=ROUND_OFF)
    axis = np.array([1.0, 1.0, 0.0]) / np.sqrt(2.0)
    np.testing.assert_allclose(rotation @ axis, axis, rtol=0, atol=ROUND_OFF)
    assert not np.allclose(rotation @ [1.0, -1.0, 0.0], [1.0, -1.0, 0.0], atol=0.1)


# --- 3. bad files ----------------------------------------------------------------------

CHAIN = link("a") + link("b")
BAD_CASES = {
    "prismatic": (CHAIN + joint("j", "a", "b", type="prismatic"), r"joint 'j'.*'prismatic'"),
    "planar": (CHAIN + joint("j", "a", "b", type="planar"), r"joint 'j'.*'planar'"),
    "no_inertial": (
        link("a") + '<link name="b"/>' + joint("j", "a", "b"),
        r"link 'b'.*no <inertial>",
    ),
    "no_mass": (
        link("a") + '<link name="b"><inertial><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0"'
        ' iyz="0"/></inertial></link>' + joint("j", "a", "b"),
        r"link 'b'.*no <inertial> mass",
    ),
    "root_no_inertial": ('<link name="a"/>', r"link 'a'.*no <inertial>"),
    "zero_mass": (
        link("a") + link("b", mass=0) + joint("j", "a", "b"),
        r"link 'b' mass = 0.0; allowed: a number in \(0, ",
    ),
    "negative_mass": (
        link("a") + link("b", mass=-1.5) + joint("j", "a", "b"),
        r"link 'b' mass = -1.5; allowed: a number in \(0, ",
    ),
    "negative_moment": (
        link("a") + link("b", ixx=-0.01) + joint("j", "a", "b"),
        r"link 'b'.*not positive definite",
    ),
    "zero_moment": (
        link("a") + link("b", ixx=0.0) + joint("j", "a", "b"),
        r"link 'b'.*not positive definite",
    ),
    "indefinite_off_diagonal": (
        link("a") + link_full("b", inertia="0.01 0.01 0.01 0.02 0 0") + joint("j", "a", "b"),
        r"link 'b'.*not positive definite",
    ),
    "triangle_inequality": (
        link("a") + link("b", ixx=1, iyy=1, izz=3) + joint("j", "a", "b"),
        r"link 'b'.*triangle inequality",
    ),
    "child_of_two_joints": (
        CHAIN + link("c") + joint("j1", "a", "c") + joint("j2", "b", "c"),
        r"link 'c'.*child of two joints.*'j1'.*'j2'",
    ),
    "detached_loop": (
        CHAIN + link("c") + joint("j1", "b", "c") + joint("j2", "c", "b"),
        r"\['b', 'c'\] are not connected to the root 'a'",
    ),
    "cycle_without_root": (
        CHAIN + joint("j1", "a", "b") + joint("j2", "b", "a"),
        r"cycle: no link is without a parent",
    ),
    "two_roots": (
        CHAIN + link("c") + joint("j", "a", "b"),
        r"more than one root.*\['a', 'c'\]",
    ),
    "duplicate_link": (
        CHAIN + link("b", mass=2.0) + joint("j", "a", "b"),
        r"duplicate link name = 'b'; allowed: a name no other link has",
    ),
    "duplicate_joint": (
        CHAIN + link("c") + joint("j", "a", "b") + joint("j", "b", "c"),
        r"duplicate joint name = 'j'; allowed: a name no other joint has",
    ),
    "unknown_link": (link("a") + joint("j", "a", "ghost"), r"joint 'j'.*unknown link 'ghost'"),
    "box_collision": (
        link(
            "a", extra='<collision name="slab"><geometry><box size="1 1 1"/></geometry></collision>'
        ),
        r"collision 'slab' of link 'a': geometry = 'box'; allowed: 'sphere'",
    ),
    "duplicate_collision": (
        link("a", extra=sphere("pad")) + link("b", extra=sphere("pad")) + joint("j", "a", "b"),
        r"duplicate collision names = \['pad'\]; allowed: a name no other",
    ),
    "unnamed_collision": (
        link("a", extra='<collision><geometry><sphere radius="0.1"/></geometry></collision>'),
        r"collision of link 'a' has no name",
    ),
    "zero_radius": (
        link("a", extra=sphere("pad", radius=0.0)),
        r"collision 'pad' \(link 'a'\) radius = 0.0; allowed",
    ),
    "zero_axis": (CHAIN + joint("j", "a", "b", axis="0 0 0"), r"joint 'j'.*axis"),
}


def assert_model_error(path: Path, fragment: str) -> None:
    with pytest.raises(ModelError, match=fragment) as info:
        load_occupant(path)
    assert str(path) in str(info.value)


@pytest.mark.parametrize("case", list(BAD_CASES))
def test_bad_urdf_raises_model_error(tmp_path, case):
    body, fragment = BAD_CASES[case]
    assert_model_error(write_urdf(tmp_path, body, name=case), fragment)


def test_missing_file(tmp_path):
    assert_model_error(tmp_path / "absent.urdf", r"not found")


def test_not_xml(tmp_path):
    path = tmp_path / "garbage.urdf"
    path.write_text("this is not XML\n")
    assert_model_error(path, r"cannot parse URDF")


def _valid_text(tmp_path: Path) -> str:
    return write_urdf(tmp_path, CHAIN + joint("j", "a", "b"), name="valid").read_text()


@pytest.mark.parametrize(
    "edit",
    [
        pytest.param(lambda text: text.replace("</robot>", ""), id="missing_end_tag"),
        pytest.param(lambda text: text.replace("</robot>", "</robto>"), id="mismatched_end_tag"),
    ],
)
def test_malformed_xml(tmp_path, edit):
    path = tmp_path / "malformed.urdf"
    path.write_text(edit(_valid_text(tmp_path)))
    assert_model_error(path, r"cannot parse URDF")


def test_unedited_text_of_malformed_cases_loads(tmp_path):
    path = tmp_path / "wellformed.urdf"
    path.write_text(_valid_text(tmp_path))
    assert load_occupant(path).mass == pytest.approx(2.0, rel=ROUND_OFF)


# --- 4. joint_id lookup --------------------------------------------------------------


def test_joint_id_unknown_link_lists_the_links(occupant, robot):
    with pytest.raises(ModelError, match=r"the headrest contact.*'no_such_link'") as info:
        occupant.joint_id("no_such_link", "the headrest contact")
    message = str(info.value)
    assert str(URDF_50M) in message
    for urdf_link in robot.links:
        assert f"'{urdf_link.name}'" in message
    assert occupant.joint_id("head", "the headrest contact") == occupant.model.getJointId(
        "upper_neck"
    )


# --- 5. every shipped URDF -------------------------------------------------------------


@pytest.mark.parametrize("path", sorted(URDF_DIR.glob("*.urdf")), ids=lambda p: p.name)
def test_every_shipped_urdf_loads(path):
    occ = load_occupant(path)
    assert occ.mass > 0.0
    assert occ.model.nv >= 6
    for jid in range(1, occ.model.njoints):
        assert_valid_inertia(occ.model.inertias[jid], f"{path.name}: {occ.model.names[jid]}")
    assert len(occ.spheres) > 0


def test_shipped_urdf_glob_is_not_empty():
    assert URDF_50M in set(URDF_DIR.glob("*.urdf"))
