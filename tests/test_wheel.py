"""The wheel works on its own: built from the sources, installed outside the checkout.

The slow test builds the wheel, installs it with no dependencies into a fresh virtual
environment whose only other packages are this interpreter's installed dependencies
(listed by a ``.pth`` file, so nothing is downloaded), and runs the shipped scenarios by
name from a folder that is not the checkout. ``.ci/run`` does the same with a clean
``pip install`` of the wheel and its dependencies.
"""

from __future__ import annotations

import os
import re
import shutil
import site
import subprocess
import sys
import venv
import zipfile
from pathlib import Path

import numpy as np
import pytest

import rearimpact
from rearimpact.shipped import FOLDERS, scenario_file, shipped, shipped_scenarios

ROOT = Path(__file__).resolve().parents[1]
COPIED = shutil.ignore_patterns(
    ".git",
    "build",
    "dist",
    "out",
    "*.egg-info",
    "__pycache__",
    ".ci-venv",
    ".isomme-venv",
    ".ruff_cache",
    ".pytest_cache",
    "site",
)


def build_wheel(dest: Path) -> Path:
    """Build the wheel from a copy of the sources (the build writes into its tree)."""
    source = dest / "source"
    shutil.copytree(ROOT, source, ignore=COPIED)
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "--quiet",
            "-w",
            str(dest),
            str(source),
        ],
        check=True,
        timeout=600,
    )
    (wheel,) = dest.glob("rearimpact-*.whl")
    return wheel


def dependency_paths() -> list[str]:
    """Return ``.pth`` lines giving this interpreter's packages, without rearimpact itself.

    The site directories, then the import lines of their own ``.pth`` files (Pinocchio's
    cmeel prefix is one), except an editable install of rearimpact.
    """
    lines = []
    for folder in site.getsitepackages():
        lines.append(folder)
        for pth in sorted(Path(folder).glob("*.pth")):
            if "rearimpact" in pth.name:
                continue
            lines += [line for line in pth.read_text().splitlines() if line.startswith("import ")]
    return lines


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> Path:
    """A fresh venv holding the built wheel; returns its ``bin`` folder."""
    tmp = tmp_path_factory.mktemp("wheel")
    wheel = build_wheel(tmp)
    env = tmp / "venv"
    venv.create(env, with_pip=False)
    purelib = subprocess.run(
        [env / "bin" / "python", "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout.strip()
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "--python",
            str(env / "bin" / "python"),
            "install",
            "--no-deps",
            "--no-index",
            "--quiet",
            str(wheel),
        ],
        check=True,
        timeout=600,
    )
    # After the install: pip would otherwise find this interpreter's own (non-editable)
    # rearimpact through the .pth and skip the wheel. The venv's site-packages comes
    # before the .pth's folders on sys.path, so the wheel's copy is the one imported.
    Path(purelib, "dependencies.pth").write_text("\n".join(dependency_paths()) + "\n")
    return env / "bin"


def run_in(folder: Path, *command: str | Path) -> subprocess.CompletedProcess:
    """Run ``command`` in ``folder`` with no PYTHONPATH (so the checkout is not seen)."""
    environ = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    return subprocess.run(
        [str(c) for c in command],
        cwd=folder,
        env=environ,
        capture_output=True,
        text=True,
        timeout=900,
    )


def test_the_wheel_carries_every_shipped_folder_file_for_file(tmp_path):
    wheel = build_wheel(tmp_path)
    names = set(zipfile.ZipFile(wheel).namelist())
    for folder in FOLDERS:
        source = ROOT / folder
        expected = {
            f"rearimpact/_shipped/{p.relative_to(ROOT)}"
            for p in source.rglob("*")
            if p.is_file() and "__pycache__" not in p.parts
        }
        assert expected, folder
        assert expected <= names, sorted(expected - names)
    assert "rearimpact/data/joints_calibrated.toml" in names


@pytest.mark.slow
def test_installed_wheel_runs_shipped_scenarios_by_name_from_another_folder(installed, tmp_path):
    where = run_in(
        tmp_path,
        installed / "python",
        "-c",
        "import rearimpact.shipped as s; print(s.shipped('scenarios'))",
    )
    assert where.returncode == 0, where.stderr
    assert "site-packages/rearimpact/_shipped/scenarios" in where.stdout, where.stdout
    assert str(ROOT) not in where.stdout

    listing = run_in(tmp_path, installed / "rearimpact", "scenarios")
    assert listing.returncode == 0, listing.stderr
    assert "viano_22deg" in listing.stdout and "paper_unknowns" in listing.stdout

    copied = run_in(tmp_path, installed / "rearimpact", "scenarios", "--copy", "mine")
    assert copied.returncode == 0, copied.stderr
    assert (tmp_path / "mine" / "bases" / "huang1998.toml").is_file()

    channels = run_in(tmp_path, installed / "rearimpact", "channels", "mine/euroncap_low.toml")
    assert channels.returncode == 0, channels.stderr
    assert "head_chest_rotation_deg" in channels.stdout

    run = run_in(tmp_path, installed / "rearimpact", "run", "viano_22deg", "--out", "o")
    assert run.returncode == 0, run.stderr
    for name in ("result.npz", "channels.csv", "criteria.json"):
        assert (tmp_path / "o" / name).is_file(), name

    validate = run_in(
        tmp_path, installed / "rearimpact", "validate", "--duration", "0.02", "--out", "v"
    )
    assert validate.returncode == 0, validate.stderr
    assert (tmp_path / "v" / "summary.md").is_file()


