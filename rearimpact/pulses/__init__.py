"""Sled (vehicle) acceleration pulses of a rear impact; see :mod:`rearimpact.pulses.shapes`.

The public names are re-exported here, the ones scenario files and the corridor data
name (``rearimpact.pulses.euroncap_low()``).
"""

from rearimpact.pulses.shapes import (
    Corridor,
    HalfSine,
    Pulse,
    StandardPulse,
    Tabulated,
    Trapezoid,
    Triangle,
    euroncap_high,
    euroncap_low,
    euroncap_medium,
    in_corridor,
    make_pulse,
    standard_pulse,
)

__all__ = [
    "Corridor",
    "HalfSine",
    "Pulse",
    "StandardPulse",
    "Tabulated",
    "Trapezoid",
    "Triangle",
    "euroncap_high",
    "euroncap_low",
    "euroncap_medium",
    "in_corridor",
    "make_pulse",
    "standard_pulse",
]
