"""Global sensitivity analysis: SALib's indices through our wrapper, bad input, the CLI.

The index tests replace ``simulate`` by a fake whose channel peak is a known function of
the scenario, as tests/test_sweep.py does; the CLI and shipped-study tests run real cases
shortened to a few milliseconds without settling.
"""

from __future__ import annotations

import csv
import dataclasses
import math
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest
from helpers.studies import BASE, ISHIGAMI_S1, ISHIGAMI_ST, SHIPPED

import rearimpact.engine.simulation
import rearimpact.exceptions
from rearimpact.cli import main
from rearimpact.config.distributions import Distribution
from rearimpact.studies.executors import local_executor
from rearimpact.studies.results_table import TABLE
from rearimpact.studies.sensitivity import (
    INDICES,
    SAMPLES,
    analyse,
    indices,
    load,
    ranking,
    write_indices,
)
from rearimpact.studies.sweep import run_sweep

ROOT = Path(__file__).resolve().parents[1]
SHORT = (
    '[fixed]\n"simulation.duration" = 0.005\n"simulation.settle_time" = 0.0\n'
    '"simulation.output_interval" = 1e-3\n'
)
PI = repr(math.pi)


def write_study(
    tmp_path: Path,
    design: str,
    parameters: str,
    metrics: str = '[[metrics]]\nchannel = "fake_deg"\n',
) -> Path:
    path = tmp_path / "study.toml"
    path.write_text(
        f'name = "t"\nbase = "{BASE.as_posix()}"\n{SHORT}[design]\n'
        f'type = "sensitivity"\n{design}[design.parameters]\n{parameters}{metrics}'
    )
    return path


def read_indices(path: Path) -> dict[tuple[str, str], dict[str, float]]:
    with path.open(newline="") as handle:
        return {
            (r["parameter"], r["metric"]): {
                k: float(v or "nan") for k, v in r.items() if k not in ("parameter", "metric")
            }
            for r in csv.DictReader(handle)
        }


def test_ishigami_indices_through_the_wrapper_match_the_analytic_values(tmp_path):
    """Sobol, 1024 base points: each S1 and ST within its bootstrap 95 % interval of the
    analytic value. The scenario keys only carry the three inputs on [-pi, pi]."""
    from SALib.test_functions import Ishigami

    keys = ("seat.backset", "seat.pan_angle_deg", "seat.back_angle_deg")
    params = "".join(f'"{k}" = [-{PI}, {PI}]\n' for k in keys)
    study = load(write_study(tmp_path, 'method = "sobol"\nsamples = 1024\nseed = 3\n', params))
    x = np.array([[case.values[k] for k in keys] for case in study.cases])
    rows, notes = indices(study, {"ishigami": Ishigami.evaluate(x)})
    write_indices(tmp_path / INDICES, rows)
    table = read_indices(tmp_path / INDICES)
    assert notes == [] and len(table) == 3
    for key, s1, st in zip(keys, ISHIGAMI_S1, ISHIGAMI_ST, strict=True):
        got = table[key, "ishigami"]
        assert abs(got["S1"] - s1) <= got["S1_conf"], (key, got)
        assert abs(got["ST"] - st) <= got["ST_conf"], (key, got)
        assert 0 < got["ST_conf"] < 0.1, got  # a real interval, not a vacuous one
    # ST 0.57 +- 0.09 and 0.44 +- 0.04 still overlap at 1024 points
    rank = ranking(study, rows, "ishigami")
    assert rank.unresolved == (("seat.backset", "seat.pan_angle_deg"),)
    assert rank.samples_needed > 1024, rank


def test_swapped_outputs_fail_the_ishigami_check(tmp_path):
    """The check above can fail: the same samples with inputs 1 and 2 swapped give S1 of
    x1 = 0.44, outside x1's interval around 0.31."""
    from SALib.test_functions import Ishigami

    keys = ("seat.backset", "seat.pan_angle_deg", "seat.back_angle_deg")
    params = "".join(f'"{k}" = [-{PI}, {PI}]\n' for k in keys)
    study = load(write_study(tmp_path, 'method = "sobol"\nsamples = 1024\nseed = 3\n', params))
    x = np.array([[case.values[k] for k in keys] for case in study.cases])
    rows, _ = indices(study, {"ishigami": Ishigami.evaluate(x[:, [1, 0, 2]])})
    first = next(r for r in rows if r["parameter"] == keys[0])
    assert abs(first["S1"] - ISHIGAMI_S1[0]) > first["S1_conf"]


