"""Uncertainty bands of the paper's Figs 14-15 from a finished study run (``reproduce --bands``).

A study run (``rearimpact sweep`` or ``sensitivity``) whose study stores the curve
``head_chest_rotation_deg`` (``[curves]``, :mod:`rearimpact.studies.curves`) and runs one or
more of the six Fig 14-15 scenarios as its bases gives, per base and stored time, the 5, 50
and 95 % percentiles (:data:`PERCENTILES`, :func:`numpy.percentile`, linear) of the curve
across the finished cases, and the same percentiles of each of the study's metrics.
``reproduce`` draws the band and median behind the nominal model curve and tabulates the
metrics beside the nominal values and the paper's maxima (:func:`write_bands`).

What a band means depends on the design (:func:`meaning`): for an ``lhs`` design or a Sobol
(Saltelli) sample, every case is a draw of the input distributions, so the band estimates
the 90 % interval of the output under them. A Morris design is a screening design (points
on a few levels, many at the ends of the ranges), and a grid or list is what its author
chose: the band is then the spread of the design's cases, not a probability interval; it
is drawn, labelled as such, not refused, because the spread is still worth seeing.

A failed case has no curve and is left out of the band; the count is reported.
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from rearimpact.config.study import Metric, Study, load_study
from rearimpact.exceptions import RearImpactError, ResultError
from rearimpact.outputs import write_file
from rearimpact.paper.huang1998 import PAPER_MAXIMA
from rearimpact.studies.curves import read_curves
from rearimpact.studies.results_table import TABLE, read_table, recorded_rows
from rearimpact.studies.sweep import MANIFEST

CHANNEL = "head_chest_rotation_deg"
"""The channel of Figs 14-15 [deg]."""
PERCENTILES = (5.0, 50.0, 95.0)
"""Low, median and high percentile of the bands [%]."""
CSV_FILE = "bands.csv"


@dataclass(frozen=True)
class Band:
    """The percentiles of one scenario's curve across a study's finished cases.

    Attributes:
        scenario: the base scenario's name (file stem), e.g. ``headrest_22deg``.
        channel: the channel.
        time: (n,) stored times [s].
        low: (n,) 5 % percentile at each time (channel unit).
        median: (n,) 50 % percentile.
        high: (n,) 95 % percentile.
        cases: finished cases in the band.
        failed: cases of this base that failed (not in the band).
        label: legend text, saying what the band means.
    """

    scenario: str
    channel: str
    time: np.ndarray
    low: np.ndarray
    median: np.ndarray
    high: np.ndarray
    cases: int
    failed: int
    label: str


@dataclass(frozen=True)
class StudyBands:
    """The bands and metric values of one study run.

    Attributes:
        directory: the run's output directory.
        study: its study.
        bands: each Fig 14-15 base's curve band, by scenario name.
        metrics: each such base's metric values of its finished cases (NaN: no value), by
            scenario name, then metric name.
        meaning: one sentence saying what the percentiles mean for this design.
    """

    directory: Path
    study: Study
    bands: dict[str, Band]
    metrics: dict[str, dict[str, np.ndarray]]
    meaning: str


def percentiles(curves: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return the :data:`PERCENTILES` of ``curves`` (cases, times) across the cases."""
    low, median, high = np.percentile(curves, PERCENTILES, axis=0)
    return low, median, high


def meaning(study: Study, cases: int) -> tuple[str, str]:
    """Say what the percentiles of ``cases`` runs of ``study`` mean.

    Returns:
        A legend label and the sentence for the summary.
    """
    method = study.sampling.method if study.sampling else study.design
    if method in ("lhs", "sobol"):
        sample = "a Latin hypercube" if method == "lhs" else "a Sobol (Saltelli)"
        return (
            f"5-95 % of {cases} {method.upper() if method == 'lhs' else 'Sobol'} runs",
            f"{cases} runs from {sample} sample of the input distributions: the 5-95 % "
            "band estimates the output's 90 % interval under those distributions",
        )
    design = "a Morris screening design" if method == "morris" else f"a {method} design"
    return (
        f"5-95 % spread of {cases} {method} runs (not a probability interval)",
        f"{cases} runs of {design}: the 5-95 % band is the spread of the design's "
        "points, not a probability interval (the points are not a sample of the input "
        "distributions)",
    )


