"""Field checks of the frozen records: one rule for a number in a range, one message shape.

Every record (scenario, seat, posture, contact and belt laws, integrator settings) checks
its own fields in ``__post_init__`` with :func:`check_number`, so a record built or
``replace``d from Python is refused exactly as the same value in a file. The message is
``"owner: key = value; allowed: ..."``; the TOML reader catches the :class:`FieldError`
and names the file and the dotted key instead of the owner (:meth:`FieldError.at`), so
both messages end alike: ``"back_angle_deg = nan; allowed: a number in [0, 60] [deg]"``.
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass
from numbers import Real
from typing import Any

from rearimpact.exceptions import ScenarioError

_SHOWN = 60
"""Characters of a non-path value's ``repr`` shown in full in a message."""
PATH_MAX = 4096
"""Longest path name [characters] (Linux ``PATH_MAX``; Windows and macOS allow fewer)."""
NAME_RULE = "letters, digits, _ - . (not starting with '.'), at most 100 characters"
_NAME = re.compile(r"[A-Za-z0-9_-][A-Za-z0-9_.-]{0,99}")


def is_name(value: Any) -> bool:
    """Return whether ``value`` is a plain name (see :data:`NAME_RULE`): safe as a file name."""
    return isinstance(value, str) and _NAME.fullmatch(value) is not None


def is_number(value: Any) -> bool:
    """Return whether ``value`` is a real number (not a bool) that is finite as a float."""
    if isinstance(value, bool) or not isinstance(value, Real):
        return False
    try:
        return math.isfinite(value)
    except OverflowError:
        return False


def show(value: Any) -> str:
    """Return ``repr(value)`` on one line; only a value that cannot be a path is shortened.

    A path (a :class:`~os.PathLike`, or a string of at most :data:`PATH_MAX` characters,
    which any path name is) is shown whole, so a message does not depend on where the
    files are. Longer strings and other values over :data:`_SHOWN` characters (a 3 000-deep
    list) keep their start and end and give their length.
    """
    text = repr(value)
    if (
        len(text) <= _SHOWN
        or isinstance(value, os.PathLike)
        or (isinstance(value, str) and len(value) <= PATH_MAX)
    ):
        return text
    return f"{text[: _SHOWN - 20]}...{text[-8:]} ({len(text)} characters)"


@dataclass(frozen=True)
class Span:
    """Allowed values of a number: ``[lo, hi]``, an end excluded with ``lo_open``/``hi_open``.

    The value must be finite, except ``+inf`` where ``inf_ok`` (an unbounded plane).
    """

    lo: float = -math.inf
    hi: float = math.inf
    unit: str = ""
    lo_open: bool = False
    hi_open: bool = False
    inf_ok: bool = False

    def __contains__(self, value: Any) -> bool:
        if self.inf_ok and not isinstance(value, bool) and value == math.inf:
            return True
        return (
            is_number(value)
            and self.lo <= value <= self.hi
            and not ((self.lo_open and value == self.lo) or (self.hi_open and value == self.hi))
        )

    def __str__(self) -> str:
        left = "(" if self.lo_open or math.isinf(self.lo) else "["
        right = ")" if not self.inf_ok and (self.hi_open or math.isinf(self.hi)) else "]"
        unit = f" [{self.unit}]" if self.unit else ""
        return f"a number in {left}{self.lo:g}, {self.hi:g}{right}{unit}"


def bad_value(key: str, value: Any, allowed: str) -> str:
    """Return the one message shape after its owner: ``"key = value; allowed: ..."``.

    Args:
        key: what holds the value (a field, ``"link 'head' mass"``).
        value: the bad value, shown by :func:`show`.
        allowed: what is allowed, e.g. ``"a number in [0, 60] [deg]"``.
    """
    return f"{key} = {show(value)}; allowed: {allowed}"


class FieldError(ScenarioError):
    """A record field holds a value its record does not allow.

    Args:
        owner: the record, for a message from Python (``"seat"``, ``"contact law"``).
        key: the field, as the scenario file names it below its table.
        value: the bad value.
        allowed: what is allowed, e.g. ``"a number in [0, 60] [deg]"``.
    """

    def __init__(self, owner: str, key: str, value: Any, allowed: str) -> None:
        self.key, self.value, self.allowed = key, value, allowed
        super().__init__(f"{owner}: {bad_value(key, value, allowed)}")

    def at(self, where: str, key: str) -> ScenarioError:
        """Return the same error named as a file names it: ``where: key = ...``."""
        return ScenarioError(f"{where}: {bad_value(key, self.value, self.allowed)}")


def check_number(owner: str, key: str, value: Any, span: Span) -> float:
    """Return ``value`` as a float if it is in ``span``; raise :class:`FieldError` if not."""
    if value not in span:
        raise FieldError(owner, key, value, str(span))
    return float(value)


def check_fields(record: Any, owner: str, spans: dict[str, Span]) -> None:
    """Check each field of a frozen ``record`` named in ``spans``; store it as a float."""
    for key, span in spans.items():
        object.__setattr__(record, key, check_number(owner, key, getattr(record, key), span))
