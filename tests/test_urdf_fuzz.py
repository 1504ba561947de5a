"""Property: any mutation of a URDF loads into a valid model or is refused on one line.

Seeds: the shipped ``urdf/*.urdf`` and the small files of ``tests/corpus/urdf/`` (valid
ones and already-mutated ones). A mutation deletes or duplicates an element, sets an
attribute to garbage (NaN, infinities, huge, negative, empty, 400 digits, random text),
renames a tag, or truncates the text. ``load_occupant`` must return a valid model (finite,
positive masses and inertias, finite placements, spheres within the allowed radii) or raise
a :class:`RearImpactError` whose message is one line starting with the file. No simulation
runs inside the property; one CLI check runs ``rearimpact run`` on a few mutated files.
"""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest
from helpers.cli import SHORT
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from lxml import etree

from rearimpact.exceptions import RearImpactError
from rearimpact.model.occupant import MAX_SPHERE_RADIUS, Occupant, load_occupant

ROOT = Path(__file__).resolve().parents[1]
SEEDS = sorted((ROOT / "urdf").glob("*.urdf")) + sorted((ROOT / "tests/corpus/urdf").glob("*.urdf"))
SEED_TEXT = {path.name: path.read_bytes() for path in SEEDS}
GARBAGE = (
    "",
    " ",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "-1",
    "0",
    "-0",
    "1e308",
    "-1e308",
    "9" * 400,
    "1e-320",
    "abc",
    "1 2",
    "0 0 0 0",
    "0.6",
    "0 nan 0",
    "0 0 1e999",
    "0x10",
    "1,5",
    "é",
    "a\nb",
)
TAGS = (
    "robot",
    "link",
    "joint",
    "inertial",
    "origin",
    "mass",
    "inertia",
    "collision",
    "visual",
    "geometry",
    "sphere",
    "box",
    "cylinder",
    "mesh",
    "material",
    "color",
    "parent",
    "child",
    "axis",
    "limit",
    "foo",
)
ATTRIBUTES = (
    "name",
    "type",
    "link",
    "xyz",
    "rpy",
    "value",
    "ixx",
    "iyy",
    "izz",
    "ixy",
    "radius",
    "size",
    "length",
    "rgba",
)
VALUE = st.one_of(
    st.sampled_from(GARBAGE), st.text(st.characters(blacklist_categories=("Cs", "Cc")), max_size=12)
)
INDEX = st.integers(0, 10**6)
MUTATION = st.one_of(
    st.tuples(st.just("delete"), INDEX),
    st.tuples(st.just("duplicate"), INDEX),
    st.tuples(st.just("attribute"), INDEX, st.sampled_from(ATTRIBUTES), st.booleans(), VALUE),
    st.tuples(st.just("tag"), INDEX, st.sampled_from(TAGS)),
    st.tuples(st.just("truncate"), st.floats(0.0, 1.0)),
)


def mutate(seed: bytes, mutations: list[tuple]) -> bytes:
    """Apply ``mutations`` to the seed's elements (a truncation to the text)."""
    try:
        tree = etree.ElementTree(etree.fromstring(seed))
    except etree.XMLSyntaxError:
        tree = None
    text = seed
    for mutation in mutations:
        kind = mutation[0]
        if kind == "truncate" or tree is None:
            if kind == "truncate":
                text = text[: int(len(text) * mutation[1])]
            tree = None
            continue
        elements = [e for e in tree.getroot().iter() if isinstance(e.tag, str)]
        element = elements[mutation[1] % len(elements)]
        is_root = element is tree.getroot()
        if kind == "delete" and not is_root:
            element.getparent().remove(element)
        elif kind == "duplicate" and not is_root:
            element.addnext(etree.fromstring(etree.tostring(element)))
        elif kind == "attribute":
            _, _, key, existing, value = mutation
            keys = list(element.attrib)
            element.set(keys[mutation[1] % len(keys)] if existing and keys else key, value)
        elif kind == "tag":
            element.tag = mutation[2]
        text = etree.tostring(tree)
    return text


