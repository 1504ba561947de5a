"""The paper-reproduction command: figures, summary files and error reporting."""

import csv
import io
import re
import shutil
import struct
import sys
from pathlib import Path

import matplotlib.colors
import matplotlib.image
import numpy as np
import pytest

import rearimpact.analysis.injury
import rearimpact.engine.simulation
from rearimpact.cli import main
from rearimpact.exceptions import RearImpactError, ScenarioError, SimulationError
from rearimpact.paper.huang1998 import PAPER_MAXIMA
from rearimpact.paper.reproduce import (
    CHANNELS,
    COLOURS,
    DPI,
    FIGSIZE,
    FIGURES,
    RUNS,
    overview_lines,
    reproduce,
    run_all,
)

SCENARIOS = Path(__file__).parents[1] / "scenarios"
SHORT = dict(duration=0.02, settle_time=0.02, output_interval=1e-3)
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def short_reproduction(tmp_path_factory) -> Path:
    return reproduce(tmp_path_factory.mktemp("reproduce"), SCENARIOS, workers=2, overrides=SHORT)


def test_paper_layout_covers_figs_6_to_15_and_twelve_runs():
    assert [f.number for f in FIGURES] == list(range(6, 16))
    paper_files = [
        p.stem
        for p in SCENARIOS.glob("*.toml")
        if not p.stem.startswith(("euroncap", "typical_modern"))
    ]
    assert sorted(RUNS) == sorted(paper_files)
    assert sorted(PAPER_MAXIMA.values()) == [16.0, 30.2, 39.8, 40.6, 51.6, 51.9]


def test_writes_ten_valid_pngs(short_reproduction):
    pngs = sorted(short_reproduction.glob("fig*.png"))
    assert [p.stem for p in pngs] == sorted(f.stem for f in FIGURES)
    for png in pngs:
        data = png.read_bytes()
        assert data[:8] == PNG_SIGNATURE and data[12:16] == b"IHDR", png.name
        width, height = struct.unpack(">II", data[16:24])
        # Exact: savefig without bbox_inches="tight" keeps figsize * dpi pixels.
        assert (width, height) == (round(FIGSIZE[0] * DPI), round(FIGSIZE[1] * DPI)), png.name
    by_stem = {f.stem: f for f in FIGURES}
    for png in pngs:
        # decoded by Pillow (through matplotlib.image), not by the code that drew it: every
        # run of the figure shows up in its colour (tolerance 0.02: anti-aliased edges)
        pixels = matplotlib.image.imread(png)[..., :3]
        for colour, _ in zip(COLOURS, by_stem[png.stem].runs, strict=False):
            rgb = np.array(matplotlib.colors.to_rgb(colour))
            hits = np.all(np.abs(pixels - rgb) < 0.02, axis=-1).sum()
            assert hits > 100, (png.name, colour, hits)


