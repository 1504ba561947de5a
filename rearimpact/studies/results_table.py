"""A sweep's results table, ``results.csv``: its columns, rows, reading and writing.

One row per case: ``case``, a ``base`` column for a study with several bases, each varied
key, each metric's value and time (``<name>_time_s`` [s]), ``status`` (``ok`` or
``failed``), ``wall_s`` (the case's run time [s]) and ``error`` (the failure message).
:func:`recorded_rows` checks that a table belongs to a study before a sweep continues it.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

from rearimpact.config.study import Case, Study, Value
from rearimpact.exceptions import ScenarioError
from rearimpact.outputs import write_file
from rearimpact.studies.case_run import CaseOutcome

TABLE = "results.csv"


def header(study: Study) -> list[str]:
    """The columns of the results table."""
    metric_columns = [c for m in study.metrics for c in m.columns]
    return [
        "case",
        *_base_column(study),
        *study.parameters,
        *metric_columns,
        "status",
        "wall_s",
        "error",
    ]


def _base_column(study: Study, case: Case | None = None) -> list[str]:
    """The ``base`` header (no case) or cell of a study with several bases, else nothing."""
    if len(study.bases) < 2:
        return []
    return ["base"] if case is None else [study.base_of(case).stem]


def cell_text(value: Value | float) -> str:
    """A value as a table cell: ``true``/``false``, ``repr`` of a float (NaN empty)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "" if math.isnan(value) else repr(value)
    return str(value)


def _case_cells(study: Study, case: Case) -> list[str]:
    """The cells that say which case a row is, after its id: its base, then its values."""
    return [*_base_column(study, case), *(cell_text(case.values[k]) for k in study.parameters)]


def table_row(study: Study, outcome: CaseOutcome) -> list[str]:
    """The table row of a case's outcome (the columns of :func:`header`)."""
    case = study.cases[outcome.index]
    metric_columns = [c for m in study.metrics for c in m.columns]
    return [
        case.id,
        *_case_cells(study, case),
        *(cell_text(outcome.values.get(c, math.nan)) for c in metric_columns),
        "ok" if outcome.ok else "failed",
        f"{outcome.wall:.3f}",
        outcome.error,
    ]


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
        raise ScenarioError(
            f"{path}: not a results table ({exc}); allowed: the UTF-8 CSV "
            "table written by rearimpact sweep"
        ) from None
    return (rows[0], rows[1:]) if rows else ([], [])


def write_table(path: Path, columns: list[str], rows: list[list[str]]) -> None:
    """Write the table ``columns`` then ``rows`` to ``path`` whole (``--out``)."""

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
        raise ScenarioError(
            f"{path}: columns {columns} differ from this study's {expected}; "
            "allowed: a table written by the same study (or another --out)"
        )
    ids = {case.id: case for case in study.cases}
    recorded: dict[int, list[str]] = {}
    for row in rows:
        case = ids.get(row[0]) if len(row) == len(expected) else None
        cells = _case_cells(study, case) if case else None
        if case is None or row[1 : 1 + len(cells)] != cells or case.index in recorded:
            raise ScenarioError(
                f"{path}: row {row} is not a case of {study.path} (or is "
                "repeated); allowed: a table written by the same study"
            )
        recorded[case.index] = row
    return recorded


def holds_finished_case(study: Study, path: Path) -> bool:
    """True when ``path`` is a table of ``study`` holding a finished case."""
    if not path.exists():
        return False
    columns, rows = read_table(path)
    return columns == header(study) and any(
        len(row) == len(columns) and row[columns.index("status")] == "ok" for row in rows
    )