def assert_valid(occupant: Occupant) -> None:
    model = occupant.model
    for j in range(1, model.njoints):
        inertia = model.inertias[j]
        assert np.isfinite(inertia.mass) and inertia.mass > 0.0, model.names[j]
        assert np.all(np.isfinite(inertia.lever)), model.names[j]
        assert np.linalg.eigvalsh(inertia.inertia)[0] > 0.0, model.names[j]
        assert np.all(np.isfinite(model.jointPlacements[j].homogeneous)), model.names[j]
    for sphere in occupant.spheres:
        assert 0.0 < sphere.radius <= MAX_SPHERE_RADIUS and np.all(np.isfinite(sphere.center))
    for shape in occupant.visuals:
        assert np.all(np.isfinite(shape.placement)) and min(shape.size) > 0.0


def assert_one_line_refusal(path: Path, error: RearImpactError) -> None:
    message = str(error)
    assert message.startswith(f"{path}: "), message
    assert "\n" not in message and "\r" not in message, message


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("fuzz")


def test_seeds_include_the_shipped_files_and_the_corpus():
    assert {"occupant_50m.urdf", "small_chain.urdf", "truncated.urdf"} <= set(SEED_TEXT)


@settings(
    max_examples=150, deadline=None, database=None, suppress_health_check=[HealthCheck.too_slow]
)
@given(
    seed=st.sampled_from(sorted(SEED_TEXT)), mutations=st.lists(MUTATION, min_size=1, max_size=3)
)
def test_mutated_urdf_loads_or_is_refused_on_one_line(folder, seed, mutations):
    path = folder / "mutated.urdf"
    path.write_bytes(mutate(SEED_TEXT[seed], mutations))
    try:
        occupant = load_occupant(path)
    except RearImpactError as error:
        assert_one_line_refusal(path, error)
    else:
        assert_valid(occupant)


FIVE_MS = SHORT.replace("duration = 0.02", "duration = 0.005").replace(
    "settle_time = 0.05", "settle_time = 0.0"
)
SEED_50M = SEED_TEXT["occupant_50m.urdf"]


def index_of(tag: str, seed: bytes = SEED_50M) -> int:
    """Index (as :func:`mutate` counts) of the first ``tag`` element of ``seed``."""
    elements = [e for e in etree.fromstring(seed).iter() if isinstance(e.tag, str)]
    return next(i for i, e in enumerate(elements) if e.tag == tag)


CLI_MUTATIONS = {
    "nan_mass": [("attribute", index_of("mass"), "value", False, "nan")],
    "deleted_joint": [("delete", index_of("joint"))],
    "huge_sphere": [("attribute", index_of("sphere"), "radius", False, "1e308")],
    "truncated": [("truncate", 0.6)],
    "renamed_robot": [("attribute", 0, "name", True, "mutated")],
}


def test_cli_run_on_mutated_urdfs_exits_0_or_2_without_traceback(tmp_path):
    scenario = tmp_path / "five_ms.toml"
    scenario.write_text(FIVE_MS)
    statuses = {}
    for name, mutations in CLI_MUTATIONS.items():
        urdf, out = tmp_path / f"{name}.urdf", tmp_path / f"out_{name}"
        urdf.write_bytes(mutate(SEED_50M, mutations))
        proc = subprocess.run(
            ["rearimpact", "run", str(scenario), "--occupant", str(urdf), "--out", str(out)],
            capture_output=True,
            text=True,
            timeout=300,
        )
        statuses[name] = proc.returncode
        assert proc.returncode in (0, 2), (name, proc.stderr)
        assert "Traceback" not in proc.stderr + proc.stdout, name
        written = sorted(p.name for p in out.iterdir()) if out.exists() else []
        if proc.returncode == 2:
            assert len(proc.stderr.splitlines()) == 1, (name, proc.stderr)
            assert written == [], (name, written)
        else:
            assert "result.npz" in written, (name, written)
    assert statuses == {
        "nan_mass": 2,
        "deleted_joint": 2,
        "huge_sphere": 2,
        "truncated": 2,
        "renamed_robot": 0,
    }
