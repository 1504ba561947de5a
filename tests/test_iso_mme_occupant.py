"""ISO-MME export names the occupant actually simulated; an independent reader accepts it.

The dummy field (fine location 3, characters 11-12) of the occupant's channel codes and
the test-object text come from the result's ``occupant_description``: ``VH``, ``VF`` and
``VM`` (ISO/TS 13499 human models, 50th male, 5th female, 95th male) for the shipped
occupants, ``00`` (not defined) for a scaled one.

pyisomme 1.1.0 (PyPI) pins numpy 1.26, scipy 1.12 and matplotlib 3.7, which conflict with
this project's numpy 2 stack, so it cannot be a test dependency; installing it into a
throw-away virtual environment takes minutes, too slow for the suite. The reader test
runs when ``PYISOMME_PYTHON`` names a Python that has it (CI can build that environment
once: ``python -m venv v && v/bin/pip install pyisomme==1.1.0``).
"""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
from pathlib import Path

import pytest
from helpers.cli import SHORT, write
from helpers.results import synthetic

from rearimpact.cli import main
from rearimpact.engine.provenance import occupant_description
from rearimpact.io.iso_mme import read_iso_mme, write_iso_mme
from rearimpact.model.occupant import load_occupant
from rearimpact.model.scaling import write_scaled

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = {
    "occupant_50m": ("VH", "50th percentile human male multibody model"),
    "occupant_05f": ("VF", "5th percentile human female multibody model"),
    "occupant_95m": ("VM", "95th percentile human male multibody model"),
}


def _exported(tmp_path: Path, description: dict) -> tuple[set[str], str]:
    """Export a synthetic result that records ``description``; return dummy fields, text."""
    result = synthetic(duration=0.05)
    result = dataclasses.replace(
        result, metadata={**result.metadata, "occupant_description": description}
    )
    write_iso_mme(result, tmp_path / "iso")
    test = read_iso_mme(tmp_path / "iso")
    occupant = {
        code[10:12] for code in test.channels if code.startswith("11") and code[2:6] != "HERE"
    }
    return occupant, test.info["Name of test object 1"]


@pytest.mark.parametrize("name", SHIPPED)
def test_a_shipped_occupant_gets_its_human_model_code(name, tmp_path):
    description = occupant_description(load_occupant(ROOT / "urdf" / f"{name}.urdf"))
    fields, text = _exported(tmp_path, description)
    code, expected = SHIPPED[name]
    assert fields == {code}
    assert text == expected


def test_a_scaled_occupant_is_not_given_a_percentile(tmp_path):
    urdf, _ = write_scaled(tmp_path / "tall.urdf", 1.95, 90.0)
    description = occupant_description(load_occupant(urdf))
    fields, text = _exported(tmp_path, description)
    assert fields == {"00"}
    assert text.startswith("human multibody model, stature 1.95")
    assert "mass 90.0 kg (tall.urdf; no ISO/TS 13499 size code)" in text


def test_sled_and_head_restraint_keep_their_codes(tmp_path):
    description = occupant_description(load_occupant(ROOT / "urdf" / "occupant_05f.urdf"))
    result = synthetic(duration=0.05)
    result = dataclasses.replace(
        result, metadata={**result.metadata, "occupant_description": description}
    )
    write_iso_mme(result, tmp_path / "iso")
    codes = set(read_iso_mme(tmp_path / "iso").channels)
    assert {"10SLED000000ACX0", "11HERE000000FOR0"} <= codes


def test_a_run_records_its_occupant_and_exports_it(tmp_path, capsys):
    occupant = ROOT / "urdf" / "occupant_05f.urdf"
    text = SHORT.replace("\nduration = 0.02\n", "\nduration = 0.005\n").replace(
        "settle_time = 0.05", "settle_time = 0.0"
    )
    out = tmp_path / "out"
    assert (
        main(["run", str(write(tmp_path, text)), "--occupant", str(occupant), "--out", str(out)])
        == 0
    )
    assert main(["export", str(out), "--iso-mme", str(tmp_path / "iso")]) == 0
    test = read_iso_mme(tmp_path / "iso")
    assert test.info["Name of test object 1"] == SHIPPED["occupant_05f"][1]
    assert "11HEAD0000VFACX0" in test.channels


READER = """
import json, sys
from pyisomme import Isomme
iso = Isomme().read(sys.argv[1])
print(json.dumps([[c.code, str(c.unit), len(c.data)] for c in iso.channels]))
"""


@pytest.mark.skipif(
    not os.environ.get("PYISOMME_PYTHON"),
    reason="set PYISOMME_PYTHON to a Python with pyisomme 1.1.0 (docstring)",
)
def test_pyisomme_reads_the_export(tmp_path):
    result = synthetic(duration=0.3)
    write_iso_mme(result, tmp_path / "iso")
    proc = subprocess.run(
        [os.environ["PYISOMME_PYTHON"], "-c", READER, str(tmp_path / "iso")],
        capture_output=True,
        text=True,
        timeout=300,
        check=True,
    )
    channels = json.loads(proc.stdout.splitlines()[-1])
    ours = read_iso_mme(tmp_path / "iso").channels
    assert [c[0] for c in channels] == list(ours)
    assert all(n == len(result.time) for _, _, n in channels)
    # pyisomme writes units in its own notation (m/(s*s) as "m / s2", Nm as "N m")
    units = {"m/(s*s)": "m / s2", "N": "N", "Nm": "N m"}
    assert [u for _, u, _ in channels] == [units[c.unit] for c in ours.values()]
