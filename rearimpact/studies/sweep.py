"""Run a study's cases in parallel, streaming one table row per finished case to disk.

The executor is any :class:`concurrent.futures.Executor`: a local process pool
(:func:`local_executor`) or a Dask distributed cluster (:func:`dask_executor`, needs the
optional ``distributed`` package), so both take the same path. Output directory:

- ``results.csv``: one row per finished case, appended and flushed to disk as each case
  finishes: ``case``, each varied key, each metric's value and time (``<name>_time_s``
  [s]), ``status`` (``ok`` or ``failed``), ``wall_s`` (the case's run time [s]) and
  ``error`` (the failure message). Sorted by case once every case is in. An interrupted
  sweep loses only the cases that were running; ``resume`` skips every recorded case.
  A study with several bases has a ``base`` column after ``case`` (the scenario's stem).
- for a study with a ``[curves]`` table: ``curves/<case id>.npz``, each finished case's
  time histories (:mod:`rearimpact.studies.curves`), written before the case's row (a resumed
  run runs again any ``ok`` case whose curve file is missing); and ``study.json``, the
  study file and the design keys the command set (``sensitivity --method/--samples/--seed``),
  so that the run can be read back (``reproduce --bands``).
- ``cases/<case id>/``: each case's ``result.npz`` and ``channels.csv`` (``save_results``).
- ``<metric>_vs_<key>.png`` for each metric and varied key, and ``<metric>_heatmap.png``
  for a two-key grid (:func:`plot_sweep`).

A case that fails (bad value, divergence, an energy balance that does not close, missing
channel: any exception of its run) is recorded with its error and the sweep goes on.

Before the first case runs, the study's metrics are checked against a short run of its
first valid case (:func:`~rearimpact.studies.study_check.check_metrics`) and the output directory is
locked (:mod:`rearimpact.studies.dir_lock`) for the whole sweep, so that a second sweep on it is
refused naming the first. A design that would take more than
:data:`~rearimpact.studies.case_time.LONG_DESIGN` is warned about on stderr: before its first
case at the rate of earlier runs when one is known, else when the first case is in
(:mod:`rearimpact.studies.case_time`). Local workers end when the sweep process dies
(:mod:`rearimpact.studies.pool`); a Dask cluster that has had no worker for
:data:`LOST_WORKER_GRACE` ends the sweep with an error (the rows so far stay, for
``--resume``). The warnings a case raises in its worker are issued again in the sweep's
process (:mod:`rearimpact.studies.case_warnings`). Cases of a worker that is alive but
hung (no case finished for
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
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, Executor, Future, ProcessPoolExecutor, wait
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import TextIO

import numpy as np

from rearimpact.config.study import Case, Curves, Metric, Study, Value, load_study
from rearimpact.exceptions import RearImpactError, ScenarioError
from rearimpact.outputs import check_files, claim, remove_stale_staging, write_file, write_text
from rearimpact.progress import Bar
from rearimpact.studies import case_time
from rearimpact.studies.case_warnings import kept_warnings
from rearimpact.studies.curves import CURVES, curve_path, resample, write_curves
from rearimpact.studies.dir_lock import locked
from rearimpact.studies.pool import process_pool
from rearimpact.studies.saved_channels import keep_channels, saved_channels
from rearimpact.studies.study_check import check_metrics

SCHEDULER_SCHEMES = ("tcp", "tls")
"""Protocols ``--scheduler`` takes (tls with Dask's TLS configuration)."""
TABLE = "results.csv"
MANIFEST = "study.json"
CASES = "cases"
FIGSIZE = (6.4, 4.8)  # [in]
DPI = 150
POLL_INTERVAL = 1.0
"""How often a sweep waiting for its cases checks the executor is still able to run them [s]."""
LOST_WORKER_GRACE = 30.0
"""How long a Dask cluster may have no worker before the sweep gives up [s] (a nanny
restarts a dead worker within a few seconds)."""


@dataclass(frozen=True)
class CaseTask:
    """What a worker needs to run one case (small, picklable, no study).

    Attributes:
        index: the case's index in the study.
        scenario_path: the base scenario file (relative paths resolve against it).
        data: the case's scenario tables.
        metrics: what to measure.
        save_dir: where to save the full result, or None.
        curves: the time histories to return, or None.
        saved_channels: the channels the saved result keeps, or None for every channel
            (:mod:`~rearimpact.studies.saved_channels`).
    """

    index: int
    scenario_path: Path
    data: dict
    metrics: tuple[Metric, ...]
    save_dir: Path | None = None
    curves: Curves | None = None
    saved_channels: tuple[str, ...] | None = None


@dataclass(frozen=True)
class CaseOutcome:
    """The measured metrics of one case, or why it failed.

    Attributes:
        index: the case's index in the study.
        values: each metric column (value, then ``<name>_time_s`` [s]); NaN if unavailable.
        error: ``""`` for a finished case, else ``"<ExceptionType>: <message>"``.
        wall: wall-clock time of the case [s].
        curves: the resampled time histories (:func:`~rearimpact.studies.curves.resample`)
            of a finished case whose task asked for them, else empty.
        warnings: the texts of the warnings the case raised, each once
            (:func:`~rearimpact.studies.case_warnings.kept_warnings`).
    """

    index: int
    values: dict[str, float]
    error: str
    wall: float
    curves: dict[str, np.ndarray] = field(default_factory=dict)
    warnings: tuple[str, ...] = ()

    @property
    def ok(self) -> bool:
        """True when the case finished."""
        return not self.error


def _measure(result, metrics: tuple[Metric, ...]) -> dict[str, float]:
    criteria = None
    if any(m.criterion for m in metrics):
        from rearimpact.analysis.injury import injury_criteria

        criteria = injury_criteria(result)
    out: dict[str, float] = {}
    for m in metrics:
        if m.channel:
            value, at = m.evaluate(np.asarray(result.time), result.channel(m.channel))
        elif m.criterion in criteria.values:
            c = criteria.values[m.criterion]
            value, at = c.value, math.nan if c.time is None else c.time
        elif m.criterion in criteria.unavailable:
            value, at = math.nan, math.nan
        else:
            known = [*criteria.values, *criteria.unavailable]
            raise ScenarioError(f"criterion = '{m.criterion}' is not computed; allowed: "
                                f"{', '.join(known)}")
        out.update(zip(m.columns, (float(value), float(at)), strict=True))
    return out


def run_case(task: CaseTask) -> CaseOutcome:
    """Validate, simulate and measure one case; any exception becomes a failed outcome."""
    from rearimpact.config.scenario import scenario_from_data
    from rearimpact.engine.simulation import simulate

    start = time.perf_counter()
    with kept_warnings() as raised:
        try:
            result = simulate(scenario_from_data(task.data, task.scenario_path))
            values = _measure(result, task.metrics)
            curves = {} if task.curves is None else resample(
                np.asarray(result.time), {c: result.channel(c) for c in task.curves.channels},
                task.curves)
            if task.save_dir is not None:
                keep_channels(result, task.saved_channels).save(task.save_dir,
                                                                clean_staging=False)
        except Exception as exc:
            message = " ".join(f"{type(exc).__name__}: {exc}".split())
            return CaseOutcome(task.index, {}, message, time.perf_counter() - start,
                               warnings=tuple(dict.fromkeys(raised)))
    return CaseOutcome(task.index, values, "", time.perf_counter() - start, curves,
                       tuple(dict.fromkeys(raised)))


def header(study: Study) -> list[str]:
    """The columns of the results table."""
    metric_columns = [c for m in study.metrics for c in m.columns]
    return ["case", *_base_column(study), *study.parameters, *metric_columns, "status",
            "wall_s", "error"]


def _base_column(study: Study, case: Case | None = None) -> list[str]:
    """The ``base`` header (no case) or cell of a study with several bases, else nothing."""
    if len(study.bases) < 2:
        return []
    return ["base"] if case is None else [study.base_of(case).stem]


def _cell(value: Value | float) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "" if math.isnan(value) else repr(value)
    return str(value)


def _case_cells(study: Study, case: Case) -> list[str]:
    """The cells that say which case a row is, after its id: its base, then its values."""
    return [*_base_column(study, case), *(_cell(case.values[k]) for k in study.parameters)]


def _row(study: Study, outcome: CaseOutcome) -> list[str]:
    case = study.cases[outcome.index]
    metric_columns = [c for m in study.metrics for c in m.columns]
    return [case.id, *_case_cells(study, case),
            *(_cell(outcome.values.get(c, math.nan)) for c in metric_columns),
            "ok" if outcome.ok else "failed", f"{outcome.wall:.3f}", outcome.error]


def read_table(path: Path) -> tuple[list[str], list[list[str]]]:
    """Return the header and rows of a results table, dropping a partly written last row.

    Raises:
        ScenarioError: the file is not UTF-8 CSV text.
    """
    try:
        with path.open(encoding="utf-8", newline="") as handle:
            text = handle.read()
        if text and not text.endswith("\n"):
            text = text[: text.rfind("\n") + 1]
        rows = list(csv.reader(text.splitlines(keepends=True)))
    except (UnicodeDecodeError, csv.Error, OSError) as exc:
        raise ScenarioError(f"{path}: not a results table ({exc}); allowed: the UTF-8 CSV "
                            "table written by rearimpact sweep") from None
    return (rows[0], rows[1:]) if rows else ([], [])


def _write_table(path: Path, columns: list[str], rows: list[list[str]]) -> None:
    def write(staged: Path) -> None:
        with staged.open("w", newline="", encoding="utf-8") as handle:
            writer = csv.writer(handle)
            writer.writerow(columns)
            writer.writerows(rows)

    write_file(path, write, "--out")


def recorded_rows(study: Study, path: Path) -> dict[int, list[str]]:
    """Check an existing table belongs to ``study``; return its rows by case index."""
    columns, rows = read_table(path)
    expected = header(study)
    if columns != expected:
        raise ScenarioError(f"{path}: columns {columns} differ from this study's {expected}; "
                            "allowed: a table written by the same study (or another --out)")
    ids = {case.id: case for case in study.cases}
    recorded: dict[int, list[str]] = {}
    for row in rows:
        case = ids.get(row[0]) if len(row) == len(expected) else None
        cells = _case_cells(study, case) if case else None
        if case is None or row[1:1 + len(cells)] != cells or case.index in recorded:
            raise ScenarioError(f"{path}: row {row} is not a case of {study.path} (or is "
                                "repeated); allowed: a table written by the same study")
        recorded[case.index] = row
    return recorded


def _measured(study: Study, path: Path) -> bool:
    """True when ``path`` is a table of ``study`` holding a finished case."""
    if not path.exists():
        return False
    columns, rows = read_table(path)
    return columns == header(study) and any(
        len(row) == len(columns) and row[columns.index("status")] == "ok" for row in rows)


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
        lines = [f"{len(self.ran)} cases run in {self.wall:.1f} s wall time "
                 f"({self.case_wall:.1f} s of case time), {self.skipped} already done; "
                 f"{self.total - len(self.failed)} of {self.total} ok, {len(self.failed)} failed"]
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
        self.bar.write(f"{case.id} {state} ({outcome.wall:.1f} s); {self.done}/{self.total} "
                       f"cases, {self.failed} failed, {elapsed:.0f} s elapsed, ETA {eta:.0f} s")

    def close(self) -> None:
        """End the bar's line."""
        if self.bar is not None:
            self.bar.close()


def _stopped(study: Study, table: Path, recorded: dict, exc: Exception) -> RearImpactError:
    """The error ending a sweep whose executor failed; the rows so far stay for resume."""
    reason = " ".join(f"{type(exc).__name__}: {exc}".split())
    return RearImpactError(f"sweep of {study.path} stopped: {reason}; {len(recorded)} cases "
                           f"are in {table}; run again with --resume")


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
        executor: runs :func:`run_case`; e.g. from :func:`local_executor` or
            :func:`dask_executor`. If it has a ``check()`` method (:class:`DaskExecutor`),
            that is called every :data:`POLL_INTERVAL` while no case finishes and may
            raise to stop the sweep.
        resume: continue the table in ``out`` (its finished and failed cases are skipped).
        save_results: also save each case's full result under ``out/cases/<case id>``.
        on_case: called in the calling process after each case's row is on disk.
        retry_failed: with ``resume``, run the table's failed cases again.
        on_start: called with the number of cases to run, before the first is submitted.
        plot: draw the PNG plots (:func:`plot_sweep`) once every case is in.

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
    if not (resume and _measured(study, Path(out) / TABLE)):
        check_metrics(study)
    with locked(Path(out)) as out:
        table = out / TABLE
        columns = header(study)
        status = columns.index("status")
        recorded = _kept_rows(study, table, resume, retry_failed, status)
        for folder in (out, out / CASES, out / CURVES):
            remove_stale_staging(folder)
        if study.curves is not None:
            recorded = {i: row for i, row in recorded.items() if row[status] != "ok"
                        or curve_path(out, row[0]).is_file()}
            _write_manifest(study, out)
        _write_table(table, columns, list(recorded.values()))
        pending = [case for case in study.cases if case.index not in recorded]
        if on_start is not None:
            on_start(len(pending))
        tasks = [CaseTask(case.index, study.base_of(case), study.case_data(case), study.metrics,
                          out / CASES / case.id if save_results else None, study.curves,
                          saved_channels(study))
                 for case in pending]
        rate, source = _known_rate(study, recorded, status)
        parallel = parallel_cases(executor) if tasks else 1
        if rate is not None and tasks:
            longest = max(case_time.simulated_seconds(t.data) for t in tasks)
            _warn(case_time.long_design_line(rate * longest, len(tasks), parallel, source))
        ran, case_wall, walls = _stream_rows(study, table, executor, tasks, recorded, on_case,
                                             rate, parallel)
        case_time.store_rate(study.path, case_time.rate_of(walls))
        _write_table(table, columns, [recorded[i] for i in sorted(recorded)])
        if plot:
            plot_sweep(study, out)
    failed = {row[0]: row[-1] for _, row in sorted(recorded.items()) if row[status] != "ok"}
    return SweepSummary(table, len(study.cases), len(study.cases) - len(pending), tuple(ran),
                        failed, time.perf_counter() - start, case_wall)


def _check_outputs(study: Study, out: Path, resume: bool, plot: bool) -> None:
    """Check before any case that the files the sweep writes in ``out`` may be written.

    A table that ``resume`` continues is this study's (checked by :func:`recorded_rows`)
    and is taken as rearimpact's.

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
    keys = {} if study.sampling is None else {
        "method": study.sampling.method, "samples": study.sampling.samples,
        "seed": study.sampling.seed}
    manifest = {"study": str(study.path), "design_keys": keys, "name": study.name,
                "design": study.design, "bases": [b.stem for b in study.bases],
                "curves": None if study.curves is None else list(study.curves.channels)}
    write_text(out / MANIFEST, json.dumps(manifest, indent=1) + "\n", "--out")


def _kept_rows(study: Study, table: Path, resume: bool, retry_failed: bool,
               status: int) -> dict[int, list[str]]:
    """Return the rows of ``table`` a run keeps, by case index (none for a new table).

    Raises:
        ScenarioError: ``table`` exists and ``resume`` is false, or another study wrote it.
    """
    if not table.exists():
        return {}
    if not resume:
        raise ScenarioError(f"{table} exists; allowed: --resume to continue it, or "
                            "another --out")
    recorded = recorded_rows(study, table)
    if retry_failed:
        recorded = {i: row for i, row in recorded.items() if row[status] == "ok"}
    return recorded


def _known_rate(study: Study, recorded: dict[int, list[str]], status: int
                ) -> tuple[float | None, str]:
    """The rate [s/s] of the table's finished rows, else the stored one, and its source."""
    wall = header(study).index("wall_s")
    rate = case_time.rate_of((_number(row[wall]), case_time.simulated_seconds(
        study.case_data(study.cases[i]))) for i, row in recorded.items() if row[status] == "ok")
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
    executor's work is abandoned (:func:`_abandon`).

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
    slowest = None if rate is None else rate * max(
        (case_time.simulated_seconds(t.data) for t in tasks), default=0.0)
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
                        (future.result() for future in done), key=lambda o: o.index)
                except Exception as exc:
                    raise _stopped(study, table, recorded, exc) from exc
                now = time.monotonic()
                if done:
                    last = now
                elif now - last > case_time.hung_after(slowest):
                    message = case_time.hung_message(now - last, slowest)
                    outcomes = [CaseOutcome(pending[f].index, {}, message, now - last)
                                for f in sorted(waiting, key=lambda f: pending[f].index)]
                    waiting = set()
                    _abandon(executor)
                for outcome in outcomes:
                    for text in outcome.warnings:
                        warnings.warn(text, stacklevel=1)
                    row = _row(study, outcome)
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
                        walls.append((outcome.wall, case_time.simulated_seconds(
                            study.case_data(study.cases[outcome.index]))))
                    if warn_long:
                        warn_long = False
                        _warn(case_time.long_design_line(outcome.wall, len(tasks), parallel))
                    if on_case is not None:
                        on_case(study.cases[outcome.index], outcome)
        finally:
            for future in waiting:
                future.cancel()
    return ran, case_wall, walls


