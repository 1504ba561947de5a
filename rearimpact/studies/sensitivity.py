"""Global sensitivity analysis of a study: which parameters drive each metric.

``rearimpact sensitivity STUDY --out DIR`` runs the cases of a ``sensitivity`` design
(:mod:`rearimpact.config.sampling`) through the sweep engine (:func:`run_sweep`: local pool
or Dask, streamed and resumable ``results.csv``, failures recorded, metrics checked and
``DIR`` locked before the first case), then hands the metrics to SALib's estimators:

- Morris (``SALib.analyze.morris``): ``mu_star`` (mean absolute elementary effect),
  ``mu_star_conf`` (half-width of its bootstrap 95 % interval), ``mu`` and ``sigma``
  (spread of the effects: interaction or non-linearity). The effects are taken in
  quantile space, ``Δy / Δu`` for a step ``Δu`` of 2/3 of the unit range: each index is
  in the metric's unit, the change across a parameter's whole range were the response
  linear, comparable between parameters. SALib gives no interval for ``sigma``.
- Sobol (``SALib.analyze.sobol``): first-order ``S1`` and total ``ST`` indices [-] with
  the half-widths of their bootstrap 95 % intervals ``S1_conf``, ``ST_conf``.

Outputs in ``DIR``: ``indices.csv`` (parameter, metric, the indices), ``samples.csv`` (the
sweep's table: every case, its parameter values and metrics, status), one bar chart per
metric ``<metric>.png``. A metric with a failed case (or no value) gets no Sobol indices;
Morris drops the trajectories holding one. For Sobol, :func:`ranking` says whether the
total indices' intervals separate the parameters, and if not, how many base points would.
"""

from __future__ import annotations

import csv
import math
import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rearimpact.config.sampling import MORRIS_LEVELS, case_count, unit_problem
from rearimpact.config.study import Study, load_study
from rearimpact.exceptions import ScenarioError
from rearimpact.outputs import check_files, write_file
from rearimpact.studies.executors import executor_for
from rearimpact.studies.results_table import TABLE, read_table
from rearimpact.studies.sweep import SweepProgress, SweepSummary, run_sweep

INDICES = "indices.csv"
SAMPLES = "samples.csv"
COLUMNS = {
    "morris": ("mu_star", "mu_star_conf", "mu", "sigma"),
    "sobol": ("S1", "S1_conf", "ST", "ST_conf"),
}
"""The index columns of ``indices.csv`` for each method."""
RESAMPLES = 1000
"""Bootstrap resamples of the confidence intervals."""
CONFIDENCE = 0.95
INFLUENTIAL = 0.05
"""Total index [-] under which a parameter whose interval also lies below it is taken as
not influential: the ranking need not separate such parameters from each other."""


def indices(study: Study, metrics: dict[str, np.ndarray]) -> tuple[list[dict], list[str]]:
    """Return the index rows of each metric of ``metrics`` (values in case order).

    Returns:
        One row per parameter and metric (``parameter``, ``metric``, the method's
        :data:`COLUMNS`; NaN where a metric has no indices), and the notes to print.
    """
    sampling = study.sampling
    names = study.parameters
    problem = unit_problem(names)
    d = len(names)
    rows, notes = [], []
    for metric, y in metrics.items():
        bad = ~np.isfinite(y)
        result = None
        if sampling.method == "morris":
            keep = ~bad.reshape(-1, d + 1).any(axis=1)
            if keep.sum() >= 2:
                if not keep.all():
                    notes.append(
                        f"{metric}: {int((~keep).sum())} of {keep.size} trajectories "
                        "dropped (a case failed or has no value)"
                    )
                from SALib.analyze import morris

                rows_kept = np.repeat(keep, d + 1)
                result = morris.analyze(
                    problem,
                    sampling.unit[rows_kept],
                    y[rows_kept],
                    num_resamples=RESAMPLES,
                    conf_level=CONFIDENCE,
                    num_levels=MORRIS_LEVELS,
                    seed=sampling.seed,
                )
        elif not bad.any():
            from SALib.analyze import sobol

            result = sobol.analyze(
                problem,
                y,
                calc_second_order=False,
                num_resamples=RESAMPLES,
                conf_level=CONFIDENCE,
                seed=sampling.seed,
            )
        if result is None:
            notes.append(
                f"{metric}: no {sampling.method} indices ({int(bad.sum())} of "
                f"{y.size} cases failed or have no value)"
            )
        for j, name in enumerate(names):
            values = {
                c: math.nan if result is None else float(result[c][j])
                for c in COLUMNS[sampling.method]
            }
            rows.append({"parameter": name, "metric": metric, **values})
    return rows, notes