class FakeResult:
    """Peak ``10 backset + pan_angle / 10`` [deg] at t = 0.05 s; ignores back_angle_deg."""

    def __init__(self, scenario):
        self.time = np.linspace(0.0, 0.1, 11)
        peak = 10.0 * scenario.seat.backset + scenario.seat.pan_angle_deg / 10.0
        self.channels = {"fake_deg": peak * np.sin(np.pi * self.time / 0.1)}

    def channel(self, name):
        return self.channels[name]


@pytest.fixture
def fake(monkeypatch):
    monkeypatch.setattr(rearimpact.engine.simulation, "simulate", FakeResult)


IGNORED = (
    '"seat.backset" = [0.0, 0.2]\n"seat.pan_angle_deg" = [0.0, 20.0]\n'
    '"seat.back_angle_deg" = { distribution = "normal", mean = 22.0, sd = 5.0 }\n'
)


@pytest.mark.parametrize(
    "design, zero, used",
    [
        ('method = "morris"\nsamples = 6\n', ("mu_star", "sigma"), "mu_star"),
        ('method = "sobol"\nsamples = 64\n', ("S1", "ST"), "ST"),
    ],
)
def test_a_parameter_the_model_ignores_gets_zero_indices(tmp_path, fake, design, zero, used):
    """Through the sweep table (results.csv -> indices.csv): back_angle_deg moves nothing,
    so its elementary effects and its Sobol estimators are 0 to round-off (1e-12); the two
    used keys share the variance 1 : 1 (range 0.2 m x 10 and 20 deg / 10 deg: both 2 deg)."""
    study = load(write_study(tmp_path, design, IGNORED))
    with ThreadPoolExecutor(2) as pool:
        assert not run_sweep(study, tmp_path / "out", pool).failed
    written, notes = analyse(study, tmp_path / "out")
    table = read_indices(tmp_path / "out" / INDICES)
    for column in zero:
        assert abs(table["seat.back_angle_deg", "fake_deg_max"][column]) < 1e-12
    a, b = (table[k, "fake_deg_max"][used] for k in ("seat.backset", "seat.pan_angle_deg"))
    assert a > 0.1 and b > 0.1
    assert a == pytest.approx(b, rel=1e-9 if used == "mu_star" else 0.5)
    assert (tmp_path / "out" / SAMPLES).read_text() == (tmp_path / "out" / TABLE).read_text()
    assert (tmp_path / "out" / "fake_deg_max.png").read_bytes()[:4] == b"\x89PNG"
    assert len(written) == 3
    if used == "ST":  # equal shares: no sample size can rank them, and it says so
        assert "fake_deg_max: cannot rank seat.backset / seat.pan_angle_deg" in notes[0], notes


def test_ranking_says_when_the_intervals_overlap_and_estimates_the_samples():
    """Totals 0.50 +- 0.10 and 0.45 +- 0.10 overlap: separating a 0.05 gap needs the
    intervals 4x narrower, 16x the 64 base points (1024, 1024 x 5 runs for 3 parameters);
    two negligible totals need no ranking."""
    study = type(
        "S", (), {"parameters": ("a", "b", "c"), "sampling": type("P", (), {"samples": 64})()}
    )()
    rows = [
        {"parameter": p, "metric": "m", "ST": st, "ST_conf": conf}
        for p, st, conf in (("a", 0.50, 0.10), ("b", 0.45, 0.10), ("c", 0.01, 0.02))
    ]
    result = ranking(study, rows, "m")
    assert result.unresolved == (("a", "b"),) and result.samples_needed == 1024
    assert "about --samples 1024 (5120 runs) would" in result.line(study)
    rows[1]["ST"] = 0.2
    assert ranking(study, rows, "m").unresolved == ()


def test_distributions_map_quantiles_to_values():
    """Uniform: linear; triangular: mode at the quantile (mode - low)/(high - low); a normal
    without bounds stays finite at quantiles 0 and 1 (+-3.09 sd, 1e-3 in the tails)."""
    assert Distribution("uniform", 1.0, 3.0).ppf(np.array([0, 0.5, 1])).tolist() == [1, 2, 3]
    tri = Distribution("triangular", 0.0, 1.0, mode=0.25)
    assert tri.ppf(np.array([0.25]))[0] == pytest.approx(0.25, abs=1e-12)
    normal = Distribution("normal", -math.inf, math.inf, mean=1.0, sd=2.0)
    # 3.0902 = the standard normal's 99.9 % quantile, to 4 decimals
    assert normal.ppf(np.array([0.0, 1.0])) == pytest.approx(
        [1 - 2 * 3.0902, 1 + 2 * 3.0902], abs=1e-3
    )
    bounded = Distribution("normal", 0.0, 1.5, mean=1.0, sd=2.0)
    assert bounded.ppf(np.array([0.0, 1.0])).tolist() == pytest.approx([0.0, 1.5])