def _abandon(executor: Executor) -> None:
    """Stop waiting for an executor's hung work.

    A local pool's workers are killed (its shutdown would wait for them forever); a Dask
    cluster's futures are cancelled by the caller and its workers are the cluster's.
    """
    if isinstance(executor, ProcessPoolExecutor):
        for process in list((getattr(executor, "_processes", None) or {}).values()):
            process.kill()


def parallel_cases(executor: Executor) -> int:
    """How many cases ``executor`` runs at once: a pool's workers, a Dask cluster's."""
    if isinstance(executor, DaskExecutor):
        try:
            return max(len(executor.client.scheduler_info()["workers"]), 1)
        except (OSError, TimeoutError):
            return 1
    return max(int(getattr(executor, "_max_workers", 1) or 1), 1)


def local_executor(workers: int | None = None) -> ProcessPoolExecutor:
    """A process pool of ``workers`` processes (default: the number of CPUs).

    Its workers end when the sweep process dies (:func:`rearimpact.studies.pool.process_pool`).
    """
    return process_pool(workers)


class DaskExecutor(Executor):
    """A Dask client's ``concurrent.futures`` executor that notices a cluster with no worker.

    Args:
        client: a connected ``distributed.Client``.
    """

    def __init__(self, client) -> None:
        self.client = client
        self.executor = client.get_executor(pure=False)
        self.without_workers_since: float | None = None

    def submit(self, fn, /, *args, **kwargs) -> Future:
        """Run ``fn(*args, **kwargs)`` on the cluster."""
        return self.executor.submit(fn, *args, **kwargs)

    def check(self) -> None:
        """Raise once the cluster has had no worker for :data:`LOST_WORKER_GRACE`.

        Raises:
            RearImpactError: no worker for that long, or the scheduler is unreachable.
        """
        try:
            workers = len(self.client.scheduler_info()["workers"])
        except (OSError, TimeoutError) as exc:
            raise RearImpactError(f"lost the Dask scheduler {self.client.scheduler.address}: "
                                  f"{exc}") from None
        now = time.monotonic()
        if workers:
            self.without_workers_since = None
            return
        if self.without_workers_since is None:
            self.without_workers_since = now
        if now - self.without_workers_since >= LOST_WORKER_GRACE:
            raise RearImpactError(f"the Dask cluster at {self.client.scheduler.address} has "
                                  f"had no worker for {LOST_WORKER_GRACE:g} s (its workers "
                                  "died or left); start workers on it")


