"""Run a study's cases in parallel, streaming one table row per finished case to disk.

The executor is any :class:`concurrent.futures.Executor`: a local process pool or a Dask
distributed cluster (:mod:`rearimpact.studies.executors`), so both take the same path.
Each case runs in a worker (:func:`~rearimpact.studies.case_run.run_case`). Output
directory:

- ``results.csv`` (:mod:`rearimpact.studies.results_table`): one row per finished case,
  appended and flushed to disk as each case finishes: ``case``, each varied key, each
  metric's value and time (``<name>_time_s`` [s]), ``status`` (``ok`` or ``failed``),
  ``wall_s`` (the case's run time [s]) and ``error`` (the failure message). Sorted by case
  once every case is in. An interrupted sweep loses only the cases that were running;
  ``resume`` skips every recorded case. A study with several bases has a ``base`` column
  after ``case`` (the scenario's stem).
- for a study with a ``[curves]`` table: ``curves/<case id>.npz``, each finished case's
  time histories (:mod:`rearimpact.studies.curves`), written before the case's row (a resumed
  run runs again any ``ok`` case whose curve file is missing); and ``study.json``, the
  study file and the design keys the command set (``sensitivity --method/--samples/--seed``),
  so that the run can be read back (``reproduce --bands``).
- ``cases/<case id>/``: each case's ``result.npz`` and ``channels.csv`` (``save_results``).
- ``<metric>_vs_<key>.png`` for each metric and varied key, and ``<metric>_heatmap.png``
  for a two-key grid (:mod:`rearimpact.studies.sweep_plots`).

A case that fails (bad value, divergence, an energy balance that does not close, missing
channel: any exception of its run) is recorded with its error and the sweep goes on.

Before the first case runs, the study's metrics are checked against a short run of its
first valid case (:func:`~rearimpact.studies.study_check.check_metrics`) and the output
directory is locked (:mod:`rearimpact.studies.dir_lock`) for the whole sweep, so that a
second sweep on it is refused naming the first. A design that would take more than
:data:`~rearimpact.studies.case_time.LONG_DESIGN` is warned about on stderr: before its first
case at the rate of earlier runs when one is known, else when the first case is in
(:mod:`rearimpact.studies.case_time`). Local workers end when the sweep process dies
(:mod:`rearimpact.studies.pool`); a Dask cluster that has had no worker for
:data:`~rearimpact.studies.executors.LOST_WORKER_GRACE` ends the sweep with an error (the
rows so far stay, for ``--resume``). The warnings a case raises in its worker are issued
again in the sweep's process (:mod:`rearimpact.studies.case_warnings`). Cases of a worker
that is alive but hung (no case finished for
:func:`~rearimpact.studies.case_time.hung_after`) are recorded as failed, ``hung: ...``,
and the sweep ends (``--retry-failed`` runs them again); a local pool's workers are then
killed.
"""

from __future__ import annotations

import csv
import json
import math
import os
import sys
import time
import warnings
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, Executor, wait
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

from rearimpact.config.study import Case, Study, load_study
from rearimpact.exceptions import RearImpactError, ScenarioError
from rearimpact.outputs import check_files, claim, remove_stale_staging, write_text
from rearimpact.progress import Bar
from rearimpact.studies import case_time
from rearimpact.studies.case_run import CaseOutcome, CaseTask, run_case
from rearimpact.studies.curves import CURVES, curve_path, write_curves
from rearimpact.studies.dir_lock import locked
from rearimpact.studies.executors import abandon, executor_for, parallel_cases
from rearimpact.studies.results_table import (
    TABLE,
    header,
    holds_finished_case,
    recorded_rows,
    table_row,
    write_table,
)
from rearimpact.studies.saved_channels import saved_channels
from rearimpact.studies.study_check import check_metrics
from rearimpact.studies.sweep_plots import plot_names, plot_sweep

MANIFEST = "study.json"
CASES = "cases"
POLL_INTERVAL = 1.0
"""How often a sweep waiting for its cases checks the executor is still able to run them [s]."""


@dataclass(frozen=True)
class SweepSummary:
    """What a sweep did.

    Attributes:
        table: the results table.
        total: cases in the study.
        skipped: cases already recorded (resume), not run again.
        ran: indices of the cases run by this call, in completion order.
        failed: failed cases in the table, with their error messages, by case id.
        wall: wall-clock time of this call [s].
        case_wall: sum of the run times of the cases run by this call [s].
    """

    table: Path
    total: int
    skipped: int
    ran: tuple[int, ...]
    failed: dict[str, str]
    wall: float
    case_wall: float

    def lines(self) -> list[str]:
        """The summary printed by ``rearimpact sweep``."""
        lines = [
            f"{len(self.ran)} cases run in {self.wall:.1f} s wall time "
            f"({self.case_wall:.1f} s of case time), {self.skipped} already done; "
            f"{self.total - len(self.failed)} of {self.total} ok, {len(self.failed)} failed"
        ]
        by_error: dict[str, list[str]] = {}
        for case, error in self.failed.items():
            by_error.setdefault(error, []).append(case)
        for error, cases in by_error.items():
            shown = ", ".join(cases[:5]) + (f" and {len(cases) - 5} more" if len(cases) > 5 else "")
            lines.append(f"  failed {shown}: {error}")
        lines.append(f"wrote {self.table}")
        return lines


