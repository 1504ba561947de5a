"""Read the numeric columns of a pulse or corridor CSV file, each row checked as it is read.

:func:`read_csv` applies, cell by cell, the rules :func:`~rearimpact.pulses.limits.check_series`
and :func:`~rearimpact.pulses.limits.check_peak` apply to whole columns, so that a bad line is
reported without reading on.
"""

from __future__ import annotations

import csv
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from rearimpact.exceptions import ScenarioError
from rearimpact.pulses.limits import check_cell
from rearimpact.toml_reader import BOM, is_file, printable, show


def read_csv(
    path: str | Path,
    required: tuple[str, ...],
    one_of: tuple[str, ...] = (),
    peaks: dict[str, tuple[float, str]] | None = None,
) -> tuple[dict[str, np.ndarray], list[str]]:
    """Read numeric columns of a CSV file with a header row; lines starting '#' are comments.

    The file is UTF-8 (a byte-order mark is accepted); each line is one row (a quoted
    field does not span lines); a field holds at most :func:`csv.field_size_limit`
    characters (131 072). The file is read a line at a time and each row is checked as it
    is read (a number in each column, finite, ``time_s`` rising by :data:`~.limits.MIN_TIME_STEP`,
    the magnitude limits of ``peaks``), so a bad line is reported without reading on.

    Args:
        path: the file.
        required: the columns it must have.
        one_of: columns of which it must have exactly one (none: no such rule).
        peaks: for some columns, the largest magnitude allowed and its unit.

    Returns:
        The columns in ``required`` and the single present column of ``one_of`` (if
        given), and a "line N" label per data row. Other columns are ignored.
    """
    path = Path(path)
    if not is_file(path):
        raise ScenarioError(f"pulse file {printable(path)}: does not exist or is not a file")
    try:
        with path.open("rb") as handle:
            return _read_rows(path, handle, required, one_of, peaks or {})
    except OSError as exc:
        raise ScenarioError(f"pulse file {path}: cannot read ({exc.strerror or exc})") from None


def _read_rows(
    path: Path,
    handle,
    required: tuple[str, ...],
    one_of: tuple[str, ...],
    peaks: dict[str, tuple[float, str]],
) -> tuple[dict[str, np.ndarray], list[str]]:
    """The body of :func:`read_csv`, on an open binary file."""
    names: list[str] = []
    index: dict[str, int] = {}
    values: dict[str, list[float]] = {}
    labels: list[str] = []
    for n, line in _lines(path, handle):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        try:
            row = next(csv.reader([line]))
        except csv.Error as exc:
            raise ScenarioError(f"pulse file {path}: line {n}: not a CSV row ({exc})") from None
        if not names:
            names, index = _header(path, row, required, one_of)
            values = {name: [] for name in names}
            continue
        for name in names:
            col = index[name]
            cell = row[col].strip() if col < len(row) else ""
            try:
                number = float(cell)
            except ValueError:
                raise ScenarioError(
                    f"pulse file {path}: line {n}: {name} = {show(cell)}; allowed: a number"
                ) from None
            check_cell(f"pulse file {path}: line {n}", name, number, values[name], peaks)
            values[name].append(number)
        labels.append(f"line {n}")
    if not names:
        raise ScenarioError(
            f"pulse file {path}: has no header row; allowed: a header row naming the columns "
            f"{required + one_of}"
        )
    return {name: np.array(v, dtype=float) for name, v in values.items()}, labels


def _lines(path: Path, handle) -> Iterator[tuple[int, str]]:
    """Yield the numbered text lines of a binary file.

    LF, CR LF or a lone CR ends a line; a leading byte-order mark is dropped.

    Raises:
        ScenarioError: a line is not UTF-8, naming it and the byte.
    """
    n = 0
    for raw in handle:
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError as exc:
            line = n + 1 + raw.count(b"\r", 0, exc.start)
            raise ScenarioError(
                f"{path}: line {line}: byte 0x{raw[exc.start]:02x} is not "
                "UTF-8 text; allowed: a UTF-8 file"
            ) from None
        if n == 0:
            text = text.removeprefix(BOM)
        for part in text.replace("\r\n", "\n").split("\r"):
            if part:
                n += 1
                yield n, part


def _header(
    path: Path, row: list[str], required: tuple[str, ...], one_of: tuple[str, ...]
) -> tuple[list[str], dict[str, int]]:
    """Return the columns read and their positions in the header ``row``, or raise."""
    header = [name.strip() for name in row]
    allowed = ", ".join(required) + (f" and one of {', '.join(one_of)}" if one_of else "")
    missing = [name for name in required if name not in header]
    present = [name for name in one_of if name in header]
    if missing or (one_of and len(present) != 1):
        raise ScenarioError(
            f"pulse file {path}: header has columns {show(header)}; it needs {allowed}"
        )
    names = list(required) + present
    return names, {name: header.index(name) for name in names}
