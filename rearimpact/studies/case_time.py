"""How long a study's cases take: the rate of earlier runs, long designs and hung cases.

A case's cost is taken as proportional to the time it simulates, settling included
(``simulation.settle_time + simulation.duration`` [s]); the *rate* is the wall time of one
case on one worker per simulated second [s/s]. It comes, in this order, from:

1. the finished (``ok``) rows of the table a ``--resume`` continues (same study, same
   machine or cluster as a rule);
2. the rate stored by the last sweep of the same study file on this machine, in
   :func:`rate_file` (the median over its finished cases; written when a sweep ends,
   best effort: a cache that cannot be written is skipped; none with
   ``REARIMPACT_CACHE_DIR=off``).

With a rate, a design longer than :data:`LONG_DESIGN` is warned about before its first
case starts; without one, when its first case is in (that case's wall time is the rate).

A case is taken as hung (its worker alive but not answering) when no case has finished
for :func:`hung_after` seconds: :data:`HUNG_FACTOR` times the slowest case so far (or
the rate's estimate of the slowest pending case), at least :data:`HUNG_MINIMUM`, and
:data:`UNMEASURED_LIMIT` while nothing has been measured.
"""

from __future__ import annotations

import json
import math
import statistics
from collections.abc import Iterable
from pathlib import Path

from rearimpact.config.scenario import Scenario
from rearimpact.engine.settled_states import cache_directory
from rearimpact.exceptions import OutputError

LONG_DESIGN = 3 * 3600.0
"""A sweep expected to take longer than this [s] is warned about."""
HUNG_FACTOR = 10.0
"""A case is hung when nothing finished for this many times the slowest case's wall time."""
HUNG_MINIMUM = 120.0
"""The shortest wait before a case is taken as hung [s] (start-up of a worker, imports)."""
UNMEASURED_LIMIT = 2 * 3600.0
"""The wait before a case is taken as hung when no case time is known at all [s]."""
RATE_FILE = "case_rates.json"


def simulated_seconds(data: dict) -> float:
    """The time a case's scenario tables simulate, settling included [s]."""
    run = data.get("simulation", {})
    return float(run.get("settle_time", Scenario.settle_time)) + float(
        run.get("duration", Scenario.duration)
    )


def rate_of(walls: Iterable[tuple[float, float]]) -> float | None:
    """The median wall time per simulated second of ``(wall [s], simulated [s])`` pairs."""
    rates = [
        wall / simulated
        for wall, simulated in walls
        if simulated > 0 and wall > 0 and math.isfinite(wall / simulated)
    ]
    return statistics.median(rates) if rates else None


def rate_file() -> Path | None:
    """Where sweeps store their rates; None when the cache is off.

    The file is in rearimpact's cache directory
    (:func:`~rearimpact.engine.settled_states.cache_directory`).
    """
    folder = cache_directory()
    return None if folder is None else folder / RATE_FILE


def _stored() -> dict[str, float]:
    path = rate_file()
    if path is None:
        return {}
    try:
        found = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    if not isinstance(found, dict):
        return {}
    return {k: v for k, v in found.items() if isinstance(v, float) and math.isfinite(v) and v > 0}


def stored_rate(study: Path) -> float | None:
    """The rate the last sweep of ``study`` stored on this machine, if any [s/s]."""
    return _stored().get(str(Path(study).resolve()))


def store_rate(study: Path, rate: float | None) -> None:
    """Store ``rate`` for ``study`` in :func:`rate_file`; a cache that fails is skipped."""
    path = rate_file()
    if rate is None or path is None:
        return
    from rearimpact.outputs import write_text

    rates = {**_stored(), str(Path(study).resolve()): float(rate)}
    try:
        write_text(path, json.dumps(rates, indent=1) + "\n", "rate cache")
    except OutputError:
        pass


def long_design_line(
    case_wall: float, cases: int, parallel: int, source: str = "the first case"
) -> str | None:
    """The warning for ``cases`` cases of ``case_wall`` [s] each on ``parallel`` workers.

    Args:
        case_wall: one case's wall time [s].
        cases: cases to run.
        parallel: cases run at once.
        source: where ``case_wall`` comes from, as the message names it.

    Returns:
        One line when the estimate exceeds :data:`LONG_DESIGN`, else None.
    """
    estimate = case_wall * math.ceil(cases / parallel)
    if not estimate > LONG_DESIGN:
        return None
    return (
        f"rearimpact: warning: at the rate of {source} ({case_wall:.1f} s a case, "
        f"{parallel} at a time) the {cases} cases take about {estimate / 3600:.1f} h; "
        "Ctrl-C stops the sweep and --resume continues it"
    )


def hung_after(slowest: float | None) -> float:
    """How long no case may finish before the running ones are taken as hung [s].

    Args:
        slowest: the slowest case's wall time so far, or its estimate [s]; None when
            nothing is known.
    """
    if slowest is None:
        return UNMEASURED_LIMIT
    return max(HUNG_FACTOR * slowest, HUNG_MINIMUM)


def hung_message(waited: float, slowest: float | None) -> str:
    """The error recorded for a case that was taken as hung after ``waited`` [s]."""
    basis = (
        "no case time was known"
        if slowest is None
        else f"{HUNG_FACTOR:g} x the slowest case, {slowest:.1f} s, at least {HUNG_MINIMUM:g} s"
    )
    return (
        f"hung: no case finished for {waited:.0f} s ({basis}); its worker is alive but "
        "not answering; the sweep stopped waiting for it (--retry-failed runs it again)"
    )