class SweepProgress:
    """The sweep's progress on stderr: a bar on a terminal, one log line per case otherwise.

    Args:
        total: cases to run in this call; None to give it later to :meth:`start` (as
            :func:`run_sweep` does once it has read the table).
        stream: where to write (default ``sys.stderr``).
    """

    def __init__(self, total: int | None = None, stream: TextIO | None = None) -> None:
        self.stream = stream
        self.bar: Bar | None = None
        if total is not None:
            self.start(total)

    def start(self, total: int) -> None:
        """Begin the bar over ``total`` cases."""
        self.total = total
        self.bar = Bar(total, "sweep", unit="case", stream=self.stream)
        self.started = time.perf_counter()
        self.done = self.failed = 0

    def __call__(self, case: Case, outcome: CaseOutcome) -> None:
        """Account one finished case."""
        self.done += 1
        self.failed += not outcome.ok
        if self.bar.enabled:
            self.bar.update(postfix=f"{self.failed} failed")
            return
        elapsed = time.perf_counter() - self.started
        eta = elapsed / self.done * (self.total - self.done)
        state = "ok" if outcome.ok else f"failed: {outcome.error}"
        self.bar.write(
            f"{case.id} {state} ({outcome.wall:.1f} s); {self.done}/{self.total} "
            f"cases, {self.failed} failed, {elapsed:.0f} s elapsed, ETA {eta:.0f} s"
        )

    def close(self) -> None:
        """End the bar's line."""
        if self.bar is not None:
            self.bar.close()


def _stopped(study: Study, table: Path, recorded: dict, exc: Exception) -> RearImpactError:
    """The error ending a sweep whose executor failed; the rows so far stay for resume."""
    reason = " ".join(f"{type(exc).__name__}: {exc}".split())
    return RearImpactError(
        f"sweep of {study.path} stopped: {reason}; {len(recorded)} cases "
        f"are in {table}; run again with --resume"
    )


def run_sweep(
    study: Study,
    out: Path,
    executor: Executor,
    resume: bool = False,
    save_results: bool = False,
    on_case: Callable[[Case, CaseOutcome], None] | None = None,
    retry_failed: bool = False,
    on_start: Callable[[int], None] | None = None,
    plot: bool = False,
) -> SweepSummary:
    """Run every case of ``study`` not yet in ``out``'s table, streaming rows to it.

    The metrics are checked first (:func:`~rearimpact.studies.study_check.check_metrics`), unless
    ``resume`` finds a finished case of this study in the table (its metrics were
    measured); then ``out`` is locked until the function returns.

    Args:
        study: the study.
        out: output directory (created if needed).
        executor: runs :func:`~rearimpact.studies.case_run.run_case`; e.g. from
            :func:`~rearimpact.studies.executors.local_executor` or
            :func:`~rearimpact.studies.executors.dask_executor`. If it has a ``check()``
            method (:class:`~rearimpact.studies.executors.DaskExecutor`), that is called
            every :data:`POLL_INTERVAL` while no case finishes and may raise to stop the
            sweep.
        resume: continue the table in ``out`` (its finished and failed cases are skipped).
        save_results: also save each case's full result under ``out/cases/<case id>``.
        on_case: called in the calling process after each case's row is on disk.
        retry_failed: with ``resume``, run the table's failed cases again.
        on_start: called with the number of cases to run, before the first is submitted.
        plot: draw the PNG plots (:func:`~rearimpact.studies.sweep_plots.plot_sweep`) once
            every case is in.

    Returns:
        The summary; ``failed`` lists every failed case of the table.

    Raises:
        ScenarioError: a metric names no channel or criterion of the base scenario, ``out``
            holds a table and ``resume`` is false, or the table was written by another
            study.
        DirectoryLocked: another sweep holds ``out``.
        RearImpactError: the executor failed (e.g. a worker process died, a Dask cluster
            lost its workers); the rows written so far stay, so the sweep can be resumed.
    """
    start = time.perf_counter()
    _check_outputs(study, Path(out), resume, plot)
    if not (resume and holds_finished_case(study, Path(out) / TABLE)):
        check_metrics(study)
    with locked(Path(out)) as out:
        table = out / TABLE
        columns = header(study)
        status = columns.index("status")
        recorded = _kept_rows(study, table, resume, retry_failed, status)
        for folder in (out, out / CASES, out / CURVES):
            remove_stale_staging(folder)
        if study.curves is not None:
            recorded = {
                i: row
                for i, row in recorded.items()
                if row[status] != "ok" or curve_path(out, row[0]).is_file()
            }
            _write_manifest(study, out)
        write_table(table, columns, list(recorded.values()))
        pending = [case for case in study.cases if case.index not in recorded]
        if on_start is not None:
            on_start(len(pending))
        tasks = [
            CaseTask(
                case.index,
                study.base_of(case),
                study.case_data(case),
                study.metrics,
                out / CASES / case.id if save_results else None,
                study.curves,
                saved_channels(study),
            )
            for case in pending
        ]
        rate, source = _known_rate(study, recorded, status)
        parallel = parallel_cases(executor) if tasks else 1
        if rate is not None and tasks:
            longest = max(case_time.simulated_seconds(t.data) for t in tasks)
            _warn(case_time.long_design_line(rate * longest, len(tasks), parallel, source))
        ran, case_wall, walls = _stream_rows(
            study, table, executor, tasks, recorded, on_case, rate, parallel
        )
        case_time.store_rate(study.path, case_time.rate_of(walls))
        write_table(table, columns, [recorded[i] for i in sorted(recorded)])
        if plot:
            plot_sweep(study, out)
    failed = {row[0]: row[-1] for _, row in sorted(recorded.items()) if row[status] != "ok"}
    return SweepSummary(
        table,
        len(study.cases),
        len(study.cases) - len(pending),
        tuple(ran),
        failed,
        time.perf_counter() - start,
        case_wall,
    )


