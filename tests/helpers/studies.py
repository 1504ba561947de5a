"""Studies: a small grid of headrest_22deg, the shipped paper study, a stand-in result that
no simulation made, and the Ishigami function's known Sobol indices."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
BASE = ROOT / "scenarios" / "headrest_22deg.toml"
SHIPPED = ROOT / "scenarios" / "studies" / "paper_unknowns.toml"
SHORT = (
    '[fixed]\n"simulation.duration" = 0.02\n"simulation.settle_time" = 0.02\n'
    '"simulation.output_interval" = 1e-3\n'
)
GRID = (
    '[design]\ntype = "grid"\n[design.parameters]\n"seat.back_angle_deg" = {angles}\n'
    '"seat.backset" = [0.0, 0.1]\n'
)
ISHIGAMI_S1 = np.array([0.3139, 0.4424, 0.0])
ISHIGAMI_ST = np.array([0.5576, 0.4424, 0.2437])
"""Analytic Sobol indices of the Ishigami function (A = 7, B = 0.1; Saltelli et al. 2008,
as SALib.test_functions.Ishigami states them)."""


def write_study(tmp_path: Path, angles: str, metrics: str) -> Path:
    path = tmp_path / "study.toml"
    path.write_text(
        f'name = "t"\nbase = "{BASE.as_posix()}"\n{SHORT}{GRID.format(angles=angles)}{metrics}'
    )
    return path


class FakeResult:
    def __init__(self, scenario):
        self.time = np.linspace(0.0, 0.1, 11)
        a, b = scenario.seat.back_angle_deg, scenario.seat.backset
        self.channels = {"fake_deg": a * (1.0 + b) * np.sin(np.pi * self.time / 0.1)}

    def channel(self, name):
        return self.channels[name]


def fake_simulate(calls: list[str]):
    """A stand-in for ``simulate`` that appends each scenario's name to ``calls``, raises
    the integrator's SimulationError for (35 deg, 0.1 m) and else returns a FakeResult."""
    from rearimpact.exceptions import SimulationError

    def simulate(scenario):
        calls.append(scenario.name)
        if (scenario.seat.back_angle_deg, scenario.seat.backset) == (35.0, 0.1):
            raise SimulationError("integration diverged at t = 0.04 s")
        return FakeResult(scenario)

    return simulate


def rows(out: Path) -> list[dict[str, str]]:
    """The rows of the sweep table in ``out``, as dictionaries by column."""
    from rearimpact.studies.results_table import TABLE

    with (out / TABLE).open(newline="") as handle:
        return list(csv.DictReader(handle))
