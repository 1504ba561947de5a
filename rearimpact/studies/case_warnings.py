"""The warnings a case raises in its worker, kept for its outcome instead of printed there.

A worker process (a local pool's, a Dask worker's) printed each Python warning of a case
itself, with its source path and line (``/.../numpy/x.py:12: RuntimeWarning: ...``),
once per worker, interleaved with the sweep's lines; forked from the CLI it dropped them.
:func:`kept_warnings` collects the warnings raised in the calling thread while a case
runs, as one-line texts; the sweep process issues them again
(:func:`~rearimpact.studies.sweep.run_sweep`), so that the CLI prints each once, without a
path, or drops them when the command ends in an error (:func:`rearimpact.cli.main`).

Thread-safe: Dask runs several cases at once in one worker's threads, so this installs
one process-wide ``warnings.showwarning`` that files each warning under the thread that
raised it (``warnings.catch_warnings`` is not thread-safe); a warning raised outside a
case goes to the hook that was there before.
"""

from __future__ import annotations

import threading
import warnings
from collections.abc import Iterator
from contextlib import contextmanager

_local = threading.local()
_lock = threading.Lock()
_previous = warnings.showwarning


def _show(message, category, filename, lineno, file=None, line=None) -> None:
    kept = getattr(_local, "kept", None)
    if kept is None:
        _previous(message, category, filename, lineno, file, line)
    else:
        kept.append(" ".join(str(message).split()))


def _install() -> None:
    global _previous
    with _lock:
        if warnings.showwarning is not _show:
            _previous = warnings.showwarning
            warnings.showwarning = _show


@contextmanager
def kept_warnings() -> Iterator[list[str]]:
    """Collect the warnings the calling thread raises in the block, as one-line texts."""
    _install()
    _local.kept = kept = []
    try:
        yield kept
    finally:
        _local.kept = None
