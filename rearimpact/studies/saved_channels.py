"""The channels a sweep's saved case results keep (a study's ``[output] channels``).

``sweep --save-results`` saves each case's full result (``cases/<case id>/result.npz``).
A study with ``[output] channels = [...]`` keeps, of the result's channels, only

- the channels it lists,
- the channels of its ``channel`` metrics and of its ``[curves]``,
- when it has a ``criterion`` metric: the channels every registered injury criterion reads,
  and the head-restraint force that sets their window W, so that ``assess`` recomputes its
  criteria (and the rest) from the saved result.

The state, kinematics, energy terms and metadata are kept whole (``view`` needs them), so a
saved result stays self-contained. The names are checked against a short run of the study
before any case runs (:func:`~rearimpact.studies.study_check.check_metrics`).
"""

from __future__ import annotations

from dataclasses import replace

from rearimpact.analysis.criteria import registered
from rearimpact.analysis.criteria.seat import HEADREST_CHANNEL
from rearimpact.config.study import Study
from rearimpact.results.result import Result


def saved_channels(study: Study) -> tuple[str, ...] | None:
    """The channels a saved case result of ``study`` keeps, or None for every channel."""
    if study.output_channels is None:
        return None
    wanted = [*study.output_channels, *(m.channel for m in study.metrics if m.channel)]
    wanted += study.curves.channels if study.curves is not None else ()
    if any(m.criterion for m in study.metrics):
        wanted += [c for criterion in registered() for c in criterion.channels]
        wanted.append(HEADREST_CHANNEL)
    return tuple(dict.fromkeys(wanted))


def keep_channels(result: Result, channels: tuple[str, ...] | None) -> Result:
    """``result`` with only those of its channels in ``channels`` (all if None), in its order.

    A name the result lacks is skipped: a criterion channel of an element the case does
    not have (a scenario without a recliner has no ``recliner_permanent_set_deg``).
    """
    if channels is None:
        return result
    keep = set(channels)
    return replace(result, channels={k: v for k, v in result.channels.items() if k in keep})