def _check_outputs(study: Study, out: Path, resume: bool, plot: bool) -> None:
    """Check before any case that the files the sweep writes in ``out`` may be written.

    A table that ``resume`` continues is this study's (checked by
    :func:`~rearimpact.studies.results_table.recorded_rows`) and is taken as rearimpact's.

    Raises:
        OutputError: ``out`` holds a file of these names that rearimpact did not write.
    """
    names = ([MANIFEST] if study.curves is not None else []) + (plot_names(study) if plot else [])
    if out.is_dir() and resume and (out / TABLE).is_file():
        recorded_rows(study, out / TABLE)
        claim(out, [TABLE])
    check_files(out, [TABLE, *names], "--out")


def _write_manifest(study: Study, out: Path) -> None:
    """Write ``study.json``: what reads the run back needs to load its study again."""
    keys = (
        {}
        if study.sampling is None
        else {
            "method": study.sampling.method,
            "samples": study.sampling.samples,
            "seed": study.sampling.seed,
        }
    )
    manifest = {
        "study": str(study.path),
        "design_keys": keys,
        "name": study.name,
        "design": study.design,
        "bases": [b.stem for b in study.bases],
        "curves": None if study.curves is None else list(study.curves.channels),
    }
    write_text(out / MANIFEST, json.dumps(manifest, indent=1) + "\n", "--out")


def _kept_rows(
    study: Study, table: Path, resume: bool, retry_failed: bool, status: int
) -> dict[int, list[str]]:
    """Return the rows of ``table`` a run keeps, by case index (none for a new table).

    Raises:
        ScenarioError: ``table`` exists and ``resume`` is false, or another study wrote it.
    """
    if not table.exists():
        return {}
    if not resume:
        raise ScenarioError(f"{table} exists; allowed: --resume to continue it, or another --out")
    recorded = recorded_rows(study, table)
    if retry_failed:
        recorded = {i: row for i, row in recorded.items() if row[status] == "ok"}
    return recorded


def _known_rate(
    study: Study, recorded: dict[int, list[str]], status: int
) -> tuple[float | None, str]:
    """The rate [s/s] of the table's finished rows, else the stored one, and its source."""
    wall = header(study).index("wall_s")
    rate = case_time.rate_of(
        (_number(row[wall]), case_time.simulated_seconds(study.case_data(study.cases[i])))
        for i, row in recorded.items()
        if row[status] == "ok"
    )
    if rate is not None:
        return rate, "the cases already in the table"
    return case_time.stored_rate(study.path), "an earlier sweep of this study"


def _number(cell: str) -> float:
    """A table cell as a number, NaN when it is none (a hand-edited table)."""
    try:
        return float(cell)
    except ValueError:
        return math.nan


def _warn(line: str | None) -> None:
    if line is not None:
        print(line, file=sys.stderr, flush=True)