BAD = [
    (
        "samples = 2\n",
        '"seat.recline" = [0.0, 1.0]\n',
        (),
        "scenario key = 'seat.recline'; allowed: a key of [seat]",
    ),
    (
        "samples = 2\n",
        '"seat.backset" = [0.1, 0.1]\n',
        (),
        "design.parameters.seat.backset = [0.1, 0.1]; allowed: [low, high]",
    ),
    (
        "samples = 2\n",
        '"seat.backset" = { distribution = "lognormal", bounds = [0, 1] }\n',
        (),
        "design.parameters.seat.backset.distribution = 'lognormal'; allowed: one of uniform, "
        "normal, triangular",
    ),
    (
        "samples = 2\n",
        '"seat.backset" = { distribution = "uniform", bounds = [0.2, 0.1] }\n',
        (),
        "seat.backset.bounds = [0.2, 0.1]; allowed: [low, high]",
    ),
    (
        "samples = 2\n",
        '"seat.backset" = { distribution = "normal", mean = 0.1, sd = 0 }\n',
        (),
        "seat.backset.sd = 0; allowed: a number in (0, inf)",
    ),
    (
        "samples = 2\n",
        '"seat.backset" = { distribution = "triangular", bounds = [0, 0.1], mode = 0.2 }\n',
        (),
        "seat.backset.mode = 0.2; allowed: a number in [0, 0.1]",
    ),
    (
        'method = "fast"\nsamples = 2\n',
        '"seat.backset" = [0.0, 0.1]\n',
        (),
        "design.method = 'fast'; allowed: one of morris, sobol",
    ),
    (
        "samples = 1\n",
        '"seat.backset" = [0.0, 0.1]\n',
        (),
        "design.samples = 1; allowed: at least 2 Morris trajectories",
    ),
    (
        "samples = 2\n",
        '"seat.backset" = [0.0, 0.1]\n',
        ("--method", "sobol", "--samples", "12"),
        "--samples 12 (from the command line); allowed: a power of two >= 8 Sobol base points",
    ),
    (
        "samples = 2\n",
        '"seat.backset" = [0.0, 0.1]\n',
        ("--method", "sobol", "--samples", "4"),
        "--samples 4 (from the command line); allowed: a power of two >= 8",
    ),
]


@pytest.mark.parametrize("design, parameters, options, expected", BAD)
def test_bad_input_is_one_line_and_exit_2_before_any_case(
    tmp_path, capsys, monkeypatch, design, parameters, options, expected
):
    def simulate(scenario):
        raise AssertionError("a case ran")

    monkeypatch.setattr(rearimpact.engine.simulation, "simulate", simulate)
    path = write_study(tmp_path, design, parameters)
    out = tmp_path / "out"
    assert main(["sensitivity", str(path), "--out", str(out), "--workers", "1", *options]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"rearimpact: error: {path}: "), err
    assert expected in err[0], err[0]
    assert not out.exists()


