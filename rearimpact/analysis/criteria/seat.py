"""Seat criteria: when the head restraint meets the head, how far the seatback opens.

- ``T-HRC start`` / ``T-HRC end`` [s]: the first head-restraint contact
  (:func:`head_restraint_contact` of ``headrest_force_N``, force above 1 N); listed only
  when there is contact. Its end also bounds the whiplash window W
  (:func:`whiplash_window`).
- ``seatback dynamic opening`` [deg]: the peak of ``seatback_rotation_deg``, the
  seatback's rotation from its settled angle, rearward positive.
- ``seatback permanent set`` [deg]: ``recliner_permanent_set_deg`` at the end of the
  record, the recliner law's set of the largest rotation.

The seatback rows are listed only for a yielding seatback (``[seat.recliner]``); a rigid
seat has neither channel.
"""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np

from rearimpact.analysis.criteria.registry import (
    RECORD,
    Criterion,
    CriterionValue,
    Inputs,
)
from rearimpact.analysis.criteria.series import NIC_DEFAULT_DURATION, checked_channels
from rearimpact.exceptions import ChannelError

__all__ = [
    "HEADREST_CHANNEL",
    "OPENING_CHANNEL",
    "SET_CHANNEL",
    "head_restraint_contact",
    "whiplash_window",
]

HEADREST_CHANNEL = "headrest_force_N"
"""The head-restraint contact force channel [N]."""
OPENING_CHANNEL = "seatback_rotation_deg"
"""The seatback's rotation from its settled angle, rearward positive [deg]."""
SET_CHANNEL = "recliner_permanent_set_deg"
"""The recliner law's permanent set [deg]."""


def head_restraint_contact(
    t: np.ndarray, contact_force: np.ndarray, threshold: float = 1.0
) -> tuple[float, float] | None:
    """Return the start and end of the first head-restraint contact (T-HRC).

    Contact is a force above ``threshold``; each crossing time is interpolated linearly
    between the samples either side of it. A contact under way at the first (last)
    sample starts (ends) there.

    Args:
        t: uniform time base [s].
        contact_force: magnitude of the head-restraint contact force [N].
        threshold: force above which the head is in contact [N]; default 1 N.

    Returns:
        ``(T-HRC(start) [s], T-HRC(end) [s])``, or ``None`` if there is no contact.
    """
    t, (f,) = checked_channels(t, contact_force=contact_force)
    if not (math.isfinite(threshold) and threshold >= 0.0):
        raise ChannelError(
            f"head_restraint_contact: threshold = {threshold!r}; allowed: a finite number >= 0 [N]"
        )
    above = f > threshold
    if not above.any():
        return None
    first = int(np.argmax(above))
    after = ~above[first:]
    last = first + int(np.argmax(after)) - 1 if after.any() else t.size - 1
    return _crossing(t, f, first - 1, threshold), _crossing(t, f, last, threshold)


def _crossing(t: np.ndarray, f: np.ndarray, i: int, level: float) -> float:
    """Time at which ``f`` crosses ``level`` between samples ``i`` and ``i + 1``."""
    if i < 0:
        return float(t[0])
    if i >= t.size - 1:
        return float(t[-1])
    return float(t[i] + (level - f[i]) / (f[i + 1] - f[i]) * (t[i + 1] - t[i]))


def whiplash_window(t: np.ndarray, contact: tuple[float, float] | None) -> tuple[float, float]:
    """Return W: from ``t[0]`` to T-HRC(end), or the first 150 ms without contact [s]."""
    t0 = float(t[0])
    if contact is not None and contact[1] > t0:
        return t0, contact[1]
    return t0, t0 + NIC_DEFAULT_DURATION


def _contact_times(c: Criterion, run: Inputs) -> Iterator[CriterionValue]:
    if run.contact_error is not None:
        raise run.contact_error
    if run.contact is not None:
        for name, when in zip(("T-HRC start", "T-HRC end"), run.contact, strict=True):
            yield c.value(run, when, None, name=name)


def _opening(c: Criterion, run: Inputs) -> Iterator[CriterionValue]:
    rotation = run.result.channels.get(OPENING_CHANNEL)
    if rotation is not None:
        k = int(np.argmax(rotation))
        yield c.value(run, float(rotation[k]), float(run.result.time[k]))


def _permanent_set(c: Criterion, run: Inputs) -> Iterator[CriterionValue]:
    permanent_set = run.result.channels.get(SET_CHANNEL)
    if permanent_set is not None:
        yield c.value(run, float(permanent_set[-1]), float(run.result.time[-1]))


CRITERIA = (
    Criterion(
        "T-HRC",
        "s",
        (HEADREST_CHANNEL,),
        None,
        RECORD,
        _contact_times,
        "first head-restraint contact, force > 1 N",
        unavailable_as=("T-HRC start", "T-HRC end"),
    ),
    Criterion(
        "seatback dynamic opening",
        "deg",
        (OPENING_CHANNEL,),
        None,
        RECORD,
        _opening,
        "peak rotation from the settled angle, rearward",
    ),
    Criterion(
        "seatback permanent set",
        "deg",
        (SET_CHANNEL,),
        None,
        RECORD,
        _permanent_set,
        "the recliner law's set of the largest rotation",
    ),
)
"""The criteria of this family, in the order a run lists them."""