def test_summary_csv_has_one_row_per_run(short_reproduction):
    with (short_reproduction / "summary.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert [r["scenario"] for r in rows] == list(RUNS)
    for row in rows:
        for channel in CHANNELS:
            # Exact bounds: peak times are samples of the shortened 0-20 ms run.
            assert 0.0 <= float(row[f"{channel}_time_ms"]) <= 20.0 + 1e-9, (
                row["scenario"],
                channel,
            )


def test_summary_md_compares_the_six_published_maxima(short_reproduction):
    with (short_reproduction / "summary.csv").open() as handle:
        model = {
            r["scenario"]: float(r["head_chest_rotation_deg_peak"]) for r in csv.DictReader(handle)
        }
    text = (short_reproduction / "summary.md").read_text(encoding="utf-8")
    for name, paper in PAPER_MAXIMA.items():
        match = re.search(
            rf"\| (\d+) \| {name} \| ([-\d.]+) \| ([-\d.]+) \| [-\d.]+ "
            r"\| ([-+\d.]+) \|",
            text,
        )
        assert match, name
        number, paper_cell, model_cell, diff_cell = match.groups()
        assert number == ("14" if name.startswith("headrest") else "15")
        assert float(paper_cell) == paper
        # 0.05 deg: every cell is rounded to 0.1 deg.
        assert float(model_cell) == pytest.approx(model[name], abs=0.05)
        assert float(diff_cell) == pytest.approx(model[name] - paper, abs=0.051)


def test_the_printed_overview_is_the_maxima_table_and_where_the_summary_is(short_reproduction):
    lines = overview_lines(short_reproduction)
    rows = [line for line in lines if re.match(r"\| 1[45] \| ", line)]
    assert sorted(row.split(" | ")[1] for row in rows) == sorted(PAPER_MAXIMA)
    assert lines[-1] == f"full summary: {short_reproduction / 'summary.md'}"
    assert len(lines) == 1 + 2 + len(PAPER_MAXIMA) + 1  # heading, table head, rows, path
    summary = (short_reproduction / "summary.md").read_text(encoding="utf-8")
    assert "## Injury criteria" in summary
    assert not any("Injury criteria" in line for line in lines)


def test_missing_scenario_file_is_named(tmp_path):
    scenarios = tmp_path / "scenarios"
    scenarios.mkdir()
    for path in SCENARIOS.glob("*.toml"):
        if path.stem != "dv_6.4":
            shutil.copy(path, scenarios)
    with pytest.raises(ScenarioError, match=r"dv_6\.4\.toml"):
        reproduce(tmp_path / "out", scenarios, workers=1)


def test_worker_failure_names_its_scenario(tmp_path):
    with pytest.raises(RearImpactError, match=r"scenario viano_09deg .* failed: TypeError"):
        reproduce(tmp_path, SCENARIOS, workers=2, overrides={"no_such_field": 1.0})
    assert not list(tmp_path.glob("*.png"))


def test_cli_reports_missing_scenario_directory(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    assert (
        main(["reproduce", "--out", str(tmp_path / "out"), "--scenarios", str(tmp_path / "empty")])
        == 2
    )
    assert "reproduce needs scenario files" in capsys.readouterr().err


ENERGY_MESSAGE = (
    "the energy balance does not close: residual 41.2 J is 3.1 % of the pulse "
    "work 1329 J (allowed 1 %); use a smaller [integrator] step or tolerance"
)


class FakeResult:
    """Zero channels over 20 ms: enough for the summary, no simulation."""

    def __init__(self, scenario):
        self.time = np.linspace(0.0, 0.02, 3)

    def channel(self, name):
        return np.zeros_like(self.time)


class NoCriteria:
    def as_dict(self):
        return {}


@pytest.fixture
def fake_runs(monkeypatch):
    """Replace simulate (dv_6.4 fails its energy balance) and the injury criteria.

    The pool forks after this, so its workers run the fakes.
    """

    def simulate(scenario):
        if scenario.name == "dv_6.4":
            raise SimulationError(f"{scenario.path}: {ENERGY_MESSAGE}")
        return FakeResult(scenario)

    monkeypatch.setattr(rearimpact.engine.simulation, "simulate", simulate)
    monkeypatch.setattr(rearimpact.analysis.injury, "injury_criteria", lambda result: NoCriteria())


class FakeTTY(io.StringIO):
    def isatty(self):
        return True


def test_energy_balance_failure_is_one_error_line_naming_the_scenario(tmp_path, capsys, fake_runs):
    status = main(
        [
            "reproduce",
            "--out",
            str(tmp_path / "out"),
            "--scenarios",
            str(SCENARIOS),
            "--workers",
            "1",
            "--validation",
            str(tmp_path / "none"),
        ]
    )
    assert status == 2
    err = capsys.readouterr().err.splitlines()
    errors = [line for line in err if line.startswith("rearimpact: error:")]
    path = SCENARIOS / "dv_6.4.toml"
    assert errors == [
        f"rearimpact: error: reproduce: scenario dv_6.4 ({path}) failed: "
        f"SimulationError: {path.resolve()}: {ENERGY_MESSAGE}"
    ]
    assert err[-1] == errors[0]
    assert all(line.endswith(" s") and ": done in " in line for line in err[:-1]), err
    assert not (tmp_path / "out").exists()


def test_run_all_reports_k_of_n_as_runs_finish(monkeypatch, fake_runs):
    monkeypatch.setattr(rearimpact.engine.simulation, "simulate", FakeResult)
    calls, lines = [], []
    runs = run_all(
        SCENARIOS,
        workers=2,
        log=lines.append,
        progress=lambda done, total: calls.append((done, total)),
    )
    assert list(runs) == list(RUNS)
    assert calls == [(k, len(RUNS)) for k in range(1, len(RUNS) + 1)]
    assert sorted(line.split(":")[0] for line in lines) == sorted(RUNS)


def test_cli_draws_runs_done_of_twelve_on_a_terminal(tmp_path, monkeypatch, fake_runs):
    monkeypatch.setattr(sys, "stderr", FakeTTY())
    status = main(
        [
            "reproduce",
            "--out",
            str(tmp_path / "out"),
            "--scenarios",
            str(SCENARIOS),
            "--workers",
            "1",
            "--validation",
            str(tmp_path / "none"),
        ]
    )
    assert status == 2
    text = sys.stderr.getvalue()
    done = text.count(": done in ")
    assert 1 <= done < len(RUNS)
    bars = [part for part in text.split("\r") if part.startswith("reproduce:")]
    assert bars and f"{done}/{len(RUNS)}" in bars[-1], bars[-1:]
    assert (
        text.rstrip("\n")
        .split("\n")[-1]
        .startswith("rearimpact: error: reproduce: scenario dv_6.4")
    )
