"""What defines one generated occupant: :class:`Anthropometry`, and the 50th male it scales.

:class:`Anthropometry` holds the de Leva (1996) table of the occupant's sex
(:mod:`rearimpact.model.segment_tables`), its stature, mass, sitting height and
buttock-knee length, and two geometry factors (lengthwise and breadth) applied to the
assumed dimensions of the 50th-percentile male below (contact-sphere radii, joint depths,
girths). :data:`REFERENCE` is that male, the occupant of ``urdf/occupant_50m.urdf``.
:func:`rearimpact.model.occupant_generator.urdf_text` writes an occupant's URDF; scaled
occupants: :mod:`rearimpact.model.scaling`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from rearimpact.checks import bad_value
from rearimpact.exceptions import ModelError
from rearimpact.model.segment_tables import TABLES, SegmentTable

# Assumed dimensions of the 50th-percentile male; other occupants multiply them by
# Anthropometry.length_factor (lengthwise) or Anthropometry.breadth (breadths, depths,
# radii). Sources or the assumption behind each are in urdf/README.md.
ANKLE_HEIGHT_FRACTION = 0.039  # [-] of stature, ankle joint above the sole (Drillis & Contini)
HEEL_BEHIND_ANKLE = 0.05  # [m] at the de Leva reference stature (assumption)
VERTEX_ABOVE_OC = 0.145  # [m], vertex above the occipital condyles (assumption)
HEAD_CM_FORWARD = 0.010  # [m], head CM ahead of the condyles (Beier et al. 1979)
NECK_CIRCUMFERENCE = 0.38  # [m] (assumption)
TISSUE_DENSITY = 1050.0  # [kg/m^3], soft tissue (assumption)
KNEE_FRONT_AHEAD_OF_KJC = 0.055  # [m], patella surface ahead of the knee joint (assumption)
HIP_HALF_WIDTH = 0.090  # [m], hip joint centre to midline (Bell et al. 1990 rule)
SHOULDER_HALF_WIDTH = 0.170  # [m], shoulder joint centre to midline (0.40 m biacromial)
SHOULDER_BELOW_SUPR = 0.040  # [m], shoulder joint centre below suprasternale (assumption)
X_LOWER_SPINE = -0.060  # [m], lumbar and thoracic joints behind the H-point (assumption)
X_NECK = -0.040  # [m], both neck joints behind the H-point (assumption)
X_SHOULDER = -0.050  # [m], shoulder joint centres behind the H-point (assumption)
X_TRUNK_CM = -0.016  # [m], trunk CMs at mid-depth of a 0.24 m deep torso (assumption)
OC_TO_HEAD_BACK = 0.090  # [m], back of the head behind the condyles (assumption)


@dataclass(frozen=True)
class Anthropometry:
    """Everything that defines one generated occupant (lengths [m], mass [kg]).

    Attributes:
        name: robot name and file stem, e.g. ``"occupant_50m"``.
        title: one-line description for the file header.
        sex: ``"male"`` or ``"female"``: which de Leva table.
        mass: total body mass [kg].
        stature: standing height [m].
        sitting_height: erect sitting height, seat surface to vertex [m].
        buttock_knee_length: seated, back of the buttock to the front of the knee [m].
        length_factor: multiplies the assumed lengthwise dimensions of the 50th male.
        breadth: multiplies the assumed breadths, depths and sphere radii of the 50th male.
        generator: how the file is (re)generated, for the header.
        mass_source: where ``mass`` comes from.
        sitting_source: where ``sitting_height`` comes from.
        buttock_knee_source: where ``buttock_knee_length`` comes from.
        extra: further header text (sources, scaling law), may be empty.
    """

    name: str
    title: str
    sex: str
    mass: float
    stature: float
    sitting_height: float
    buttock_knee_length: float
    length_factor: float = 1.0
    breadth: float = 1.0
    generator: str = "rearimpact.model.occupant_generator"
    mass_source: str = ""
    sitting_source: str = ""
    buttock_knee_source: str = ""
    extra: str = ""

    def __post_init__(self) -> None:
        if self.sex not in TABLES:
            raise ModelError(f"{self.name}: sex {self.sex!r}; allowed: {', '.join(TABLES)}")
        for key in (
            "mass",
            "stature",
            "sitting_height",
            "buttock_knee_length",
            "length_factor",
            "breadth",
        ):
            value = getattr(self, key)
            if not (math.isfinite(value) and value > 0.0):
                raise ModelError(
                    f"{self.name}: "
                    + bad_value(
                        key,
                        value,
                        "a finite number > 0 (zero or negative lengths or masses are not physical)",
                    )
                )
        if not self.sitting_height < self.stature:
            raise ModelError(
                f"{self.name}: "
                + bad_value(
                    "sitting_height",
                    self.sitting_height,
                    f"a number below stature = {self.stature:g} [m]",
                )
            )

    @property
    def table(self) -> SegmentTable:
        """The de Leva table of this occupant's sex."""
        return TABLES[self.sex]

    @property
    def scale(self) -> float:
        """Stature over the de Leva reference stature [-]."""
        return self.stature / self.table.stature

    @property
    def ankle_height(self) -> float:
        """Ankle joint above the sole [m]."""
        return ANKLE_HEIGHT_FRACTION * self.stature

    def lengthwise(self, value: float) -> float:
        """Scale an assumed lengthwise 50th-male dimension [m]."""
        return value * self.length_factor

    def across(self, value: float) -> float:
        """Scale an assumed 50th-male breadth, depth or radius [m]."""
        return value * self.breadth


REFERENCE = Anthropometry(
    name="occupant_50m",
    title="50th-percentile adult male of Hybrid III size",
    sex="male",
    mass=78.2,
    stature=1.753,
    sitting_height=0.884,
    buttock_knee_length=0.616,
    generator="make_occupant_50m.py (same folder)",
    mass_source="Hybrid III 50th male 78.2 kg",
    sitting_source="Hybrid III",
    buttock_knee_source="ANSUR 50th male, unconfirmed",
)