def _fail(directory: Path, what: str) -> ResultError:
    return ResultError(
        f"--bands {directory}: {what}; allowed: the --out directory of a "
        "finished rearimpact sweep or sensitivity run of a study with "
        f'[curves] channels = ["{CHANNEL}"] and a Fig 14-15 base scenario '
        f"({', '.join(PAPER_MAXIMA)})"
    )


def _study(directory: Path) -> Study:
    """Load the study that wrote ``directory`` and check the table is its table."""
    if not directory.is_dir():
        raise _fail(directory, "no such directory")
    manifest, table = directory / MANIFEST, directory / TABLE
    if not table.is_file():
        raise _fail(directory, f"not a study run (no {TABLE})")
    if not manifest.is_file():
        raise _fail(directory, f"a study run without stored curves (no {MANIFEST} beside {TABLE})")
    try:
        record = json.loads(manifest.read_text(encoding="utf-8"))
        study_path, keys = Path(record["study"]), dict(record["design_keys"])
    except (ValueError, KeyError, TypeError) as exc:
        raise _fail(directory, f"{MANIFEST} is unreadable ({exc})") from None
    try:
        study = load_study(study_path, keys or None)
        recorded_rows(study, table)
    except RearImpactError as exc:
        raise _fail(
            directory,
            f"its study {study_path} does not load or no longer matches its table ({exc})",
        ) from None
    if study.curves is None or CHANNEL not in study.curves.channels:
        stored = "no curves" if study.curves is None else ", ".join(study.curves.channels)
        raise _fail(directory, f"no stored {CHANNEL} curves (stored: {stored})")
    return study


def _same_file(a: Path, b: Path) -> bool:
    return a.resolve() == b.resolve() or a.read_bytes() == b.read_bytes()


def load_bands(directory: str | Path, scenario_dir: str | Path | None = None) -> StudyBands:
    """Read a finished study run and compute its Fig 14-15 bands and metric percentiles.

    Args:
        directory: the study run's output directory.
        scenario_dir: the scenarios the bands are drawn beside (``reproduce --scenarios``);
            each banded base must be the file ``<stem>.toml`` there (or hold the same
            bytes). None: not checked.

    Raises:
        ResultError: ``directory`` is missing, not a study run, stores no
            :data:`CHANNEL` curves, runs no Fig 14-15 scenario (or another file of that
            name than ``scenario_dir``'s, or one ``scenario_dir`` lacks), has no finished
            case of one, or a finished case has no curve file. One line each.
    """
    directory = Path(directory)
    study = _study(directory)
    stems = [b.stem for b in study.bases]
    if not set(stems) & set(PAPER_MAXIMA):
        raise _fail(directory, f"its curves are of {', '.join(stems)}, none a Fig 14-15 scenario")
    for base in study.bases:
        mine = Path(scenario_dir or "") / base.name
        if scenario_dir is None or base.stem not in PAPER_MAXIMA:
            continue
        if not mine.is_file():
            raise _fail(
                directory,
                f"the reproduced scenario {mine} does not exist (its "
                f"curves are of {base}; give reproduce --scenarios the folder)",
            )
        if not _same_file(base, mine):
            raise _fail(
                directory, f"its curves are of {base}, another scenario than the reproduced {mine}"
            )
    columns, rows = read_table(directory / TABLE)
    status = columns.index("status")
    ids = {case.id: case for case in study.cases}
    bands, metrics = {}, {}
    for b, stem in enumerate(stems):
        if stem not in PAPER_MAXIMA:
            continue
        mine = [row for row in rows if ids[row[0]].base == b]
        done = [row for row in mine if row[status] == "ok"]
        if not done:
            raise _fail(
                directory,
                f"no finished case of {stem} ({len(mine)} recorded, "
                f"{len(study.cases) // len(stems)} in the design)",
            )
        time, curves = read_curves(directory, [row[0] for row in done], CHANNEL)
        bands[stem] = Band(
            stem,
            CHANNEL,
            time,
            *percentiles(curves),
            len(done),
            len(mine) - len(done),
            meaning(study, len(done))[0],
        )
        metrics[stem] = {
            m.name: np.array([float(row[columns.index(m.name)] or "nan") for row in done])
            for m in study.metrics
        }
    cases = sum(band.cases for band in bands.values())
    return StudyBands(directory, study, bands, metrics, meaning(study, cases)[1])


