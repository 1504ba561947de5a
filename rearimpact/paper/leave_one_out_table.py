"""The leave-one-out table of the calibration: written, read back, shown in summary.md.

``rearimpact calibrate --leave-one-out --out DIR`` writes ``DIR/leave_one_out.csv``
(:func:`write_table`); the copy shipped as ``rearimpact/data/leave_one_out.csv`` is what
``rearimpact reproduce`` shows in ``summary.md`` (:func:`summary_lines`). The file starts
with ``# key: value`` lines saying when and on what model it was made (``date`` and
``model`` are required), then one CSV row per paper case with the columns
:data:`COLUMNS` [deg] followed by one column per fitted parameter: the values of the fit
that left that row's case out (units as in :data:`rearimpact.paper.calibration.PARAMETERS`).
"""

from __future__ import annotations

import csv
import io
import math
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

from rearimpact.exceptions import CalibrationError
from rearimpact.paper.huang1998 import PAPER_MAXIMA

COLUMNS = ("case", "paper_deg", "fitted_on_all_deg", "left_out_prediction_deg", "error_deg")
"""The leading columns: case, paper maximum, model maximum when all six cases are fitted,
model maximum predicted by the fit on the other five, and that prediction minus the
paper [deg]."""
REQUIRED = ("date", "model")
"""The ``# key: value`` lines a table must have."""
SHIPPED_TABLE = Path(__file__).resolve().parents[1] / "data" / "leave_one_out.csv"
ERROR_TOLERANCE = 2e-3
"""How far ``error_deg`` may differ from prediction minus paper [deg]: the file rounds
each to 3 decimals."""


@dataclass(frozen=True)
class Row:
    """One case of the table.

    Attributes:
        case: the paper case.
        paper: the paper's maximum [deg].
        fitted_on_all: the model's maximum with all six cases fitted [deg].
        prediction: the model's maximum from the fit that left this case out [deg].
        values: the parameter values of that fit, by name.
    """

    case: str
    paper: float
    fitted_on_all: float
    prediction: float
    values: dict[str, float]

    @property
    def error(self) -> float:
        """The left-out prediction minus the paper [deg]."""
        return self.prediction - self.paper


@dataclass(frozen=True)
class Table:
    """A leave-one-out table: its rows in paper order and its ``# key: value`` lines."""

    rows: tuple[Row, ...]
    about: dict[str, str]


def table_text(table: Table) -> str:
    """Return the CSV text of ``table``."""
    names = list(table.rows[0].values)
    out = io.StringIO()
    out.writelines(f"# {key}: {' '.join(value.split())}\n" for key, value in table.about.items())
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow([*COLUMNS, *names])
    for r in table.rows:
        writer.writerow(
            [
                r.case,
                f"{r.paper:g}",
                f"{r.fitted_on_all:.3f}",
                f"{r.prediction:.3f}",
                f"{r.error:.3f}",
                *(f"{r.values[n]:.6g}" for n in names),
            ]
        )
    return out.getvalue()


def write_table(table: Table, path: Path) -> None:
    """Write ``table`` to ``path`` atomically (a temporary sibling renamed onto it)."""
    path = Path(path)
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(handle, "w", encoding="utf-8") as stream:
            stream.write(table_text(table))
        os.replace(temporary, path)
    finally:
        Path(temporary).unlink(missing_ok=True)


