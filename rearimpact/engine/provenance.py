"""What a saved result records about its run: the resolved scenario and the occupant.

Both go into ``Result.metadata`` at the end of a run, so that a result is analysed and
exported without its scenario or URDF file:

- ``scenario_resolved``: :func:`scenario_json`, the scenario as simulated (every default
  filled in, a sweep case's overrides applied, paths absolute) as JSON text;
- ``occupant_description``: :func:`occupant_description`, the occupant's measured mass,
  stature and sitting height, and which shipped reference occupant it is, if any.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np

from rearimpact.exceptions import ModelError
from rearimpact.model.anthropometry import REFERENCE, Anthropometry
from rearimpact.model.occupant import Occupant
from rearimpact.model.scaling import FEMALE_05, MALE_95, measure

REFERENCES: dict[str, Anthropometry] = {"50M": REFERENCE, "05F": FEMALE_05, "95M": MALE_95}
"""The shipped occupants (``urdf/occupant_<key>.urdf``) by percentile and sex."""
MASS_TOLERANCE = 0.05
"""[kg] a measured occupant within this of a reference's mass (and within
:data:`LENGTH_TOLERANCE` of its stature and sitting height) is that reference; the
shipped files measure within 0.03 kg and 0.02 mm of their definitions."""
LENGTH_TOLERANCE = 2e-3
"""[m] see :data:`MASS_TOLERANCE`."""


def _plain(value: object) -> object:
    """Return ``value`` as JSON-ready data: dataclasses as ``{"type": name, fields...}``."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {
            "type": type(value).__name__,
            **{f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)},
        }
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray | np.generic):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    if value is None or isinstance(value, bool | int | float | str):
        return value
    return repr(value)


def scenario_json(scenario: object) -> str:
    """Return the resolved scenario (a :class:`~rearimpact.config.scenario.Scenario`) as JSON."""
    return json.dumps(_plain(scenario))


def occupant_description(occupant: Occupant) -> dict:
    """Return the occupant's URDF, measured size and reference key (or ``None``).

    ``reference`` is a key of :data:`REFERENCES` when the occupant measures as that
    shipped occupant, else ``None`` (a scaled or custom occupant). An occupant without
    the links :func:`~rearimpact.model.scaling.measure` needs has ``None`` measures.
    """
    try:
        m = measure(occupant)
    except ModelError:
        return {
            "urdf": str(occupant.path),
            "mass_kg": occupant.mass,
            "stature_m": None,
            "sitting_height_m": None,
            "sex": None,
            "reference": None,
        }
    reference = next(
        (
            key
            for key, a in REFERENCES.items()
            if abs(m.mass - a.mass) <= MASS_TOLERANCE
            and abs(m.stature - a.stature) <= LENGTH_TOLERANCE
            and abs(m.sitting_height - a.sitting_height) <= LENGTH_TOLERANCE
        ),
        None,
    )
    return {
        "urdf": str(occupant.path),
        "mass_kg": float(m.mass),
        "stature_m": float(m.stature),
        "sitting_height_m": float(m.sitting_height),
        "sex": REFERENCES[reference].sex if reference else None,
        "reference": reference,
    }
