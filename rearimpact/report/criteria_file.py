"""``criteria.json``: the injury criteria of a run, written beside its result.

``rearimpact run`` writes it into the result directory after the result, so a run's
criteria can be read without loading the result or recomputing them::

    {
      "scenario": "viano_22deg",
      "rearimpact_version": "0.1.0",
      "whiplash_window_s": [0.0, 0.15],
      "criteria": {
        "NIC": {"value": 25.55, "unit": "m²/s²", "time_s": 0.053, "filter": "CFC 60",
                "window_s": [0.0, 0.15], "note": "Boström et al. 1996; ..."},
        ...
      },
      "unavailable": {"head rebound velocity": "no rebound ..."}
    }

The values are the criteria of the run's figures (:mod:`rearimpact.report.figures`):
every registered criterion of :func:`rearimpact.analysis.injury.injury_criteria`, the
seatback rows of a yielding seat included (units in ``unit``, times and windows in
seconds; a non-finite value is ``null``).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from rearimpact.analysis.injury import InjuryCriteria
from rearimpact.outputs import write_text

CRITERIA_FILE = "criteria.json"
"""The file name, in the result directory."""


def _number(value: float | None) -> float | None:
    return None if value is None or not math.isfinite(value) else float(value)


def criteria_data(criteria: InjuryCriteria, metadata: dict) -> dict:
    """Return the JSON-ready record of ``criteria`` (layout: the module docstring)."""

    def window(span):
        return None if span is None else [_number(span[0]), _number(span[1])]

    return {
        "scenario": metadata.get("name"),
        "rearimpact_version": metadata.get("rearimpact_version"),
        "whiplash_window_s": window(criteria.window),
        "criteria": {
            name: {
                "value": _number(c.value),
                "unit": c.unit,
                "time_s": _number(c.time),
                "filter": c.filter,
                "window_s": window(c.window),
                "note": c.note,
            }
            for name, c in criteria.values.items()
        },
        "unavailable": dict(criteria.unavailable),
    }


def write_criteria(directory: str | Path, criteria: InjuryCriteria, metadata: dict) -> Path:
    """Write ``criteria.json`` into ``directory`` whole.

    Through :func:`rearimpact.outputs.write_text`: staged and renamed over, and listed
    among the files rearimpact wrote there, so a later run may replace the directory.

    Raises:
        OutputError: the file cannot be written there.
    """
    text = json.dumps(
        criteria_data(criteria, metadata), indent=2, ensure_ascii=False, allow_nan=False
    )
    return write_text(Path(directory) / CRITERIA_FILE, text + "\n", "--out")
