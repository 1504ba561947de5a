"""rearimpact: a seated human occupant in a rear-end impact, simulated with Pinocchio.

Public API::

    scenario = rearimpact.load_scenario("scenarios/viano_22deg.toml")
    result = rearimpact.simulate(scenario)
    result.channel("head_chest_rotation_deg")
    result.save("out/viano_22deg")
    rearimpact.Result.load("out/viano_22deg")

The exceptions are imported with the package; the rest of the API (and ``__version__``)
on first use, so that ``import rearimpact`` and the command line start without loading
Pinocchio, Numba, SciPy or yourdfpy.
"""

from __future__ import annotations

import importlib
import importlib.util
from typing import TYPE_CHECKING

from rearimpact.exceptions import (
    ChannelError,
    ModelError,
    RearImpactError,
    ScenarioError,
    SimulationError,
)

if TYPE_CHECKING:
    from rearimpact._version import __version__ as __version__
    from rearimpact.occupant import load_occupant
    from rearimpact.result import Result
    from rearimpact.scenario import Scenario, load_scenario
    from rearimpact.simulation import build, simulate

_LAZY = {
    "__version__": "rearimpact._version",
    "load_occupant": "rearimpact.occupant",
    "Result": "rearimpact.result",
    "Scenario": "rearimpact.scenario",
    "load_scenario": "rearimpact.scenario",
    "build": "rearimpact.simulation",
    "simulate": "rearimpact.simulation",
}
"""Attributes imported on first access, and the module each comes from."""

__all__ = [
    "ChannelError",
    "ModelError",
    "RearImpactError",
    "Result",
    "Scenario",
    "ScenarioError",
    "SimulationError",
    "build",
    "load_occupant",
    "load_scenario",
    "simulate",
]


def __getattr__(name: str):
    """Import a name of :data:`_LAZY`, or a submodule, on first access (PEP 562).

    Submodules load on access too, as when the package imported them eagerly:
    ``import rearimpact; rearimpact.simulation.simulate`` still works.
    """
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
    elif not name.startswith("_") and importlib.util.find_spec(f"{__name__}.{name}"):
        value = importlib.import_module(f"{__name__}.{name}")
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_LAZY})
