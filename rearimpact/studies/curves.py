"""Each case's time histories, stored beside a study's results table.

A study with a ``[curves]`` table (:class:`~rearimpact.config.study.Curves`) keeps, for every
finished case, ``curves/<case id>.npz`` in its output directory: ``time`` [s] and each
curve channel (channel unit), resampled every ``interval`` from t = 0 to the end of the
run. The sweep writes it (atomically, through a temporary file) before the case's row, so
a row marked ``ok`` has its curve; a failed case has none. Memory stays that of one case:
nothing is gathered until :func:`read_curves` stacks the cases it is asked for.

Resampling takes the recorded channel at the stored times (linear interpolation between
the two neighbouring output samples, exact where the interval is a multiple of the output
interval, as the shipped 1 ms of 0.1 ms is). No filter is applied, so a percentile across
cases at a stored time is the percentile of the full-rate curves at that time: the band is
not biased, only drawn at fewer times. A maximum over the stored samples can miss a peak
between them (by up to about ``|dx/dt| interval / 2``), so each curve channel also has a
``max`` metric from the full-rate channel in the results table.
"""

from __future__ import annotations

import os
import zipfile
from pathlib import Path

import numpy as np

from rearimpact.config.study import Curves
from rearimpact.exceptions import ResultError
from rearimpact.outputs import claim, write_file

CURVES = "curves"
"""Directory of the stored curves inside a study's output directory."""


def resample(
    time: np.ndarray, channels: dict[str, np.ndarray], curves: Curves
) -> dict[str, np.ndarray]:
    """Return ``time`` [s] every ``curves.interval`` from 0 and each curve channel there.

    Args:
        time: (n,) output times of the run [s], from 0.
        channels: each channel of ``curves.channels``, (n,) in its unit.
        curves: the channels and the interval.
    """
    count = int(np.floor(time[-1] / curves.interval * (1 + 1e-9))) + 1
    grid = np.arange(count) * curves.interval
    return {
        "time": grid,
        **{name: np.interp(grid, time, channels[name]) for name in curves.channels},
    }


def curve_path(out: Path, case_id: str) -> Path:
    """The file holding one case's curves in the study output directory ``out``."""
    return Path(out) / CURVES / f"{case_id}.npz"


def write_curves(out: Path, case_id: str, samples: dict[str, np.ndarray]) -> None:
    """Write one case's curves (from :func:`resample`) atomically and durably."""
    path = curve_path(out, case_id)
    if not path.parent.is_dir():
        claim(Path(out), [CURVES])
        path.parent.mkdir(exist_ok=True)

    def write(staged: Path) -> None:
        with staged.open("wb") as handle:
            np.savez(handle, **samples)
            handle.flush()
            os.fsync(handle.fileno())

    write_file(path, write, "--out", clean_staging=False)


def read_curves(out: Path, case_ids: list[str], channel: str) -> tuple[np.ndarray, np.ndarray]:
    """Return the stored time [s] and ``channel``'s curves, shape (cases, times).

    Raises:
        ResultError: a case has no curve file, one that is not a zip of arrays, not that
            channel, times that are not finite and increasing, a curve that is not one
            real number per time, or other times than the first case's.
    """
    time, rows = None, []
    for case_id in case_ids:
        path = curve_path(out, case_id)
        t, x = _stored_curve(path, case_id, channel)
        if time is None:
            time = t
        elif t.shape != time.shape or not np.array_equal(t, time):
            raise ResultError(
                f"{path}: times differ from those of {case_ids[0]}; allowed: "
                "the curves of one study run"
            )
        rows.append(x)
    return (np.zeros(0) if time is None else time), np.array(rows, dtype=float)


def _stored_curve(path: Path, case_id: str, channel: str) -> tuple[np.ndarray, np.ndarray]:
    """Read and check one case's ``time`` and ``channel`` from its curve file."""
    allowed = (
        "allowed: a curve file written by rearimpact sweep or sensitivity (run it "
        "again with --resume)"
    )
    try:
        with np.load(path, allow_pickle=False) as data:
            t, x = data["time"], data[channel]
    except (
        OSError,
        KeyError,
        ValueError,
        EOFError,
        zipfile.BadZipFile,
        TypeError,
        AttributeError,
    ) as exc:
        reason = " ".join(str(exc).split()) or type(exc).__name__
        raise ResultError(
            f"{path}: no stored curve {channel!r} of {case_id} ({reason}); {allowed}"
        ) from None
    for name, array in (("time", t), (channel, x)):
        if array.ndim != 1 or array.dtype.kind not in "iuf" or array.shape != t.shape:
            raise ResultError(
                f"{path}: {name} holds {array.dtype} of shape {array.shape}; "
                f"allowed: one real number per stored time; {allowed}"
            )
    if t.size < 1 or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
        raise ResultError(f"{path}: time is not finite and increasing; {allowed}")
    return t, x
