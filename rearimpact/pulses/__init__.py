"""Sled (vehicle) acceleration pulses of a rear impact.

A pulse (:class:`Pulse`, :mod:`.pulse`) is the acceleration [m/s²] of the vehicle frame
along +x, with its ΔV, velocity and displacement exact. The modules, one concept each:

- :mod:`.pulse`: the interface every pulse implements;
- :mod:`.piecewise_linear`: the exact integration of a pulse linear between knots;
- :mod:`.analytic`: :class:`HalfSine`, :class:`Triangle`, :class:`Trapezoid` and
  :func:`make_pulse` (a shape from two of peak, duration and ΔV);
- :mod:`.tabulated`: :class:`Tabulated`, samples from arrays or a CSV file;
- :mod:`.csv_file`: the reader of pulse and corridor CSV files;
- :mod:`.limits`: the physical ranges of a pulse and the checks of sampled series;
- :mod:`.corridor`: :class:`Corridor` and :func:`in_corridor`;
- :mod:`.standard_pulses`: the Euro NCAP low, medium and high pulses by name.

The public names are re-exported here, the ones scenario files and the corridor data
name (``rearimpact.pulses.euroncap_low()``).
"""

from rearimpact.pulses.analytic import HalfSine, Trapezoid, Triangle, make_pulse
from rearimpact.pulses.corridor import Corridor, in_corridor
from rearimpact.pulses.pulse import Pulse
from rearimpact.pulses.standard_pulses import (
    StandardPulse,
    euroncap_high,
    euroncap_low,
    euroncap_medium,
    standard_pulse,
)
from rearimpact.pulses.tabulated import Tabulated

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
