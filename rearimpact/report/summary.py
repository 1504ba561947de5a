"""The short summary ``rearimpact run`` prints after a run.

Pulse, the run's figures (:mod:`rearimpact.report.figures`: peaks of the standard
channels and forces, the injury and seat criteria), energy balance, integrator effort,
whether the run started settled (:mod:`rearimpact.engine.rest_check`) and whether a
yielding seatback stayed in a plausible range.
"""

from __future__ import annotations

import numpy as np

from rearimpact.engine.rest_check import Rest
from rearimpact.forces.recliner import PLAUSIBLE_ROTATION_DEG
from rearimpact.forces.recliner import RECLINER_NAME as RECLINER
from rearimpact.report.figures import RunFigures, run_figures
from rearimpact.results.result import Result


def summary_lines(result: Result, figures: RunFigures | None = None) -> list[str]:
    """Return the short run summary: pulse, the run's figures, energy, integrator.

    Args:
        result: the run.
        figures: its figures (:func:`rearimpact.report.figures.run_figures`), if already
            computed.
    """
    meta = result.metadata
    figures = run_figures(result) if figures is None else figures
    lines = [f"pulse: {meta['pulse']}"]
    lines += [peak.line() for peak in figures.peaks]
    lines += figures.criteria.summary_lines()
    residual = np.max(np.abs(result.energy["residual"]))
    scale = max(np.max(np.abs(result.energy["pulse_work"])), 1.0)
    lines.append(
        f"energy residual: max {residual:.3g} J ({100 * residual / scale:.3g} % of "
        f"the pulse work); dissipated {result.energy['dissipated'][-1]:.1f} J"
    )
    lines.append(
        f"integrator: {meta['integrator']}, {meta['steps']} steps, "
        f"{meta['rhs_evaluations']} right-hand-side evaluations"
    )
    if "settling" in meta:
        lines.append(Rest.from_json(meta["settling"]).summary_line())
    return lines + seatback_lines(result)


def seatback_lines(result: Result) -> list[str]:
    """Warnings for a yielding seatback that left the range of production seats.

    A rotation beyond :data:`~rearimpact.forces.recliner.PLAUSIBLE_ROTATION_DEG`, and any
    load on the seatback's end stop, each give one line; a rigid seat or a seatback within
    range gives none.
    """
    rotation = result.channels.get(f"{RECLINER}_rotation_deg")
    if rotation is None:
        return []
    lines = []
    k = int(np.argmax(rotation))
    if rotation[k] > PLAUSIBLE_ROTATION_DEG:
        lines.append(
            f"warning: the seatback turned {rotation[k]:.1f} deg rearward (at "
            f"{result.time[k] * 1e3:.0f} ms), beyond the {PLAUSIBLE_ROTATION_DEG:g} "
            "deg at which Euro NCAP caps a seat: not a plausible production seat"
        )
    stop = result.channels.get(f"{RECLINER}_stop_moment_Nm")
    if stop is not None and np.max(stop) > 0:
        j = int(np.argmax(stop))
        lines.append(
            f"warning: the seatback reached its end stop (peak {stop[j]:.0f} N·m at "
            f"{result.time[j] * 1e3:.0f} ms): the recliner did not hold it"
        )
    return lines
