"""Every figure a run reports, computed once.

The run summary, ``criteria.json`` and the step-size convergence check all read this list:

- the peaks of the standard channels (:data:`SUMMARY_CHANNELS`) and of each force
  element's force, ``peak <channel>``: the signed sample of largest magnitude;
- every registered criterion (:func:`rearimpact.analysis.injury.injury_criteria`: the
  neck, head, T1, section-load and seat families of :mod:`rearimpact.analysis.criteria`,
  the seatback rows included), and those not available, with the reason.

The energy residual and the integrator's step counts, which the summary also prints,
describe the numerical solution itself, not the occupant, and are not figures.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rearimpact.analysis.injury import InjuryCriteria, injury_criteria
from rearimpact.results.result import Result

__all__ = ["SUMMARY_CHANNELS", "ChannelPeak", "RunFigures", "run_figures"]

SUMMARY_CHANNELS = (
    "chest_rotation_deg",
    "neck_rotation_deg",
    "head_chest_rotation_deg",
    "head_accel_g",
    "chest_accel_g",
)
"""The channels whose peaks a run reports, before each force element's force."""


@dataclass(frozen=True)
class ChannelPeak:
    """The signed sample of largest magnitude of one channel.

    Attributes:
        channel: the channel's name (its unit in the name).
        value: the sample, in the channel's unit.
        time: when it occurs [s].
    """

    channel: str
    value: float
    time: float

    @property
    def name(self) -> str:
        """The figure's name: ``"peak <channel>"``."""
        return f"peak {self.channel}"

    def line(self) -> str:
        """One formatted summary line."""
        return f"  {self.name:<33} {self.value:10.3f} at {self.time * 1e3:6.1f} ms"


@dataclass(frozen=True)
class RunFigures:
    """The figures of one run.

    Attributes:
        peaks: the channel peaks, standard channels first, then the element forces.
        criteria: the registered criteria, computed and not available.
    """

    peaks: tuple[ChannelPeak, ...]
    criteria: InjuryCriteria

    def numbers(self) -> dict[str, float]:
        """Return every figure by name; a criterion not available is NaN."""
        figures = {peak.name: peak.value for peak in self.peaks}
        figures.update(self.criteria.as_dict())
        figures.update((name, math.nan) for name in self.criteria.unavailable)
        return figures


def run_figures(result: Result) -> RunFigures:
    """Return the figures of ``result`` (module docstring)."""
    forces = tuple(f"{element}_force_N" for element in result.metadata.get("elements", ()))
    peaks = []
    for name in SUMMARY_CHANNELS + forces:
        if name in result.channels:
            x = np.asarray(result.channels[name], dtype=float)
            k = int(np.argmax(np.abs(x)))
            peaks.append(ChannelPeak(name, float(x[k]), float(result.time[k])))
    return RunFigures(tuple(peaks), injury_criteria(result))
