"""How to integrate: the integrator method, step and tolerances a scenario asks for."""

from __future__ import annotations

from dataclasses import dataclass

from rearimpact.checks import FieldError, Span, check_fields

METHODS = ("rk4", "dopri5")
"""Integrator methods: classical fixed-step RK4 and adaptive Dormand–Prince 5(4)."""

POSITIVE_SPANS = {
    "step": Span(0.0, lo_open=True, unit="s"),
    "rtol": Span(0.0, lo_open=True),
    "atol": Span(0.0, lo_open=True),
    "max_step": Span(0.0, lo_open=True, unit="s"),
    "min_step": Span(0.0, lo_open=True, unit="s"),
}
"""Allowed values of the :class:`IntegratorSettings` numbers for any system; a scenario
of the occupant caps them further (:data:`rearimpact.config.scenario.STEP_CAPS`)."""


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
            raise FieldError("integrator", "method", self.method, f"one of {', '.join(METHODS)}")
        check_fields(self, "integrator", POSITIVE_SPANS)
        if self.min_step >= self.max_step:
            raise FieldError(
                "integrator",
                "min_step",
                self.min_step,
                f"a step below max_step = {self.max_step:g} [s]",
            )