def check_scheduler_address(address: str) -> None:
    """Raise unless ``address`` is a Dask scheduler address such as ``tcp://host:8786``.

    Raises:
        RearImpactError: ``distributed`` is not installed, or the address is malformed.
    """
    try:
        from distributed.comm import get_address_host_port
    except ImportError:
        raise RearImpactError("--scheduler needs the optional 'distributed' package: "
                              "pip install 'rearimpact[dask]'") from None
    scheme = address.split("://", 1)[0] if "://" in address else "tcp"
    if scheme not in SCHEDULER_SCHEMES:
        raise RearImpactError(f"--scheduler {address!r}: the protocol {scheme}:// is not "
                              f"supported; allowed: {', '.join(SCHEDULER_SCHEMES)}, e.g. "
                              "tcp://127.0.0.1:8786 or tls://host:8786")
    try:
        get_address_host_port(address)
    except ValueError as exc:
        raise RearImpactError(f"--scheduler {address!r}: {exc}; allowed: an address such as "
                              "tcp://127.0.0.1:8786 or tcp://[::1]:8786") from None
    if scheme == "tls":
        _check_tls(address)


def _check_tls(address: str) -> None:
    """Raise unless Dask's configuration gives a TLS client its certificates.

    Raises:
        RearImpactError: no ``distributed.comm.tls`` client configuration, or one that
            cannot be read (naming Dask's complaint).
    """
    from distributed import Security

    try:
        context = Security().get_connection_args("client")["ssl_context"]
    except (OSError, ValueError, TypeError) as exc:
        raise RearImpactError(f"--scheduler {address!r}: the Dask TLS configuration cannot be "
                              f"used ({' '.join(str(exc).split())}); allowed: valid "
                              "distributed.comm.tls settings") from None
    if context is None:
        raise RearImpactError(
            f"--scheduler {address!r}: a tls:// scheduler needs the client's certificates, "
            "and Dask's configuration names none; allowed: set distributed.comm.tls.ca-file, "
            "distributed.comm.tls.client.cert and .key (a Dask YAML file or "
            "DASK_DISTRIBUTED__COMM__TLS__CA_FILE and the like), or a tcp:// address")


