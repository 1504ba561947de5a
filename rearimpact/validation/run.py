"""``rearimpact validate``: run the catalogue of experiments and score each against its corridors.

:func:`prepare` reads every experiment and checks every compared channel against what its
run records (:func:`~rearimpact.engine.channel_catalogue.channel_catalogue`) before
anything runs; :func:`validate` then runs them (in parallel with an executor) and writes
``--out`` whole (:func:`~rearimpact.outputs.replace_directory`):

- ``<id>/``: the run's result directory (``result.npz``, ``channels.csv``);
- ``<id>.png``: each compared channel against its shaded corridor and midline;
- ``summary.md`` and ``summary.csv``: one row per compared curve (:data:`COLUMNS`).
"""

from __future__ import annotations

import csv
import io
from collections.abc import Callable, Sequence
from concurrent.futures import Executor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rearimpact.config.scenario import Scenario
from rearimpact.engine.channel_catalogue import channel_catalogue
from rearimpact.engine.simulation import build, simulate
from rearimpact.exceptions import ScenarioError
from rearimpact.outputs import check_target, replace_directory
from rearimpact.results.result import Result
from rearimpact.validation.experiment import Curve, Experiment, check_channels, load_experiment
from rearimpact.validation.scoring import ISO_PARTS, Score, score

SUMMARY = "summary.csv"
ALLOWED = "a new or empty directory, or one holding only an earlier rearimpact validate output"
COLUMNS = (
    "experiment",
    "role",
    "curve",
    "channel",
    "unit",
    "window_ms",
    "inside_pct",
    "iso18571",
    *ISO_PARTS,
    "peak_model",
    "peak_corridor",
    "peak_error",
    "peak_time_error_ms",
)
"""The summary's columns: the scoring window [ms], the share of it inside the corridor
[%], ISO/TS 18571 overall and parts against the midline, the extreme value of the model
and of the midline and their difference (channel unit), and the error of its time [ms]."""


@dataclass(frozen=True)
class Prepared:
    """An experiment ready to run: its scenario (shortened if asked) and curves in units."""

    experiment: Experiment
    scenario: Scenario
    curves: tuple[Curve, ...]


ISO_MISSING = (
    "ISO/TS 18571 ratings: n/a, objective-rating-metrics is not installed "
    "(pip install 'rearimpact[validation]')"
)
"""Told once by :func:`validate` when the ISO/TS 18571 rating could not be computed."""


def prepare(
    folders: Sequence[Path],
    out: Path,
    duration: float | None = None,
) -> tuple[Prepared, ...]:
    """Read and check every experiment and the output directory; run nothing.

    Args:
        folders: the experiment folders.
        out: the output directory (checked, not written).
        duration: shorten every run to this [s] (a smoke test), else as the scenario says.

    Raises:
        RearImpactError: a bad experiment, scenario, corridor or channel, or an ``out``
            that cannot be written.
    """
    check_target(out, "--out", ALLOWED, folders)
    prepared = []
    for folder in folders:
        experiment = load_experiment(folder)
        scenario = experiment.scenario
        if duration is not None:
            try:
                scenario = scenario.replace(duration=duration)
            except ScenarioError as exc:
                raise ScenarioError(f"--duration {duration:g} for {experiment.id}: {exc}") from None
        units = {c.name: c.unit for c in channel_catalogue(build(scenario))}
        prepared.append(Prepared(experiment, scenario, check_channels(experiment, units)))
    return tuple(prepared)


def run_one(scenario: Scenario, directory: Path) -> None:
    """Simulate ``scenario`` and save its result to ``directory`` (a worker's task)."""
    simulate(scenario).save(directory, with_csv=True)


@dataclass(frozen=True)
class Row:
    """One summary row: an experiment's curve and its score."""

    experiment: str
    role: str
    curve: Curve
    score: Score

    def cells(self) -> tuple:
        """Return the row's values in :data:`COLUMNS` order (ratings to 3 digits)."""
        s, iso = self.score, self.score.iso
        parts = (
            (iso.overall, *(getattr(iso, p) for p in ISO_PARTS)) if iso is not None else (None,) * 5
        )
        return (
            self.experiment,
            self.role,
            self.curve.name,
            self.curve.channel,
            self.curve.unit,
            f"{1e3 * s.start:.1f}-{1e3 * s.end:.1f}",
            round(100 * s.inside, 1),
            *(None if p is None else round(p, 3) for p in parts),
            round(s.peak_model, 2),
            round(s.peak_corridor, 2),
            round(s.peak_error, 2),
            round(1e3 * s.peak_time_error, 1),
        )