@pytest.mark.slow
def test_installed_wheel_runs_its_compiled_kernels_with_the_doubles_of_numba_jit(
    installed, tmp_path
):
    """The wheel's kernels compiled ahead of time are used (numba is not even imported)
    and give every array of a run bit for bit as numba's JIT does in the checkout."""
    scenario = tmp_path / "short.toml"
    scenario.write_text(
        f"base = {str(ROOT / 'scenarios' / 'viano_22deg.toml')!r}\nname = 'short'\n"
        "[simulation]\nduration = 0.06\nsettle_time = 0.05\n"
    )
    probe = (
        "import sys\nfrom rearimpact.cli import main\n"
        "from rearimpact.forces.compiled_kernels import compiled_module\n"
        f"main(['run', {str(scenario)!r}, '--out', sys.argv[1]])\n"
        "print(compiled_module() is not None, 'numba' in sys.modules)"
    )
    wheel = run_in(tmp_path, installed / "python", "-c", probe, "wheel")
    assert wheel.returncode == 0, wheel.stderr
    assert wheel.stdout.splitlines()[-1] == "True False", wheel.stdout
    environ = dict(os.environ, PYTHONPATH=str(ROOT), REARIMPACT_JIT="1")
    checkout = subprocess.run(
        [sys.executable, "-c", probe, "checkout"],
        cwd=tmp_path,
        env=environ,
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert checkout.returncode == 0, checkout.stderr
    assert checkout.stdout.splitlines()[-1] == "False True", checkout.stdout
    with (
        np.load(tmp_path / "wheel" / "result.npz", allow_pickle=True) as a,
        np.load(tmp_path / "checkout" / "result.npz", allow_pickle=True) as b,
    ):
        assert a.files == b.files
        arrays = [k for k in a.files if k != "metadata"]  # which holds the paths
        assert len(arrays) > 10
        assert [k for k in arrays if not np.array_equal(a[k], b[k])] == []
    for name in ("channels.csv", "criteria.json"):
        assert (tmp_path / "wheel" / name).read_bytes() == (
            tmp_path / "checkout" / name
        ).read_bytes()


@pytest.mark.slow
def test_installed_wheel_runs_the_example_of_help_rearimpact(installed, tmp_path):
    example = [
        line.strip() for line in rearimpact.__doc__.split("::", 1)[1].split("\n\n")[1].splitlines()
    ]
    assert example[0].startswith("scenario = rearimpact.load_scenario(")
    code = "\n".join(["import rearimpact", *example[:-1], f"print({example[-1]})"])
    done = run_in(tmp_path, installed / "python", "-c", code)
    assert done.returncode == 0, done.stderr
    nic = re.fullmatch(
        r"CriterionValue\(name='NIC', value=([0-9.e+-]+), unit='m²/s²', .*\)",
        done.stdout.strip().splitlines()[-1],
    )
    assert nic and float(nic[1]) > 1.0, done.stdout  # a real run's NIC [m²/s²], not zero
    assert (tmp_path / "out" / "viano_22deg" / "result.npz").is_file()


def test_a_scenario_is_found_by_name_and_a_path_is_kept_as_given(tmp_path):
    assert scenario_file("viano_22deg") == shipped("scenarios") / "viano_22deg.toml"
    assert scenario_file("dv_4.2.toml") == shipped("scenarios") / "dv_4.2.toml"
    missing = tmp_path / "viano_22deg"
    assert scenario_file(missing) == missing  # a path: the reader names it when missing
    with pytest.raises(
        rearimpact.ScenarioError,
        match="no shipped scenario of that name; allowed: a scenario file or one of dv_4.2, ",
    ):
        scenario_file("viano_23deg")


def test_every_shipped_scenario_loads_by_name():
    for name in shipped_scenarios():
        assert rearimpact.load_scenario(name).path == shipped("scenarios") / f"{name}.toml"


def test_copied_scenarios_name_no_file_outside_their_folder(tmp_path):
    from rearimpact.shipped import copy_scenarios

    written = copy_scenarios(tmp_path / "mine")
    assert {p.name for p in written} >= {"viano_22deg.toml", "huang1998.toml", "README.md"}
    for path in (tmp_path / "mine").glob("*.toml"):
        scenario = rearimpact.load_scenario(path)
        assert scenario.occupant == shipped("urdf") / "occupant_50m.urdf"
        assert scenario.path.is_relative_to(tmp_path)
    with pytest.raises(rearimpact.RearImpactError, match="mine: exists; allowed: a folder"):
        copy_scenarios(tmp_path / "mine", "--copy")


def test_a_scenario_without_occupant_gets_the_50th_male(tmp_path):
    path = tmp_path / "bare.toml"
    path.write_text('[pulse]\nshape = "half_sine"\ndelta_v = 4.2\nduration = 0.1\n')
    scenario = rearimpact.load_scenario(path)
    assert scenario.occupant == shipped("urdf") / "occupant_50m.urdf"
    # the shipped file (checkout or installed copy) is the repository's 50th male
    assert scenario.occupant.read_bytes() == (ROOT / "urdf" / "occupant_50m.urdf").read_bytes()


def test_scenarios_command_lists_every_shipped_scenario_and_study(capsys):
    from rearimpact.cli import main
    from rearimpact.shipped import shipped_studies

    assert main(["scenarios"]) == 0
    listed = {
        line.split()[0] for line in capsys.readouterr().out.splitlines() if line.startswith("  ")
    }
    assert listed == {*shipped_scenarios(), *shipped_studies()}
    assert {"viano_22deg", "euroncap_medium", "paper_unknowns"} <= listed
