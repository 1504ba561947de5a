"""Step-size convergence of every figure ``rearimpact run`` prints.

A run is converged when refining the integrator does not move what it reports: with the
RK4 step quartered (or, for the adaptive ``dopri5``, its tolerances tightened 100x), every
figure the run reports (:func:`rearimpact.report.figures.run_figures`, the list the
summary prints and ``criteria.json`` holds) must agree within the rule of :func:`compare`.

- :func:`reported_figures`: the figures of one result, by name.
- :func:`refined`: the same scenario with a finer integrator.
- :func:`compare`: figure-by-figure deviations of a coarse and a fine run.
- :func:`check`: run a scenario and its refinement and compare them.

Only the pulse phase is refined: the settling before t = 0 uses the fixed
:data:`rearimpact.engine.simulation.SETTLE_INTEGRATOR` (not a scenario setting), so both runs
start from the same state.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

from rearimpact.analysis.criteria import registered
from rearimpact.config.scenario import Scenario, load_scenario
from rearimpact.exceptions import ScenarioError
from rearimpact.report.figures import run_figures
from rearimpact.results.result import Result

__all__ = [
    "Deviation",
    "check",
    "compare",
    "figure_kind",
    "format_table",
    "quantity",
    "refined",
    "reported_figures",
    "rotation_criteria",
    "worst",
]


ROTATION = "rotation"
VALUE = "value"
PAIR_SUFFIXES = (" max", " min")
"""Criteria named ``<quantity> max`` / ``<quantity> min`` are the two extremes of one
channel (the section loads of :func:`rearimpact.analysis.injury.injury_criteria`)."""

DOPRI5_TIGHTENING = 100.0
"""How much :func:`refined` tightens the adaptive method's rtol and atol."""


def reported_figures(result: Result) -> dict[str, float]:
    """Return every figure the run reports, by name (:mod:`rearimpact.report.figures`).

    - ``"peak <channel>"``: for each summary channel and each contact or belt force channel,
      the signed sample of largest magnitude, as printed;
    - each registered criterion under its own name, including both extremes
      ``<section> <comp> max`` / ``min`` of the section loads, the head rebound velocity,
      the head-to-torso rotation, the T-HRC times and the seatback rows;
    - each criterion reported as not available, under the name it prints, as NaN (so a
      criterion computed in one run and not the other is seen by :func:`compare`).

    Use :func:`figure_kind` for the kind of a figure (rotations are in degrees).
    """
    return run_figures(result).numbers()


def rotation_criteria() -> frozenset[str]:
    """Return the registered criteria reported in degrees.

    Channel figures carry their unit in their name (``peak chest_rotation_deg``).
    """
    return frozenset(c.name for c in registered() if c.unit == "deg")


def figure_kind(name: str) -> str:
    """Return ``"rotation"`` for a figure in degrees, ``"value"`` for any other figure."""
    if name.endswith("_deg") or name in rotation_criteria():
        return ROTATION
    return VALUE


def quantity(name: str) -> str:
    """Return the quantity a figure measures: its name without a ``" max"``/``" min"``."""
    for suffix in PAIR_SUFFIXES:
        if name.endswith(suffix):
            return name.removesuffix(suffix)
    return name


def refined(scenario: Scenario, factor: float = 4, tighten: float = DOPRI5_TIGHTENING) -> Scenario:
    """Return ``scenario`` with a finer integrator, everything else unchanged.

    Args:
        scenario: the shipped run.
        factor: RK4: the step is divided by ``factor``.
        tighten: dopri5: ``rtol`` and ``atol`` are divided by ``tighten`` (the step limits
            are kept).

    Raises:
        ValueError: ``factor`` or ``tighten`` is not a finite number > 0.
    """
    for key, value in (("factor", factor), ("tighten", tighten)):
        if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
            raise ValueError(f"refined: {key} = {value!r}; allowed: a finite number > 0")
    settings = scenario.integrator
    if settings.method == "rk4":
        finer = dataclasses.replace(settings, step=settings.step / factor)
    elif settings.method == "dopri5":
        finer = dataclasses.replace(
            settings, rtol=settings.rtol / tighten, atol=settings.atol / tighten
        )
    else:  # pragma: no cover - IntegratorSettings admits no other method
        raise ScenarioError(f"refined: no refinement for integrator {settings.method!r}")
    return scenario.replace(integrator=finer)


@dataclass(frozen=True)
class Deviation:
    """One figure of a coarse and a fine run.

    Attributes:
        name: the figure (:func:`reported_figures`).
        coarse: its value at the shipped settings (NaN: not available).
        fine: its value with the refined integrator (NaN: not available).
        difference: ``fine - coarse`` (NaN unless both are available).
        allowed: the largest ``|difference|`` the rule of :func:`compare` accepts.
        ok: whether the figure agrees.
        kind: ``"rotation"`` (degrees) or ``"value"``.
    """

    name: str
    coarse: float
    fine: float
    difference: float
    allowed: float
    ok: bool
    kind: str = VALUE

    @property
    def ratio(self) -> float:
        """``|difference| / allowed``: above 1 fails; inf if available in one run only."""
        available = (math.isfinite(self.coarse), math.isfinite(self.fine))
        if not all(available):
            return 0.0 if not any(available) else math.inf
        size = abs(self.difference)
        if size == 0.0:
            return 0.0
        return size / self.allowed if self.allowed > 0 else math.inf


