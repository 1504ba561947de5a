"""A study's metrics checked against a short run of its first valid case.

The run has :data:`PROBE_SAMPLES` samples and no settling, before a sweep runs any case:
a channel or criterion that run does not produce is refused, naming the ones it does, and
a study with no valid case at all is refused before its first case.
"""

from __future__ import annotations

import difflib

from rearimpact.analysis.injury import injury_criteria
from rearimpact.config.scenario import scenario_from_data
from rearimpact.config.study import Study, with_overrides
from rearimpact.exceptions import ScenarioError

PROBE_SAMPLES = 20
"""Output samples of the short run that names the channels and criteria (:func:`check_metrics`)."""
PROBE_STEP = 1e-4
"""Integrator step (RK4) and output interval of that run [s]."""


def _probe(study: Study):
    """Run the first valid case for :data:`PROBE_SAMPLES` samples.

    Raises:
        ScenarioError: no case is valid; the message gives the first case's error.
    """
    from rearimpact.engine import simulation

    short = {
        "simulation.duration": PROBE_SAMPLES * PROBE_STEP,
        "simulation.settle_time": 0.0,
        "simulation.output_interval": PROBE_STEP,
    }
    first: tuple[str, ScenarioError] | None = None
    for case in study.cases:
        data = with_overrides(study.case_data(case), short)
        data["integrator"] = {"method": "rk4", "step": PROBE_STEP}
        try:
            scenario = scenario_from_data(data, study.base_of(case))
        except ScenarioError as exc:
            first = first or (case.id, exc)
            continue
        return simulation.simulate(scenario)
    case_id, exc = first
    raise ScenarioError(
        f"{study.path}: every one of its {len(study.cases)} cases is refused, "
        f"so none is run; the first, {case_id}: {exc}"
    ) from None


def check_metrics(study: Study) -> None:
    """Raise unless every metric names a channel or criterion a short run of the study makes.

    The ``[output] channels`` entries are checked against the same run.

    The run is the first case whose values the scenario parser accepts, for
    :data:`PROBE_SAMPLES` samples of :data:`PROBE_STEP` with no settling (its channels and
    criteria names do not depend on the duration). A study none of whose cases the parser
    accepts is refused before any case runs.

    Raises:
        ScenarioError: naming the metric, close matches and every name that is allowed;
            or no case is valid (naming the first case's error).
        RearImpactError: the short run failed (that case's scenario diverges at once).
    """
    result = _probe(study)
    criteria = None
    if any(m.criterion for m in study.metrics):
        found = injury_criteria(result)
        criteria = [*found.values, *found.unavailable]
    for m in study.metrics:
        kind, name, known = (
            ("channel", m.channel, sorted(result.channels))
            if m.channel
            else ("criterion", m.criterion, criteria)
        )
        if name not in known:
            close = difflib.get_close_matches(name, known, n=3)
            hint = f" (did you mean {', '.join(map(repr, close))}?)" if close else ""
            curve = study.curves is not None and name in study.curves.channels
            where = "[curves] channels entry" if curve else f"[[metrics]] {kind} ="
            raise ScenarioError(
                f"{study.path}: {where} {name!r} is not a {kind} of "
                f"{study.base.name}'s results{hint}; allowed: {', '.join(known)}"
            )
    for name in study.output_channels or ():
        if name not in result.channels:
            close = difflib.get_close_matches(name, result.channels, n=3)
            hint = f" (did you mean {', '.join(map(repr, close))}?)" if close else ""
            raise ScenarioError(
                f"{study.path}: [output] channels entry {name!r} is not a channel of "
                f"{study.base.name}'s results{hint}; allowed: {', '.join(sorted(result.channels))}"
            )