def write_indices(path: Path, rows: list[dict]) -> None:
    """Write ``rows`` (from :func:`indices`) as CSV; NaN as an empty cell."""

    def write(staged: Path) -> None:
        with staged.open("w", newline="", encoding="utf-8") as handle:
            writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
            writer.writeheader()
            for row in rows:
                writer.writerow(
                    {
                        k: ""
                        if isinstance(v, float) and math.isnan(v)
                        else (repr(v) if isinstance(v, float) else v)
                        for k, v in row.items()
                    }
                )

    write_file(path, write, "--out")


@dataclass(frozen=True)
class Ranking:
    """Whether a metric's Sobol total indices rank its parameters.

    Attributes:
        metric: the metric.
        unresolved: adjacent pairs (in decreasing ``ST``) whose intervals overlap, at least
            one of them influential (:data:`INFLUENTIAL`).
        samples_needed: base points that would separate them, assuming the intervals
            shrink as 1/sqrt(samples) (a power of two); 0 when resolved, -1 for a tie.
    """

    metric: str
    unresolved: tuple[tuple[str, str], ...]
    samples_needed: int

    def line(self, study: Study) -> str:
        """The line printed for this metric."""
        if not self.unresolved:
            return (
                f"{self.metric}: the total indices' 95 % intervals rank the parameters "
                f"(those whose intervals lie below ST = {INFLUENTIAL:g} need no ranking)"
            )
        pairs = ", ".join(f"{a} / {b}" for a, b in self.unresolved)
        if self.samples_needed < 0:
            return f"{self.metric}: cannot rank {pairs}: their total indices are equal within 0.001"
        runs = case_count("sobol", self.samples_needed, len(study.parameters))
        return (
            f"{self.metric}: the total indices' 95 % intervals do not rank {pairs}; "
            f"about --samples {self.samples_needed} ({runs} runs) would"
        )


def ranking(study: Study, rows: list[dict], metric: str) -> Ranking:
    """Check the Sobol total indices of ``metric`` in ``rows`` rank the parameters."""
    mine = sorted(
        (r for r in rows if r["metric"] == metric and not math.isnan(r["ST"])),
        key=lambda r: -r["ST"],
    )
    unresolved, factor = [], 1.0
    for a, b in zip(mine, mine[1:], strict=False):
        overlap = a["ST"] - a["ST_conf"] <= b["ST"] + b["ST_conf"]
        negligible = a["ST"] + a["ST_conf"] < INFLUENTIAL
        if not overlap or negligible:
            continue
        unresolved.append((a["parameter"], b["parameter"]))
        gap = a["ST"] - b["ST"]
        factor = math.inf if gap < 1e-3 else max(factor, ((a["ST_conf"] + b["ST_conf"]) / gap) ** 2)
    if not unresolved:
        return Ranking(metric, (), 0)
    if math.isinf(factor):
        return Ranking(metric, tuple(unresolved), -1)
    needed = 2 ** math.ceil(math.log2(study.sampling.samples * factor))
    return Ranking(metric, tuple(unresolved), needed)


def plot_indices(study: Study, rows: list[dict], out: Path) -> list[Path]:
    """Draw a bar chart of each metric's indices (with their intervals) as ``<metric>.png``."""
    from matplotlib.figure import Figure

    from rearimpact.studies.sweep_plots import DPI

    method = study.sampling.method
    written = []
    for metric in dict.fromkeys(r["metric"] for r in rows):
        mine = [r for r in rows if r["metric"] == metric]
        labels = [
            f"{r['parameter']}\n{study.distributions[r['parameter']].describe()}" for r in mine
        ]
        fig = Figure(figsize=(7.5, 1.2 + 0.55 * len(mine)), dpi=DPI, layout="constrained")
        ax = fig.add_subplot()
        y = np.arange(len(mine))
        if method == "morris":
            bars = (("mu_star", "mu_star_conf", "μ* (mean |effect|)"), ("sigma", None, "σ"))
            ax.set_xlabel(f"change of {metric} over each parameter's range")
        else:
            bars = (("S1", "S1_conf", "first order S1"), ("ST", "ST_conf", "total ST"))
            ax.set_xlabel("Sobol index [-] (share of the variance)")
        height = 0.38
        for k, (column, conf, label) in enumerate(bars):
            err = None if conf is None else [r[conf] for r in mine]
            ax.barh(
                y + (k - 0.5) * height,
                [r[column] for r in mine],
                height,
                xerr=err,
                capsize=3,
                label=label + (" ± 95 % interval" if conf else ""),
            )
        ax.set_yticks(y, labels, fontsize=7)
        ax.invert_yaxis()
        ax.axvline(0.0, color="black", linewidth=0.6)
        ax.grid(axis="x", alpha=0.3)
        ax.legend(fontsize=7, loc="lower right")
        runs = len(study.cases)
        ax.set_title(f"{study.name}: {metric} ({method}, {runs} runs)", fontsize=10)
        path = out / f"{metric}.png"
        write_file(path, fig.savefig, "--out")
        written.append(path)
    return written