def _figures(x: Mapping[str, float] | Result) -> Mapping[str, float]:
    return reported_figures(x) if isinstance(x, Result) else x


def _available(value: float | None) -> bool:
    return value is not None and math.isfinite(value)


def compare(
    coarse: Mapping[str, float] | Result,
    fine: Mapping[str, float] | Result,
    rel: float = 0.01,
    deg: float = 0.1,
) -> list[Deviation]:
    """Return the deviation of every figure between a coarse and a fine run.

    The rule: a rotation (:func:`figure_kind`, in degrees) may differ by ``deg`` degrees;
    any other figure by ``rel`` times its scale, the largest magnitude of the same
    quantity (:func:`quantity`) in either run. For most figures the quantity is the figure
    alone, so the scale is ``max(|coarse|, |fine|)``. The two extremes of one channel,
    ``<q> max`` and ``<q> min`` (the section loads), share one scale: the larger
    ``|extreme|`` of the pair in either run.

    Why the pair shares a scale: the integration error of a channel scales with the
    channel's magnitude, not with the value of one of its extremes. A neck force that
    reaches +540 N and only dips to -5 N has a minimum made of small transients; judged
    against itself 1 % would be 0.05 N, far below the error its +540 N excursion carries,
    so the minimum would fail on noise. Judged against the channel (540 N) it may move
    5.4 N, the same absolute allowance as the maximum. Taking the scale from both runs
    keeps the rule symmetric in coarse and fine. A channel that is exactly 0 in both
    runs (a lap belt that never tightens) has scale 0 and passes with difference 0; one
    that is 0 in one run and not in the other fails: the force appeared or vanished.

    A figure that is not available (NaN or absent) in one run but available in the other
    is a deviation (``ok`` False, :attr:`Deviation.ratio` inf); one not available in
    either passes.

    Args:
        coarse: figures of the shipped run (:func:`reported_figures`), or its result.
        fine: figures of the refined run, or its result.
        rel: allowed relative change of a non-rotation figure [-].
        deg: allowed change of a rotation [deg].

    Returns:
        One deviation per figure of either run: the coarse run's order, then any figures
        only the fine run has.
    """
    coarse, fine = _figures(coarse), _figures(fine)
    names = list(coarse) + [name for name in fine if name not in coarse]
    scale: dict[str, float] = {}
    for figures in (coarse, fine):
        for name, value in figures.items():
            if _available(value):
                q = quantity(name)
                scale[q] = max(scale.get(q, 0.0), abs(float(value)))
    out = []
    for name in names:
        a, b = coarse.get(name), fine.get(name)
        kind = figure_kind(name)
        allowed = deg if kind == ROTATION else rel * scale.get(quantity(name), 0.0)
        if _available(a) and _available(b):
            difference = float(b) - float(a)
            ok = abs(difference) <= allowed
        else:
            difference = math.nan
            ok = not (_available(a) or _available(b))
        out.append(
            Deviation(
                name,
                float(a) if _available(a) else math.nan,
                float(b) if _available(b) else math.nan,
                difference,
                allowed,
                ok,
                kind,
            )
        )
    return out


def check(
    scenario: Scenario | str | Path, factor: float = 4, rel: float = 0.01, deg: float = 0.1
) -> list[Deviation]:
    """Run ``scenario`` as shipped and :func:`refined`, and :func:`compare` the figures.

    Args:
        scenario: a scenario or a scenario file.
        factor: RK4 step division (dopri5: tolerances tightened 100x regardless).
        rel: allowed relative change of a non-rotation figure [-].
        deg: allowed change of a rotation [deg].
    """
    from rearimpact.engine.simulation import simulate

    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    coarse = reported_figures(simulate(scenario))
    fine = reported_figures(simulate(refined(scenario, factor)))
    return compare(coarse, fine, rel, deg)


def worst(deviations: Iterable[Deviation]) -> Deviation | None:
    """Return the deviation using most of its allowance (None for no deviations)."""
    return max(deviations, key=lambda d: d.ratio, default=None)


def _number(x: float) -> str:
    return f"{x:12.5g}" if math.isfinite(x) else f"{'n/a':>12}"


def format_table(deviations: Iterable[Deviation], only_failures: bool = False) -> list[str]:
    """Return a text table of deviations: name, coarse, fine, diff, allowed, used, ok."""
    lines = [
        f"{'figure':<32} {'coarse':>12} {'fine':>12} {'diff':>12} {'allowed':>12} {'used':>7}  ok"
    ]
    for d in deviations:
        if only_failures and d.ok:
            continue
        unit = " deg" if d.kind == ROTATION else ""
        used = f"{100 * d.ratio:6.0f}%" if math.isfinite(d.ratio) else f"{'inf':>7}"
        lines.append(
            f"{d.name:<32} {_number(d.coarse)} {_number(d.fine)} "
            f"{_number(d.difference)} {_number(d.allowed)} {used}  "
            f"{'ok' if d.ok else 'FAIL'}{unit}"
        )
    return lines