def _number(path: Path, line: int, column: str, text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not math.isfinite(value):
        raise CalibrationError(
            f"{path}: line {line}: {column} = {text!r}; allowed: a finite number"
        )
    return value


def read_table(path: Path = SHIPPED_TABLE) -> Table:
    """Read a table written by :func:`write_table`, checking every line.

    Raises:
        CalibrationError: one line naming the file, the line and what is wrong: a missing
            ``# date`` or ``# model``, other columns than :data:`COLUMNS` then parameter
            names, a case missing, unknown or repeated, a paper value that is not the
            paper's, a non-number, or an error that is not prediction minus paper.
    """
    path = Path(path)
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise CalibrationError(f"{path}: cannot read the leave-one-out table ({exc})") from None
    about = {}
    while lines and lines[0].startswith("#"):
        key, _, value = lines.pop(0)[1:].partition(":")
        about[key.strip()] = value.strip()
    first = len(about) + 1
    missing = [k for k in REQUIRED if not about.get(k)]
    if missing:
        raise CalibrationError(
            f"{path}: no '# {missing[0]}: ...' line; allowed: a table "
            f"starting with '# key: value' lines giving {', '.join(REQUIRED)}"
        )
    records = list(csv.reader(lines))
    header = records[0] if records else []
    names = header[len(COLUMNS) :]
    if (
        tuple(header[: len(COLUMNS)]) != COLUMNS
        or not all(n.isidentifier() for n in names)
        or len(set(names)) != len(names)
    ):
        raise CalibrationError(
            f"{path}: line {first}: columns {','.join(header)!r}; allowed: "
            f"{','.join(COLUMNS)} then distinct parameter names"
        )
    rows = {}
    for k, record in enumerate(records[1:], first + 1):
        if len(record) != len(header):
            raise CalibrationError(
                f"{path}: line {k}: {len(record)} fields; allowed: {len(header)}, one per column"
            )
        case = record[0]
        if case not in PAPER_MAXIMA or case in rows:
            raise CalibrationError(
                f"{path}: line {k}: case {case!r} "
                f"{'repeated' if case in rows else 'unknown'}; allowed: "
                f"each of {', '.join(PAPER_MAXIMA)} once"
            )
        paper, on_all, prediction, error, *values = (
            _number(path, k, column, text)
            for column, text in zip(header[1:], record[1:], strict=True)
        )
        if paper != PAPER_MAXIMA[case]:
            raise CalibrationError(
                f"{path}: line {k}: paper_deg = {paper:g} for {case}; "
                f"allowed: the paper's {PAPER_MAXIMA[case]:g}"
            )
        if abs(error - (prediction - paper)) > ERROR_TOLERANCE:
            raise CalibrationError(
                f"{path}: line {k}: error_deg = {error:g}; allowed: left_"
                f"out_prediction_deg - paper_deg = {prediction - paper:.3f}"
            )
        rows[case] = Row(case, paper, on_all, prediction, dict(zip(names, values, strict=True)))
    if set(rows) != set(PAPER_MAXIMA):
        absent = [c for c in PAPER_MAXIMA if c not in rows]
        raise CalibrationError(
            f"{path}: no row for {', '.join(absent)}; allowed: one row for "
            f"each of {', '.join(PAPER_MAXIMA)}"
        )
    return Table(tuple(rows[c] for c in PAPER_MAXIMA), about)


def summary_lines(table: Table, path: Path) -> list[str]:
    """Return the summary.md section showing ``table`` (read from ``path``)."""
    names = list(table.rows[0].values)
    worst = max(abs(r.error) for r in table.rows)
    lines = [
        f"From `{path.name}` (made {table.about['date']} on {table.about['model']}; the "
        "runs above may use a newer model). Each published maximum was left out of the "
        "calibration in turn, the other five fitted, and the left-out case run with those "
        "values: its error is how well the model *predicts* a case it was not fitted to "
        f'(worst {worst:.1f}°). "Fitted on all" is the model with all six fitted, '
        "which no case tests. The last columns are the values of the fit that left the "
        "row's case out.",
        "",
        "| case | paper [deg] | fitted on all [deg] | left-out prediction [deg] | error [deg] | "
        + " | ".join(names)
        + " |",
        "|---|---:|---:|---:|---:|" + "---:|" * len(names),
    ]
    lines += [
        f"| {r.case} | {r.paper:.1f} | {r.fitted_on_all:.1f} | {r.prediction:.1f} | "
        f"{r.error:+.1f} | " + " | ".join(f"{r.values[n]:.4g}" for n in names) + " |"
        for r in table.rows
    ]
    return lines