@contextmanager
def dask_executor(address: str) -> Iterator[DaskExecutor]:
    """Connect to a running Dask scheduler; yield its executor.

    Args:
        address: the scheduler, e.g. ``tcp://127.0.0.1:8786``.

    Raises:
        RearImpactError: ``distributed`` is not installed, the address is malformed or
            the scheduler is unreachable.
    """
    check_scheduler_address(address)
    from distributed import Client

    try:
        client = Client(address, timeout="10s")
    except (OSError, TimeoutError, TypeError, ValueError) as exc:
        raise RearImpactError(f"cannot reach the Dask scheduler at {address}: "
                              f"{' '.join(str(exc).split())}") from None
    try:
        yield DaskExecutor(client)
    finally:
        client.close()


def executor_for(scheduler: str | None, workers: int | None):
    """The executor context of ``--scheduler`` (Dask) if given, else of ``--workers``.

    An empty ``--scheduler ''`` (an unset shell variable) is an address to check, not
    the local pool: :func:`check_scheduler_address` refuses it.
    """
    return dask_executor(scheduler) if scheduler is not None else local_executor(workers)


def _numeric(values: list[Value]) -> bool:
    return all(isinstance(v, int | float) and not isinstance(v, bool) for v in values)


def _metric_values(study: Study, table: Path
                   ) -> tuple[list[Case], np.ndarray, dict[str, np.ndarray]]:
    """Return the table's cases, which failed, and each metric's values (NaN if none)."""
    columns, rows = read_table(table)
    ids = {case.id: case for case in study.cases}
    cases = [ids[row[0]] for row in rows]
    failed = np.array([row[columns.index("status")] != "ok" for row in rows], dtype=bool)
    values = {m.name: np.array([float(row[columns.index(m.name)] or "nan") for row in rows])
              for m in study.metrics}
    return cases, failed, values


