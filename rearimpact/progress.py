"""Progress bars of the long commands (``run``, ``reproduce``, ``calibrate``, ``sweep``).

A bar is drawn with tqdm on its stream (stderr by default) only when that stream is a
terminal; otherwise nothing is drawn, and :meth:`Bar.write` prints plain log lines, so a
redirected stderr holds the log alone. tqdm is imported when the first bar is drawn.
"""

from __future__ import annotations

import functools
import sys
from typing import TextIO

__all__ = ["Bar", "PhaseProgress", "is_terminal"]

PERCENT_FORMAT = "{desc}: {percentage:3.0f}%|{bar}| [{elapsed}<{remaining}]"
"""tqdm format of a bar over a fraction: percent and times, no ``0.42/1.00`` count."""


def is_terminal(stream: TextIO) -> bool:
    """True when ``stream`` is an open terminal."""
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):  # no isatty, or a closed file
        return False


@functools.cache
def _tqdm_class():
    from tqdm import tqdm

    class _Tqdm(tqdm):
        monitor_interval = 0  # no monitor thread: the commands fork worker processes

    return _Tqdm


class Bar:
    """One progress bar over ``total`` units: a tqdm bar on a terminal, nothing otherwise.

    Args:
        total: units of the whole task (runs, cases, evaluations), or 1.0 for a fraction.
        desc: label in front of the bar.
        unit: name of one unit, e.g. ``"run"``.
        stream: where to draw and log (default: ``sys.stderr`` when the bar is made).
        percent: show percent and times only (a bar over a fraction), not ``k/N``.
    """

    def __init__(
        self,
        total: float,
        desc: str = "",
        unit: str = "it",
        stream: TextIO | None = None,
        percent: bool = False,
    ) -> None:
        self.stream = sys.stderr if stream is None else stream
        self.enabled = is_terminal(self.stream)
        self._tqdm = None
        if self.enabled:
            self._tqdm = _tqdm_class()(
                total=total,
                desc=desc,
                unit=unit,
                file=self.stream,
                dynamic_ncols=True,
                mininterval=0.1,
                bar_format=PERCENT_FORMAT if percent else None,
            )

    def update(self, n: float = 1, postfix: str | None = None) -> None:
        """Add ``n`` units done; ``postfix`` replaces the text after the bar."""
        if self._tqdm is None:
            return
        if postfix is not None:
            self._tqdm.set_postfix_str(postfix, refresh=False)
        self._tqdm.update(n)

    def set(self, done: float) -> None:
        """Set the units done (e.g. a fraction of 1.0); the bar never moves back."""
        if self._tqdm is not None and done > self._tqdm.n:
            self._tqdm.update(done - self._tqdm.n)

    def write(self, line: str) -> None:
        """Print a log line: above the bar on a terminal, as a plain line otherwise."""
        if self._tqdm is not None:
            self._tqdm.write(line, file=self.stream)
        else:
            print(line, file=self.stream, flush=True)

    def close(self) -> None:
        """Draw the bar's last state and end its line (nothing to do when disabled)."""
        if self._tqdm is not None:
            self._tqdm.close()
            self._tqdm = None

    def __enter__(self) -> Bar:
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()


class PhaseProgress:
    """The ``progress(phase, fraction)`` callback of ``simulate``: one bar per phase.

    ``simulate(sim, progress=...)`` calls it with ``phase`` one of ``"settling"``,
    ``"event"`` and ``"recording"`` and ``fraction`` in [0, 1] of that phase. Each phase
    gets its own 0-100 % bar labelled ``"<label> <phase>"``; a phase that ends is drawn
    at 100 %. Nothing is drawn when the stream is not a terminal.

    Args:
        label: e.g. the scenario name.
        stream: where to draw (default: ``sys.stderr`` when made).
    """

    def __init__(self, label: str, stream: TextIO | None = None) -> None:
        self.label = label
        self.stream = sys.stderr if stream is None else stream
        self.enabled = is_terminal(self.stream)
        self.phase: str | None = None
        self._bar: Bar | None = None

    def __call__(self, phase: str, fraction: float) -> None:
        """Show ``fraction`` of ``phase`` done."""
        if not self.enabled:
            return
        if phase != self.phase:
            self.finish()
            self.phase = str(phase)
            self._bar = Bar(1.0, f"{self.label} {phase}", stream=self.stream, percent=True)
        self._bar.set(min(max(float(fraction), 0.0), 1.0))

    def finish(self) -> None:
        """Draw the current phase at 100 % and end its bar (after a run that finished)."""
        if self._bar is not None:
            self._bar.set(1.0)
            self._bar.close()
            self._bar = None

    def close(self) -> None:
        """End the current phase's bar where it stands (after the run, or an error)."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None