def test_a_grid_study_is_refused_for_sensitivity(tmp_path, capsys):
    path = ROOT / "scenarios" / "studies" / "seatback_backset.toml"
    assert main(["sensitivity", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "design.type = 'grid'; allowed: 'sensitivity'" in err[0], err
    assert main(["sensitivity", str(path), "--out", str(tmp_path / "o"), "--samples", "4"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "design.type = 'grid'; allowed: 'sensitivity'" in err[0], err


def test_cli_end_to_end_on_a_tiny_study(tmp_path, capsys):
    """Two parameters, Morris, 2 trajectories (6 cases of 5 ms), then --resume runs none."""
    path = write_study(
        tmp_path,
        "samples = 2\n",
        '"seat.backset" = [0.10, 0.18]\n"pulse.duration" = [0.067, 0.15]\n',
        '[[metrics]]\nchannel = "pelvis_accel_g"\nstat = "absmax"\n',
    )
    out = tmp_path / "out"
    args = ["sensitivity", str(path), "--out", str(out), "--workers", "2", "--seed", "5"]
    assert main(args) == 0
    printed = capsys.readouterr().out
    assert "6 of 6 ok, 0 failed" in printed and f"wrote {out / INDICES}" in printed
    table = read_indices(out / INDICES)
    assert sorted(table) == [
        ("pulse.duration", "pelvis_accel_g_absmax"),
        ("seat.backset", "pelvis_accel_g_absmax"),
    ]
    assert all(math.isfinite(v["mu_star"]) for v in table.values())
    with (out / SAMPLES).open(newline="") as handle:
        samples = list(csv.DictReader(handle))
    assert len(samples) == 6 and {r["status"] for r in samples} == {"ok"}
    assert (out / "pelvis_accel_g_absmax.png").exists()
    assert main([*args, "--resume"]) == 0
    assert "0 cases run" in capsys.readouterr().out
    assert main([*args[:-1], "6", "--resume"]) == 2  # another seed: other cases
    assert "is not a case of" in capsys.readouterr().err


def test_dask_cluster_gives_the_local_pool_indices(tmp_path):
    """The tiny study on a two-worker Dask cluster: the same indices.csv, to the digit."""
    distributed = pytest.importorskip("distributed")
    path = write_study(
        tmp_path,
        "samples = 2\n",
        '"seat.backset" = [0.10, 0.18]\n"pulse.duration" = [0.067, 0.15]\n',
        '[[metrics]]\nchannel = "pelvis_accel_g"\nstat = "absmax"\n',
    )
    assert main(["sensitivity", str(path), "--out", str(tmp_path / "pool"), "--workers", "2"]) == 0
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address=None, processes=True
    ) as cluster:
        assert (
            main(
                [
                    "sensitivity",
                    str(path),
                    "--out",
                    str(tmp_path / "dask"),
                    "--scheduler",
                    cluster.scheduler_address,
                ]
            )
            == 0
        )
    pool, dask = ((tmp_path / d / INDICES).read_text() for d in ("pool", "dask"))
    assert pool == dask and pool.count("\n") == 3


def test_shipped_study_runs_morris_at_ci_size(tmp_path):
    """paper_unknowns.toml, 2 Morris trajectories (28 cases), shortened to 150 ms (the
    criteria's default window) without settling: every case runs and every metric gets
    indices."""
    study = load(SHIPPED, samples=2)
    short = {"simulation.duration": 0.15, "simulation.settle_time": 0.0}
    study = dataclasses.replace(study, fixed={**study.fixed, **short})
    assert len(study.cases) == 2 * (13 + 1)  # 13 parameters
    with local_executor(2) as pool:
        summary = run_sweep(study, tmp_path / "out", pool)
    assert not summary.failed, summary.failed
    analyse(study, tmp_path / "out")
    table = read_indices(tmp_path / "out" / INDICES)
    assert len(table) == 13 * 4
    assert all(math.isfinite(v["mu_star"]) for v in table.values()), table


@pytest.mark.parametrize(
    "argv, light",
    [
        (["sensitivity", "--help"], True),
        (["sensitivity", "no/such/study.toml", "--out", "o"], True),
        (
            [
                "sensitivity",
                str(ROOT / "scenarios" / "studies" / "seatback_backset.toml"),
                "--out",
                "o",
            ],
            False,
        ),
    ],
)
def test_sensitivity_imports_salib_only_to_draw_a_design(argv, light):
    """--help and an argument error import no heavy module; a study refused for its design
    type (its base scenario loaded, so the model's libraries are in) imports no SALib."""
    from helpers.imports import imported_after

    code = (
        "import sys\nfrom rearimpact.cli import main\n"
        f"try:\n    assert main({argv!r}) == 2\nexcept SystemExit as exc:\n"
        "    assert exc.code in (0, 2)\nassert 'SALib' not in sys.modules"
    )
    heavy = imported_after(code)
    assert heavy == [] or not light, heavy


@pytest.mark.parametrize(
    "design, expected",
    [
        ('method = "morris"\nsamples = 4\n', "fake_deg_max: 1 of 4 trajectories dropped"),
        ('method = "sobol"\nsamples = 8\n', "fake_deg_max: no sobol indices (1 of 40 cases failed"),
    ],
)
def test_a_failed_case_drops_its_trajectory_or_the_sobol_indices(
    tmp_path, monkeypatch, design, expected
):
    """Case 5 fails: Morris analyses the 3 trajectories without it (still exact zeros for
    the ignored key); Sobol, whose estimators need every case, leaves the cells empty."""

    def simulate(scenario):
        if scenario.name == "t_case_0005":
            raise rearimpact.exceptions.SimulationError("integration diverged")
        return FakeResult(scenario)

    monkeypatch.setattr(rearimpact.engine.simulation, "simulate", simulate)
    study = load(write_study(tmp_path, design, IGNORED))
    with ThreadPoolExecutor(2) as pool:
        assert list(run_sweep(study, tmp_path / "out", pool).failed) == ["case_0005"]
    _, notes = analyse(study, tmp_path / "out")
    assert any(expected in n for n in notes), notes
    table = read_indices(tmp_path / "out" / INDICES)
    ignored = table["seat.back_angle_deg", "fake_deg_max"]
    if "morris" in design:
        assert ignored["mu_star"] == 0.0 and table["seat.backset", "fake_deg_max"]["mu_star"] > 0
    else:
        assert all(math.isnan(v) for v in ignored.values())
