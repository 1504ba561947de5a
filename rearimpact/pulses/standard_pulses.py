"""Standard whiplash sled pulses, by name: the Euro NCAP low, medium and high pulses.

Each (:func:`euroncap_low`, :func:`euroncap_medium`, :func:`euroncap_high`) comes with a
corridor (lower and upper acceleration bounds versus time, ``rearimpact/data/pulses/``) and
a required ΔV; :func:`~rearimpact.pulses.corridor.in_corridor` checks a pulse against the
corridor. Several of their numbers could not be confirmed from a published source; see
each function. :data:`STANDARD_PULSES` is the registry scenarios name them from.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from rearimpact.constants import KMH, G
from rearimpact.exceptions import ScenarioError
from rearimpact.pulses.analytic import make_pulse
from rearimpact.pulses.corridor import Corridor
from rearimpact.pulses.pulse import Pulse

DATA_DIR = Path(__file__).resolve().parents[1] / "data" / "pulses"


@dataclass(frozen=True)
class StandardPulse:
    """A named test pulse: nominal shape, acceptance corridor and required ΔV.

    Attributes:
        name: registry name, e.g. ``"euroncap_medium"``.
        nominal: the nominal pulse used in simulations.
        corridor: acceptance corridor of the sled acceleration.
        delta_v: required velocity change [m/s].
        delta_v_tolerance: accepted deviation of ΔV [m/s].
        source: references and which numbers are unconfirmed.
    """

    name: str
    nominal: Pulse
    corridor: Corridor = field(compare=False)
    delta_v: float
    delta_v_tolerance: float
    source: str


_SOURCES = (
    "Euro NCAP, The Dynamic Assessment of Car Seats for Neck Injury Protection, Testing "
    "Protocol v3.2 (2014) [not read: text not found]; pulse definition history in Euro NCAP "
    "GTR7-06-08 'Medium Severity Whiplash Pulse' (2011, UNECE GTR7 informal group); "
    "16 km/h (IIHS, Euro NCAP) and 24 km/h (Euro NCAP) severities per the Traffic Injury "
    "Prevention sled study indexed at wbldb.lievers.net/10338982."
)


def _standard(name: str, nominal: Pulse, delta_v: float, note: str) -> StandardPulse:
    corridor = Corridor.from_csv(DATA_DIR / f"{name}_corridor.csv")
    return StandardPulse(name, nominal, corridor, delta_v, 1.0 * KMH, f"{note} {_SOURCES}")


def euroncap_low() -> StandardPulse:
    """Euro NCAP low-severity whiplash pulse.

    Nominal: trapezoid, ΔV 16 km/h (unconfirmed for this pulse), mean acceleration 4.5 g
    (unconfirmed), plateau 6 g (unconfirmed) with rise and fall each 1/4 of the duration
    (unconfirmed): duration 100.7 ms. ΔV tolerance ±1 km/h (unconfirmed). Corridor:
    provisional, constructed as the nominal ±1 g with ±3 ms timing slack, not the
    published one (unconfirmed).
    """
    nominal = make_pulse(
        "trapezoid", peak_g=6.0, delta_v=16.0 * KMH, rise_fraction=0.25, fall_fraction=0.25
    )
    return _standard(
        "euroncap_low",
        nominal,
        16.0 * KMH,
        "Nominal shape, peak, ΔV tolerance and corridor unconfirmed.",
    )


def euroncap_medium() -> StandardPulse:
    """Euro NCAP medium-severity pulse (= IIHS / RCAR-IIWPG 16 km/h seat test).

    Nominal: triangle, ΔV 16 km/h, peak 10 g (the "16 km/h 10 g pulse" of GTR7-06-14),
    giving a duration of 90.6 ms and a mean of 5 g. Peak at mid-duration (unconfirmed:
    the IIWPG definition has gates at the start, peak and end whose times were not found).
    ΔV tolerance ±1 km/h (unconfirmed). Corridor: provisional, constructed as the nominal
    ±1 g with ±3 ms timing slack, not the published one (unconfirmed).
    """
    nominal = make_pulse("triangle", peak_g=10.0, delta_v=16.0 * KMH)
    return _standard(
        "euroncap_medium",
        nominal,
        16.0 * KMH,
        "Peak time, ΔV tolerance and corridor unconfirmed.",
    )


def euroncap_high() -> StandardPulse:
    """Euro NCAP high-severity whiplash pulse.

    Nominal: trapezoid, ΔV 24 km/h, mean acceleration 6.5 g (unconfirmed), rise and fall
    each 1/4 of the duration (unconfirmed): plateau 8.67 g, duration 104.6 ms. ΔV tolerance
    ±1 km/h (unconfirmed). Corridor: provisional, constructed as the nominal ±1 g with
    ±3 ms timing slack, not the published one (unconfirmed).
    """
    dv = 24.0 * KMH
    duration = dv / (6.5 * G)
    nominal = make_pulse(
        "trapezoid", duration=duration, delta_v=dv, rise_fraction=0.25, fall_fraction=0.25
    )
    return _standard(
        "euroncap_high",
        nominal,
        dv,
        "Nominal shape, mean acceleration, ΔV tolerance and corridor unconfirmed.",
    )


STANDARD_PULSES: dict[str, Callable[[], StandardPulse]] = {
    "euroncap_high": euroncap_high,
    "euroncap_low": euroncap_low,
    "euroncap_medium": euroncap_medium,
}


def standard_pulse(name: str) -> StandardPulse:
    """Return the standard pulse registered under ``name``.

    Raises:
        ScenarioError: unknown name; the message lists the known ones.
    """
    if name not in STANDARD_PULSES:
        raise ScenarioError(
            f"standard pulse {name!r} is not known; allowed: {', '.join(STANDARD_PULSES)}"
        )
    return STANDARD_PULSES[name]()