def check_duration(bands: StudyBands, durations: Mapping[str, float]) -> None:
    """Raise unless each band's curves last as long as the run they are drawn beside.

    Args:
        bands: the bands (:func:`load_bands`).
        durations: the reproduced runs' durations [s], by scenario name.

    Raises:
        ResultError: a band's curves end more than one curve interval before its run (a
            study run shortened by ``simulation.duration``): its maxima would be those of
            the first part of the run only.
    """
    interval = bands.study.curves.interval
    for name, band in bands.bands.items():
        end, duration = float(band.time[-1]), durations[name]
        if end < duration - interval * (1 + 1e-9):
            raise _fail(
                bands.directory,
                f"its {name} curves end at {end * 1e3:g} ms, before "
                f"the reproduced run's end at {duration * 1e3:g} ms (a study run "
                "as long as the reproduced runs is needed)",
            )


def _nominal(metric: Metric, run: Any) -> float:
    """The metric's value in a reproduce run (NaN when that run does not have it)."""
    if metric.channel:
        if metric.channel not in run.channels:
            return math.nan
        return metric.evaluate(run.time, run.channels[metric.channel])[0]
    return run.criteria.get(metric.criterion, math.nan)


def table_rows(bands: StudyBands, runs: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Return one row per band scenario and metric: percentiles, nominal, paper maximum.

    Args:
        bands: from :func:`load_bands`.
        runs: reproduce's runs by scenario name (each with ``time``, ``channels`` and
            ``criteria``, as :class:`rearimpact.paper.reproduce.Run`).
    """
    rows = []
    for scenario, values in bands.metrics.items():
        band = bands.bands[scenario]
        for metric in bands.study.metrics:
            finite = values[metric.name][np.isfinite(values[metric.name])]
            p = np.percentile(finite, PERCENTILES) if finite.size else [math.nan] * 3
            paper = (
                PAPER_MAXIMA[scenario]
                if metric.channel == CHANNEL and metric.stat == "max"
                else math.nan
            )
            rows.append(
                {
                    "scenario": scenario,
                    "metric": metric.name,
                    "cases": int(finite.size),
                    "failed": band.failed,
                    "p5": float(p[0]),
                    "p50": float(p[1]),
                    "p95": float(p[2]),
                    "nominal": float(_nominal(metric, runs[scenario])),
                    "paper": paper,
                }
            )
    return rows


def _text(value: Any) -> str:
    if isinstance(value, float):
        return "" if math.isnan(value) else f"{value:.6g}"
    return str(value)


def write_bands(bands: StudyBands, runs: Mapping[str, Any], out_dir: Path) -> Path:
    """Write ``bands.csv`` and append the bands section to ``summary.md``; return the CSV.

    Args:
        bands: from :func:`load_bands`.
        runs: reproduce's runs by scenario name (see :func:`table_rows`).
        out_dir: reproduce's output directory (``summary.md`` already written).
    """
    rows = table_rows(bands, runs)

    def write_csv(path: Path) -> None:
        with path.open("w", newline="", encoding="utf-8") as handle:
            writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows({k: _text(v) for k, v in row.items()} for row in rows)

    path = write_file(Path(out_dir) / CSV_FILE, write_csv)
    lines = [
        "## Uncertainty bands (rearimpact.paper.bands)",
        "",
        f"Study {bands.study.name} ({bands.study.path.name}), run {bands.directory}: "
        f"{bands.meaning}. Failed cases are left out (column failed). The maxima "
        "columns come from the full-rate channel, not the 1 ms stored curves.",
        "",
        "| scenario | metric | cases | failed | 5 % | 50 % | 95 % | nominal | paper |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for row in rows:
        cells = [
            f"{row[k]:.3g}" if not math.isnan(row[k]) else "n/a"
            for k in ("p5", "p50", "p95", "nominal", "paper")
        ]
        lines.append(
            f"| {row['scenario']} | {row['metric']} | {row['cases']} | "
            f"{row['failed']} | " + " | ".join(cells) + " |"
        )
    summary = Path(out_dir) / "summary.md"
    with summary.open("a", encoding="utf-8") as handle:
        handle.write("\n" + "\n".join(lines) + "\n")
    return path
