"""de Leva's segment parameters of the male and the female body: :data:`TABLES`.

Segment data: de Leva P (1996), "Adjustments to Zatsiorsky-Seluyanov's segment inertia
parameters", J Biomech 29:1223-1230, Table 4; mass fractions, CM positions and radii as
transcribed in BMClab/BMC ``data/BSPmale_ZdeLeva.txt`` and ``BSPfemale_ZdeLeva.txt``.
"""

from __future__ import annotations

from dataclasses import dataclass

Segment = tuple[float, float, float, tuple[float, float, float]]
"""One segment's row of a :class:`SegmentTable` (see :attr:`SegmentTable.segments`)."""


@dataclass(frozen=True)
class SegmentTable:
    """de Leva's segment parameters for one sex.

    Attributes:
        sex: ``"male"`` or ``"female"``.
        stature: the table's reference stature [m].
        segments: per segment (mass fraction, length [m] at ``stature``, CM from the first
            endpoint as a fraction of length, radii of gyration as fractions of length:
            sagittal, transverse, longitudinal).
        vert_cerv: vertex-cervicale length (head definition 2) at ``stature`` [m].
        description: the table's reference, for the file header.
    """

    sex: str
    stature: float
    segments: dict[str, Segment]
    vert_cerv: float
    description: str


MALE = SegmentTable(
    "male",
    1.741,
    {
        "head_neck": (0.0694, 0.2033, 0.5976, (0.362, 0.376, 0.312)),  # VERT-MIDG
        "upper_trunk": (0.1596, 0.1707, 0.2999, (0.716, 0.454, 0.659)),  # SUPR-XYPH
        "middle_trunk": (0.1633, 0.2155, 0.4502, (0.482, 0.383, 0.468)),  # XYPH-OMPH
        "lower_trunk": (0.1117, 0.1457, 0.6115, (0.615, 0.551, 0.587)),  # OMPH-MIDH
        "upper_arm": (0.0271, 0.2817, 0.5772, (0.285, 0.269, 0.158)),  # SJC-EJC
        "forearm": (0.0162, 0.2689, 0.4574, (0.276, 0.265, 0.121)),  # EJC-WJC
        "hand": (0.0061, 0.0862, 0.7900, (0.628, 0.513, 0.401)),  # WJC-MET3
        "thigh": (0.1416, 0.4222, 0.4095, (0.329, 0.329, 0.149)),  # HJC-KJC
        "shank": (0.0433, 0.4340, 0.4395, (0.251, 0.246, 0.102)),  # KJC-AJC
        "foot": (0.0137, 0.2581, 0.4415, (0.257, 0.245, 0.124)),  # HEEL-TTIP
    },
    0.2429,
    "male (young athletes; reference stature\n  1.741 m, body mass 73.0 kg)",
)

# Female lengths (de Leva Table 4, reference stature 1.735 m) are not in the BMC files;
# they were transcribed from the paper's table by hand (unconfirmed). Check: the three
# trunk lengths sum to de Leva's whole-trunk SUPR-MIDH length, 0.5293 m.
FEMALE = SegmentTable(
    "female",
    1.735,
    {
        "head_neck": (0.0668, 0.2002, 0.5894, (0.330, 0.359, 0.318)),
        "upper_trunk": (0.1545, 0.1425, 0.2077, (0.746, 0.502, 0.718)),
        "middle_trunk": (0.1465, 0.2053, 0.4512, (0.433, 0.354, 0.415)),
        "lower_trunk": (0.1247, 0.1815, 0.4920, (0.433, 0.402, 0.444)),
        "upper_arm": (0.0255, 0.2751, 0.5754, (0.278, 0.260, 0.148)),
        "forearm": (0.0138, 0.2643, 0.4559, (0.261, 0.257, 0.094)),
        "hand": (0.0056, 0.0780, 0.7474, (0.531, 0.454, 0.335)),
        "thigh": (0.1478, 0.3685, 0.3612, (0.369, 0.364, 0.162)),
        "shank": (0.0481, 0.4323, 0.4352, (0.267, 0.263, 0.092)),
        "foot": (0.0129, 0.2283, 0.4014, (0.299, 0.279, 0.139)),
    },
    0.2437,
    "female (young athletes; reference\n  stature 1.735 m, body mass 61.9 kg; "
    "lengths transcribed by hand, unconfirmed)",
)

TABLES = {"male": MALE, "female": FEMALE}
AXIAL = ("head_neck", "upper_trunk", "middle_trunk", "lower_trunk")  # the rest come in pairs