def _stream_rows(
    study: Study,
    table: Path,
    executor: Executor,
    tasks: list[CaseTask],
    recorded: dict[int, list[str]],
    on_case: Callable[[Case, CaseOutcome], None] | None,
    rate: float | None = None,
    parallel: int = 1,
) -> tuple[list[int], float, list[tuple[float, float]]]:
    """Run ``tasks`` and append each row to ``table`` (and ``recorded``) as it finishes.

    A finished case's outcome (its curves too) is let go once its row is on disk: memory
    holds the pending cases, not the finished ones. When no case has finished for
    :func:`~rearimpact.studies.case_time.hung_after` the slowest case (measured, else
    estimated from ``rate``), the unfinished cases are recorded as failed (hung) and the
    executor's work is abandoned (:func:`~rearimpact.studies.executors.abandon`).

    Args:
        study: the study.
        table: the results table, appended to.
        executor: runs the cases.
        tasks: the cases to run.
        recorded: the table's rows by case index, updated as rows are written.
        on_case: as for :func:`run_sweep`.
        rate: the known wall time per simulated second [s/s], or None; without it the
            long-design warning is given when the first case is in.
        parallel: cases the executor runs at once.

    Returns:
        The indices of the cases run, in finishing order, their summed wall time [s],
        and the (wall [s], simulated [s]) pairs of the finished ones.

    Raises:
        RearImpactError: the executor failed (:func:`_stopped`); unfinished tasks are
            cancelled.
    """
    ran: list[int] = []
    case_wall = 0.0
    walls: list[tuple[float, float]] = []
    check = getattr(executor, "check", None)
    warn_long = rate is None and len(tasks) > 1
    slowest = (
        None
        if rate is None
        else rate * max((case_time.simulated_seconds(t.data) for t in tasks), default=0.0)
    )
    with table.open("a", newline="", encoding="utf-8") as handle:
        writer = csv.writer(handle)
        out = table.parent
        pending = {executor.submit(run_case, task): task for task in tasks}
        waiting = set(pending)
        last = time.monotonic()
        try:
            while waiting:
                done, waiting = wait(waiting, POLL_INTERVAL, FIRST_COMPLETED)
                try:
                    if not done and check is not None:
                        check()
                    outcomes: list[CaseOutcome] = sorted(
                        (future.result() for future in done), key=lambda o: o.index
                    )
                except Exception as exc:
                    raise _stopped(study, table, recorded, exc) from exc
                now = time.monotonic()
                if done:
                    last = now
                elif now - last > case_time.hung_after(slowest):
                    message = case_time.hung_message(now - last, slowest)
                    outcomes = [
                        CaseOutcome(pending[f].index, {}, message, now - last)
                        for f in sorted(waiting, key=lambda f: pending[f].index)
                    ]
                    waiting = set()
                    abandon(executor)
                for outcome in outcomes:
                    for text in outcome.warnings:
                        warnings.warn(text, stacklevel=1)
                    row = table_row(study, outcome)
                    if outcome.curves:
                        write_curves(out, row[0], outcome.curves)
                    writer.writerow(row)
                    handle.flush()
                    os.fsync(handle.fileno())
                    recorded[outcome.index] = row
                    ran.append(outcome.index)
                    case_wall += outcome.wall
                    if outcome.ok:
                        slowest = max(slowest or 0.0, outcome.wall)
                        walls.append(
                            (
                                outcome.wall,
                                case_time.simulated_seconds(
                                    study.case_data(study.cases[outcome.index])
                                ),
                            )
                        )
                    if warn_long:
                        warn_long = False
                        _warn(case_time.long_design_line(outcome.wall, len(tasks), parallel))
                    if on_case is not None:
                        on_case(study.cases[outcome.index], outcome)
        finally:
            for future in waiting:
                future.cancel()
    return ran, case_wall, walls


def run_study(
    study_path: str | Path,
    out: str | Path,
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    save_results: bool = False,
    plot: bool = False,
    progress: bool = True,
    retry_failed: bool = False,
) -> SweepSummary:
    """Load a study file and run it (``rearimpact sweep``).

    Args:
        study_path: the study TOML file.
        out: output directory.
        workers: local processes (default: the number of CPUs); unused with ``scheduler``.
        scheduler: a Dask scheduler address; runs the cases on that cluster.
        resume: continue the table in ``out``.
        save_results: also save each case's full result.
        plot: draw the PNG plots once the sweep ends.
        progress: show the progress on stderr (:class:`SweepProgress`).
        retry_failed: with ``resume``, run the table's failed cases again.

    Returns:
        The sweep's summary.
    """
    study = load_study(study_path)
    bar = SweepProgress() if progress else None
    context = executor_for(scheduler, workers)
    try:
        with context as executor:
            return run_sweep(
                study,
                Path(out),
                executor,
                resume,
                save_results,
                bar,
                retry_failed,
                bar and bar.start,
                plot,
            )
    finally:
        if bar is not None:
            bar.close()
