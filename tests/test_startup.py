"""Start-up: the package and the command line import no heavy module before it is needed.

Each check runs a fresh interpreter and lists the heavy modules it ended up importing.
"""

from __future__ import annotations

import importlib.metadata
import subprocess
import sys
from pathlib import Path

import pytest
from helpers.imports import imported_after

import rearimpact


def test_import_rearimpact_loads_no_heavy_module():
    assert imported_after("import rearimpact") == []


@pytest.mark.parametrize(
    "argv",
    [
        ["--help"],
        ["run", "--help"],
        ["sweep", "--help"],
        [],
        ["run", "no/such/scenario.toml"],
        ["calibrate", "--fit", "bogus"],
        ["reproduce", "--workers", "0"],
    ],
)
def test_cli_help_and_argument_errors_load_no_heavy_module(argv):
    code = (
        "from rearimpact.cli import main\n"
        f"try:\n    main({argv!r})\nexcept SystemExit as exc:\n    assert exc.code in (0, 2)\n"
        "else:\n    raise AssertionError('no SystemExit')"
    )
    assert imported_after(code) == []


def test_simulation_module_defers_the_urdf_filter_and_plot_libraries():
    """yourdfpy (trimesh), scipy.signal/stats/optimize and matplotlib load when used."""
    code = "import rearimpact.engine.simulation"
    probe = (
        f"import sys\n{code}\nprint(','.join(m for m in ('yourdfpy', 'trimesh', "
        "'scipy.signal', 'scipy.stats', 'scipy.optimize', 'matplotlib', 'meshcat', "
        "'tqdm') if m in sys.modules))"
    )
    proc = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == ""


def test_version_comes_from_the_package_metadata():
    assert rearimpact.__version__ == importlib.metadata.version("rearimpact")


def test_public_names_load_on_first_use():
    import rearimpact.config.scenario
    import rearimpact.engine.simulation
    import rearimpact.model.occupant
    import rearimpact.results.result

    assert rearimpact.simulate is rearimpact.engine.simulation.simulate
    assert rearimpact.build is rearimpact.engine.simulation.build
    assert rearimpact.load_scenario is rearimpact.config.scenario.load_scenario
    assert rearimpact.Scenario is rearimpact.config.scenario.Scenario
    assert rearimpact.Result is rearimpact.results.result.Result
    assert rearimpact.load_occupant is rearimpact.model.occupant.load_occupant
    assert set(rearimpact.__all__) <= set(dir(rearimpact))
    with pytest.raises(AttributeError, match="has no attribute 'no_such_name'"):
        rearimpact.no_such_name  # noqa: B018


def test_what_an_extender_needs_is_exported():
    from rearimpact.analysis.injury import injury_criteria
    from rearimpact.engine.simulation import Simulation
    from rearimpact.forces.base import BodyKinematics, Contribution, ForceElement
    from rearimpact.model.seat import SeatSpec

    assert rearimpact.ForceElement is ForceElement
    assert rearimpact.Contribution is Contribution
    assert rearimpact.BodyKinematics is BodyKinematics
    assert rearimpact.Simulation is Simulation
    assert rearimpact.SeatSpec is SeatSpec
    assert rearimpact.injury_criteria is injury_criteria
    for name in rearimpact.__all__:
        getattr(rearimpact, name)


def test_submodules_load_on_attribute_access_as_when_imported_eagerly():
    code = "import rearimpact\nassert callable(rearimpact.analysis.filters.cfc_filter)"
    assert "scipy" not in imported_after(code)


def test_run_loads_no_study_plot_or_viewer_library(tmp_path):
    """``rearimpact run`` (a 10 ms run, outputs written) imports none of the libraries
    that only studies (Dask, SALib, chaospy), plots (matplotlib) or the viewer (meshcat)
    need; each costs a run from 0.1 to over 1 s of start-up."""
    scenario = tmp_path / "short.toml"
    scenario.write_text(
        f"base = {str(Path(rearimpact.__file__).parents[1] / 'scenarios/viano_22deg.toml')!r}\n"
        'name = "short"\n[simulation]\nduration = 0.01\nsettle_time = 0.0\n'
        "output_interval = 1e-3\n"
    )
    code = (
        "from rearimpact.cli import main\n"
        f"assert main(['run', {str(scenario)!r}, '--out', {str(tmp_path / 'out')!r}]) "
        "in (0, None)"
    )
    later = ("dask", "distributed", "SALib", "chaospy", "matplotlib", "meshcat")
    probe = f"import sys\n{code}\nprint(','.join(m for m in {later!r} if m in sys.modules))"
    proc = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, timeout=600
    )
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "out" / "result.npz").is_file()
    assert proc.stdout.splitlines()[-1] == ""


def test_with_the_compiled_kernels_no_module_imports_numba():
    """With the extension module present (here a stand-in with the right digest), every
    kernel comes from it: numba, which costs a run about 1.5 s of imports and loading of
    its cache (scipy.linalg among them), is not imported."""
    code = (
        "import sys, types\n"
        "from rearimpact.forces import compiled_kernels as ck\n"
        "fake = types.ModuleType(ck.EXTENSION)\n"
        "setattr(fake, ck.DIGEST_FUNCTION, ck.source_digest)\n"
        "for key in ck.SIGNATURES:\n"
        "    setattr(fake, ck.export_name(key), print)\n"
        "sys.modules[ck.EXTENSION] = fake\n"
        "import rearimpact.engine.simulation, rearimpact.forces.registry\n"
        "import rearimpact.analysis.filters as f\n"
        "from rearimpact.engine.dynamics import _gather\n"
        "assert _gather is print and f._compiled_stage() is print\n"
    )
    assert imported_after(code) == ["pinocchio"]
