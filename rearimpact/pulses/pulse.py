"""The interface every sled pulse implements: :class:`Pulse`.

A pulse is the acceleration ``a(t)`` [m/s²] of the vehicle frame B1 along +x (forward: a
rear impact pushes the struck car forward). It is zero for ``t < 0`` and after
:attr:`Pulse.duration`. Every pulse gives its velocity change :attr:`Pulse.delta_v` exactly
and the vehicle's velocity and displacement in closed form, so that the simulator can add
the sled motion back to occupant motion relative to B1.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from rearimpact.constants import KMH, G


def as_output(result: np.ndarray) -> float | np.ndarray:
    """Return a 0-d result as a float, any other as the array itself."""
    return float(result) if result.ndim == 0 else result


@dataclass(frozen=True)
class Pulse(ABC):
    """Vehicle acceleration along +x [m/s²], zero before ``t = 0`` and after the pulse ends."""

    shape: ClassVar[str]

    @property
    @abstractmethod
    def duration(self) -> float:
        """Time [s] after which the acceleration is zero."""

    @property
    @abstractmethod
    def delta_v(self) -> float:
        """Velocity change of the vehicle over the whole pulse [m/s] (exact)."""

    @property
    @abstractmethod
    def peak(self) -> float:
        """Largest acceleration of the pulse [m/s²]."""

    @property
    def extreme(self) -> float:
        """Signed acceleration of largest magnitude [m/s²] (negative: the vehicle slows)."""
        return self.peak

    @abstractmethod
    def acceleration(self, t: float) -> float:
        """Return the vehicle acceleration [m/s²] at time ``t`` [s] (scalar, fast)."""

    @abstractmethod
    def acceleration_array(self, t: np.ndarray) -> np.ndarray:
        """Return the vehicle acceleration [m/s²] at each time of ``t`` [s]."""

    @abstractmethod
    def velocity(self, t: float | np.ndarray) -> float | np.ndarray:
        """Return the vehicle velocity [m/s] at ``t`` [s], starting from rest at ``t = 0``."""

    @abstractmethod
    def displacement(self, t: float | np.ndarray) -> float | np.ndarray:
        """Return the vehicle displacement [m] along +x at ``t`` [s], zero at ``t = 0``."""

    def describe(self) -> str:
        """Return one line: shape, signed peak [g], duration [ms] and ΔV [m/s] and [km/h]."""
        dv = self.delta_v
        return (
            f"{self.shape}: peak {self.extreme / G:.2f} g, duration {self.duration * 1e3:.1f} ms, "
            f"delta-V {dv:.2f} m/s ({dv / KMH:.1f} km/h)"
        )
