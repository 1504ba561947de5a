"""Physical constants shared by the package."""

G = 9.80665
"""Standard gravity [m/s²] (ISO 80000-3), the unit of the ``_g`` channels and pulses."""
KMH = 1.0 / 3.6
"""One km/h [m/s], the unit of the ΔV of the standard pulses."""
