"""How to integrate: the integrator method, step and tolerances a scenario asks for."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rearimpact.exceptions import ScenarioError

METHODS = ("rk4", "dopri5")
"""Integrator methods: classical fixed-step RK4 and adaptive Dormand–Prince 5(4)."""


@dataclass(frozen=True)
class IntegratorSettings:
    """How to integrate.

    Attributes:
        method: ``"rk4"`` (fixed step) or ``"dopri5"`` (adaptive).
        step: RK4 step, or the adaptive method's first step [s].
        rtol: relative tolerance on velocities (adaptive only) [-].
        atol: absolute tolerance on positions [m, rad] and velocities [m/s, rad/s]; the
            position part is measured against a 1 m / 1 rad scale times ``rtol`` (adaptive).
        max_step: largest adaptive step [s].
        min_step: an adaptive step below this is a step-size collapse [s].
    """

    method: str = "rk4"
    step: float = 4e-4
    rtol: float = 1e-5
    atol: float = 1e-7
    max_step: float = 2e-3
    min_step: float = 1e-9

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise ScenarioError(
                f"integrator.method = {self.method!r}; allowed: {', '.join(METHODS)}"
            )
        for key in ("step", "rtol", "atol", "max_step", "min_step"):
            value = getattr(self, key)
            if not (isinstance(value, int | float) and np.isfinite(value) and value > 0):
                raise ScenarioError(f"integrator.{key} = {value!r}; it must be a number > 0")
        if self.min_step >= self.max_step:
            raise ScenarioError(
                f"integrator.min_step = {self.min_step} must be below max_step = {self.max_step}"
            )
