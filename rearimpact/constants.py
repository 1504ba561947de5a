"""Physical constants shared by the package."""

G = 9.80665
"""Standard gravity [m/s²] (ISO 80000-3), the unit of the ``_g`` channels and pulses."""