def _heatmap(study: Study, cases: list[Case], failed: np.ndarray, metric: Metric,
             y: np.ndarray, path: Path) -> None:
    from matplotlib import colormaps
    from matplotlib.figure import Figure

    kx, ky = study.parameters
    xs = list(dict.fromkeys(case.values[kx] for case in study.cases))
    ys = list(dict.fromkeys(case.values[ky] for case in study.cases))
    grid = np.full((len(ys), len(xs)), np.nan)
    labels = np.full(grid.shape, "not run", dtype=object)
    for case, value, bad in zip(cases, y, failed, strict=True):
        cell = ys.index(case.values[ky]), xs.index(case.values[kx])
        grid[cell] = value
        labels[cell] = "failed" if bad else ("n/a" if math.isnan(value) else f"{value:.3g}")
    fig = Figure(figsize=FIGSIZE, dpi=DPI, layout="constrained")
    ax = fig.add_subplot()
    cmap = colormaps["viridis"].with_extremes(bad="lightgrey")
    image = ax.imshow(np.ma.masked_invalid(grid), origin="lower", aspect="auto", cmap=cmap)
    finite = grid[np.isfinite(grid)]
    middle = (finite.min() + finite.max()) / 2 if finite.size else 0.0
    for (i, j), value in np.ndenumerate(grid):
        ax.text(j, i, labels[i, j], ha="center", va="center", fontsize=8,
                color="white" if math.isnan(value) or value < middle else "black")
    ax.set_xticks(range(len(xs)), [_cell(v) for v in xs])
    ax.set_yticks(range(len(ys)), [_cell(v) for v in ys])
    ax.set_xlabel(kx)
    ax.set_ylabel(ky)
    ax.set_title(f"{study.name}: {metric.name}", fontsize=10)
    fig.colorbar(image, ax=ax, label=metric.name)
    write_file(path, fig.savefig, "--out")