def metric_values(study: Study, table: Path) -> dict[str, np.ndarray]:
    """Return each metric's values in case order from a finished sweep table (NaN: none)."""
    columns, rows = read_table(table)
    by_case = {row[0]: row for row in rows}
    status = columns.index("status")
    out = {}
    for m in study.metrics:
        k = columns.index(m.name)
        out[m.name] = np.array(
            [
                float(by_case[c.id][k])
                if c.id in by_case and by_case[c.id][status] == "ok" and by_case[c.id][k]
                else math.nan
                for c in study.cases
            ]
        )
    return out


@dataclass(frozen=True)
class SensitivityReport:
    """What a sensitivity run did: the sweep's summary, the files and the notes to print."""

    sweep: SweepSummary
    written: tuple[Path, ...]
    notes: tuple[str, ...]

    def lines(self) -> list[str]:
        """The summary printed by ``rearimpact sensitivity``."""
        return [*self.sweep.lines(), *self.notes, *(f"wrote {path}" for path in self.written)]


def analyse(study: Study, out: Path) -> tuple[tuple[Path, ...], tuple[str, ...]]:
    """Write ``indices.csv``, ``samples.csv`` and the bar charts of a finished sweep in ``out``."""
    rows, notes = indices(study, metric_values(study, out / TABLE))
    write_indices(out / INDICES, rows)
    write_file(out / SAMPLES, lambda staged: shutil.copyfile(out / TABLE, staged), "--out")
    charts = plot_indices(study, rows, out)
    if study.sampling.method == "sobol":
        notes += [ranking(study, rows, m.name).line(study) for m in study.metrics]
    return (out / INDICES, out / SAMPLES, *charts), tuple(notes)


def load(
    study_path: str | Path,
    method: str | None = None,
    samples: int | None = None,
    seed: int | None = None,
) -> Study:
    """Load a study with a ``sensitivity`` design; the arguments replace its design keys.

    Raises:
        ScenarioError: the study is not a sensitivity design, or any value is not allowed.
    """
    keys = {
        k: v for k, v in (("method", method), ("samples", samples), ("seed", seed)) if v is not None
    }
    study = load_study(study_path, keys)
    if study.sampling is None:
        raise ScenarioError(
            f"{study.path}: design.type = {study.design!r}; allowed: "
            "'sensitivity' (parameters with ranges or distributions, see "
            "rearimpact/config/study.py)"
        )
    return study


def run_sensitivity(
    study: Study,
    out: str | Path,
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    progress: bool = True,
) -> SensitivityReport:
    """Run the cases of ``study`` (from :func:`load`) and write its indices and charts.

    Args:
        study: a study with a ``sensitivity`` design.
        out: output directory.
        workers: local processes (default: the number of CPUs); unused with ``scheduler``.
        scheduler: a Dask scheduler address; runs the cases on that cluster.
        resume: continue the table in ``out`` (the same study, method, samples and seed).
        progress: show the progress on stderr.
    """
    out = Path(out)
    check_files(out, [INDICES, SAMPLES, *(f"{m.name}.png" for m in study.metrics)], "--out")
    bar = SweepProgress() if progress else None
    context = executor_for(scheduler, workers)
    try:
        with context as executor:
            summary = run_sweep(
                study, out, executor, resume, on_case=bar, on_start=bar and bar.start
            )
    finally:
        if bar is not None:
            bar.close()
    written, notes = analyse(study, out)
    return SensitivityReport(summary, written, notes)