def score_result(prepared: Prepared, result: Result) -> tuple[Row, ...]:
    """Score a run of a prepared experiment against each of its corridors (no files).

    For a calibration that runs the experiment itself (e.g. with other joint laws).
    """
    return tuple(
        Row(
            prepared.experiment.id,
            prepared.experiment.role,
            curve,
            score(curve.corridor, result.time, result.channels[curve.channel]),
        )
        for curve in prepared.curves
    )


def validate(
    prepared: Sequence[Prepared],
    out: Path,
    executor: Executor | None = None,
    log: Callable[[str], None] = print,
) -> tuple[Row, ...]:
    """Run the prepared experiments and write ``out`` (module docstring); return the rows.

    Args:
        prepared: from :func:`prepare`.
        out: the output directory.
        executor: runs the simulations (e.g. a process pool); ``None`` runs them here.
        log: told of each finished experiment.
    """
    rows: list[Row] = []

    def write(staging: Path) -> None:
        jobs = [(p.scenario, staging / p.experiment.id) for p in prepared]
        if executor is None:
            for job in jobs:
                run_one(*job)
        else:
            for future in [executor.submit(run_one, *job) for job in jobs]:
                future.result()
        for p in prepared:
            result = Result.load(staging / p.experiment.id)
            scored = score_result(p, result)
            plot(p.experiment, result, scored, staging / f"{p.experiment.id}.png")
            rows.extend(scored)
            log(
                f"{p.experiment.id} ({p.experiment.role}): "
                + "; ".join(
                    f"{r.curve.name} {100 * r.score.inside:.0f} % inside, ISO "
                    f"{'n/a' if r.score.iso is None else f'{r.score.iso.overall:.3f}'}"
                    for r in scored
                )
            )
        (staging / SUMMARY).write_text(summary_csv(rows), encoding="utf-8")
        (staging / "summary.md").write_text(summary_markdown(rows), encoding="utf-8")
        if any(r.score.iso is None for r in rows):
            log(ISO_MISSING)

    replace_directory(out, write, "--out", ALLOWED, [p.experiment.folder for p in prepared])
    return tuple(rows)


def summary_csv(rows: Sequence[Row]) -> str:
    """Return the summary table as CSV (:data:`COLUMNS`, empty cells for no rating)."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(COLUMNS)
    for row in rows:
        writer.writerow(["" if c is None else c for c in row.cells()])
    return buffer.getvalue()


def summary_markdown(rows: Sequence[Row]) -> str:
    """Return the summary table as markdown, with what its columns mean."""
    lines = [
        "# Validation against human experiments (rearimpact validate)",
        "",
        "Inside: share of the scoring window (the corridor's span within the run, 0.1 ms "
        "grid) between the corridor's bounds. ISO/TS 18571 (objective-rating-metrics, "
        "defaults) against the corridor midline: overall and its corridor, phase, "
        "magnitude and slope parts. Peak: the extreme of the midline (largest magnitude) "
        "and the model's extreme on the same side; errors model minus corridor.",
        "",
        "| " + " | ".join(COLUMNS) + " |",
        "|" + "---|" * len(COLUMNS),
    ]
    lines += [
        "| " + " | ".join("n/a" if c is None else str(c) for c in row.cells()) + " |"
        for row in rows
    ]
    return "\n".join(lines) + "\n"


def plot(experiment: Experiment, result: Result, rows: Sequence[Row], path: Path) -> None:
    """Draw each compared channel against its shaded corridor into one PNG."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5.5 * len(rows), 4.2), dpi=110, layout="constrained")
    for k, row in enumerate(rows):
        ax = fig.add_subplot(1, len(rows), k + 1)
        corridor = row.curve.corridor
        grid = np.linspace(corridor.start, corridor.end, 600)
        lower, upper, mid = corridor.at(grid)
        ax.fill_between(
            1e3 * grid, lower, upper, color="0.8", linewidth=0, label=f"corridor ({corridor.name})"
        )
        ax.plot(1e3 * grid, mid, color="0.4", linestyle="--", linewidth=1, label="midline")
        ax.plot(
            1e3 * result.time, result.channels[row.curve.channel], color="C0", label="rearimpact"
        )
        iso = "n/a" if row.score.iso is None else f"{row.score.iso.overall:.2f}"
        ax.set_title(
            f"{row.curve.name}: {100 * row.score.inside:.0f} % inside, ISO {iso}", fontsize=10
        )
        ax.set_xlabel("time [ms]")
        ax.set_ylabel(f"{row.curve.channel} [{row.curve.unit}]")
        ax.set_xlim(0, 1e3 * max(corridor.end, result.time[-1]))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(f"{experiment.title} ({experiment.role})", fontsize=11)
    fig.savefig(path)