def _against(study: Study, cases: list[Case], failed: np.ndarray, metric: Metric,
             y: np.ndarray, key: str, path: Path) -> None:
    from matplotlib.figure import Figure

    fig = Figure(figsize=FIGSIZE, dpi=DPI, layout="constrained")
    ax = fig.add_subplot()
    others = [k for k in study.parameters if k != key]
    groups: dict[tuple, list[int]] = {}
    for i, case in enumerate(cases):
        groups.setdefault(tuple(case.values[k] for k in others), []).append(i)
    lines = study.design == "grid" and len(groups) <= 10
    numeric = _numeric([case.values[key] for case in study.cases])
    for label, members in groups.items():
        if numeric:
            members.sort(key=lambda i: cases[i].values[key])
        x = [cases[i].values[key] if numeric else _cell(cases[i].values[key]) for i in members]
        text = ", ".join(f"{k} = {_cell(v)}" for k, v in zip(others, label, strict=True))
        ax.plot(x, y[members], "o-" if lines else "o", label=text if lines and others else None,
                color=None if lines else "tab:blue", markersize=4)
    missing = [f"{n} {what}" for n, what in ((int(failed.sum()), "failed"),
               (int((np.isnan(y) & ~failed).sum()), "without a value")) if n]
    ax.set_xlabel(key)
    ax.set_ylabel(metric.name)
    ax.set_title(f"{study.name}: {metric.name}" + (f"\n(not shown: {', '.join(missing)})"
                                                     if missing else ""), fontsize=10)
    ax.grid(alpha=0.3)
    if lines and others:
        ax.legend(fontsize=7)
    write_file(path, fig.savefig, "--out")


def plot_sweep(study: Study, out: Path) -> list[Path]:
    """Draw each metric against each varied key, and a heat map for a two-key grid.

    Args:
        study: the study.
        out: the sweep's output directory (its table is read; the PNGs go there).

    Returns:
        The PNG files written.
    """
    out = Path(out)
    cases, failed, values = _metric_values(study, out / TABLE)
    written = []
    for metric in study.metrics:
        y = values[metric.name]
        for key in study.parameters:
            path = out / _plot_name(metric, key)
            _against(study, cases, failed, metric, y, key, path)
            written.append(path)
        if _has_heatmap(study):
            path = out / _plot_name(metric)
            _heatmap(study, cases, failed, metric, y, path)
            written.append(path)
    return written


def _plot_name(metric: Metric, key: str | None = None) -> str:
    """The PNG of a metric against a key, or its heatmap (``key`` None)."""
    return f"{metric.name}_heatmap.png" if key is None else \
        f"{metric.name}_vs_{key.replace('.', '-')}.png"


def _has_heatmap(study: Study) -> bool:
    return study.design == "grid" and len(study.parameters) == 2


def plot_names(study: Study) -> list[str]:
    """The files :func:`plot_sweep` writes for ``study``."""
    keys = [*study.parameters, *([None] if _has_heatmap(study) else [])]
    return [_plot_name(metric, key) for metric in study.metrics for key in keys]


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
            return run_sweep(study, Path(out), executor, resume, save_results, bar,
                             retry_failed, bar and bar.start, plot)
    finally:
        if bar is not None:
            bar.close()
