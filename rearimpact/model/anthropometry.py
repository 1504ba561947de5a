"""Generate a 15-link occupant URDF from body dimensions and de Leva's segment data.

:class:`Anthropometry` holds what defines one occupant: the de Leva (1996) table of its
sex, its stature, mass, sitting height and buttock-knee length, and two geometry factors
(lengthwise and breadth) applied to the assumed dimensions of the 50th-percentile male
(contact-sphere radii, joint depths, girths). :func:`urdf_text` writes the URDF; the
output is deterministic, and :data:`REFERENCE` gives ``urdf/occupant_50m.urdf`` byte for
byte (``python urdf/make_occupant_50m.py``). Scaled occupants: :mod:`rearimpact.model.scaling`.

Segment data: de Leva P (1996), "Adjustments to Zatsiorsky-Seluyanov's segment inertia
parameters", J Biomech 29:1223-1230, Table 4; mass fractions, CM positions and radii as
transcribed in BMClab/BMC ``data/BSPmale_ZdeLeva.txt`` and ``BSPfemale_ZdeLeva.txt``.
Frames and the zero posture follow ``urdf/README.md``: x forward, y left, z up, seated
upright.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass

from rearimpact.exceptions import ModelError

Segment = tuple[float, float, float, tuple[float, float, float]]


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


MALE = SegmentTable("male", 1.741, {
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
}, 0.2429, "male (young athletes; reference stature\n  1.741 m, body mass 73.0 kg)")

# Female lengths (de Leva Table 4, reference stature 1.735 m) are not in the BMC files;
# they were transcribed from the paper's table by hand (unconfirmed). Check: the three
# trunk lengths sum to de Leva's whole-trunk SUPR-MIDH length, 0.5293 m.
FEMALE = SegmentTable("female", 1.735, {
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
}, 0.2437, "female (young athletes; reference\n  stature 1.735 m, body mass 61.9 kg; "
   "lengths transcribed by hand, unconfirmed)")

TABLES = {"male": MALE, "female": FEMALE}
AXIAL = ("head_neck", "upper_trunk", "middle_trunk", "lower_trunk")  # the rest come in pairs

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

HEADER = """
  {file} - {title}, 15 rigid links.
  GENERATED by {generator}; edit the script, not this file.

  Totals: mass {mass:.3f} kg ({mass_source}), stature {stature:.3f} m,
  erect sitting height {sitting:.3f} m (seat plane z = {z_seat:.4f} m to vertex).

  Source: de Leva P (1996) Adjustments to Zatsiorsky-Seluyanov's segment inertia
  parameters. J Biomech 29:1223-1230, Table 4, {table}. {lengths}; mass
  fractions normalised to sum to one (they already do to 4 decimals) and multiplied by
  {mass:.1f} kg; radii of gyration as de Leva's fractions of the scaled lengths.
{extra}
  Conventions (see urdf/README.md):
  - frames: origin at the proximal joint centre (pelvis: H-point = hip-joint midpoint),
    x forward, y left, z up in the zero posture; all joint origins rpy = 0 0 0.
  - zero posture = nominal seated posture: trunk, neck, head upright; thighs horizontal
    forward; shanks vertical down; feet horizontal forward; upper arms hanging down;
    forearms horizontal forward.
  - joints: spherical (lumbar, thoracic, lower_neck, upper_neck, shoulders, hips) and
    revolute about +y (elbows, knees, ankles). A positive revolute angle rotates the child
    right-handedly about +y: knee flexion, elbow extension, ankle plantarflexion.
  - inertias about the CM, principal along link axes; transverse radius about y, the
    longitudinal radius about the long axis (z for vertical links, x for thigh, forearm,
    foot), the sagittal radius about the remaining axis.
  - collisions are named contact spheres only; visuals are primitives.

  Trunk split: de Leva upper trunk (suprasternale-xiphoid) -> chest, middle trunk
  (xiphoid-omphalion) -> mid_torso, lower trunk (omphalion-hip joint midpoint) -> pelvis.
  Joint levels above the H-point: lumbar at the omphalion level {z_omph:.4f} m, thoracic at
  the xiphoid level {z_xyph:.4f} m, lower_neck (C7/T1) at {z_c7:.4f} m (vertex minus de Leva's
  vertex-cervicale length), upper_neck (occipital condyles) at {z_oc:.4f} m
  ({oc:.3f} m below the vertex, assumed). The vertex height {z_vertex:.4f} m makes the
  straight-legged stature {stature:.3f} m with an ankle joint 0.039 x stature above the sole.
  Fore-aft (assumed): lumbar and thoracic joints {x_spine:.3f} m, neck joints {x_neck:.3f} m,
  trunk CMs {x_cm:.3f} m from the H-point.

  Seatback plane: the back surfaces of the torso spheres (back_pelvis, back_lower_*,
  back_upper, shoulder_blade_*) all lie in the vertical plane x = {x_back:.4f} m (behind
  the H-point): buttock-knee length {buttock_knee:.3f} m ({buttock_knee_source}) minus thigh
  length minus {knee_front:.3f} m from the knee joint to the front of the knee. The buttock and
  rear thigh spheres rest on the seat plane z = {z_seat:.4f} m, chosen so that the erect
  sitting height is the {sitting_source} {sitting:.3f} m. Sphere radii follow segment girths (stated
  per sphere below).
"""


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
    generator: str = "rearimpact.model.anthropometry"
    mass_source: str = ""
    sitting_source: str = ""
    buttock_knee_source: str = ""
    extra: str = ""

    def __post_init__(self) -> None:
        if self.sex not in TABLES:
            raise ModelError(f"{self.name}: sex {self.sex!r}; allowed: {', '.join(TABLES)}")
        for key in ("mass", "stature", "sitting_height", "buttock_knee_length",
                    "length_factor", "breadth"):
            value = getattr(self, key)
            if not (math.isfinite(value) and value > 0.0):
                raise ModelError(
                    f"{self.name}: {key} = {value!r} would give zero or negative lengths or "
                    "masses; it must be a finite number > 0"
                )
        if not self.sitting_height < self.stature:
            raise ModelError(
                f"{self.name}: sitting_height = {self.sitting_height} m must be less than "
                f"stature = {self.stature} m"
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
    sex="male", mass=78.2, stature=1.753, sitting_height=0.884, buttock_knee_length=0.616,
    generator="make_occupant_50m.py (same folder)",
    mass_source="Hybrid III 50th male 78.2 kg",
    sitting_source="Hybrid III",
    buttock_knee_source="ANSUR 50th male, unconfirmed",
)


def num(value: float) -> str:
    """Format a dimension for a note: at most 4 decimals, trailing zeros dropped [m]."""
    return f"{value:.4f}".rstrip("0").rstrip(".")


def fmt(*values: float) -> str:
    """Format numbers for the URDF: 5 decimals for lengths, no negative zero."""
    return " ".join(f"{v + 0.0:.5f}".replace("-0.00000", "0.00000") for v in values)


def fmt_inertia(value: float) -> str:
    """Format a moment of inertia with 6 significant digits [kg m^2]."""
    return f"{value:.5e}"


@dataclass(frozen=True)
class Body:
    """One link's inertial data in its own frame [kg, m, kg m^2]."""

    mass: float
    cm: tuple[float, float, float]
    inertia: tuple[float, float, float]


class _Segments:
    """de Leva segment lengths, masses and inertias for one :class:`Anthropometry`."""

    def __init__(self, a: Anthropometry) -> None:
        self.a = a
        self.data = a.table.segments
        self.total_fraction = sum(
            self.data[s][0] * (1 if s in AXIAL else 2) for s in self.data
        )

    def length(self, segment: str) -> float:
        """Return the de Leva segment length scaled to the stature [m]."""
        return self.data[segment][1] * self.a.scale

    def cm(self, segment: str) -> float:
        """Return the CM position from the first endpoint as a fraction of length [-]."""
        return self.data[segment][2]

    def mass(self, segment: str) -> float:
        """Return the segment mass [kg]; de Leva's fractions are normalised to sum to one."""
        return self.a.mass * self.data[segment][0] / self.total_fraction

    def principal_inertia(self, segment: str, long_axis: str) -> tuple[float, float, float]:
        """Return (ixx, iyy, izz) about the CM [kg m^2] with the long axis along x or z.

        The transverse radius is about the mediolateral y axis; the sagittal radius is
        about the remaining axis (x for a vertical segment, z for one lying along x).
        """
        m = self.mass(segment)
        r_sag, r_trans, r_long = (r * self.length(segment) for r in self.data[segment][3])
        if long_axis == "z":
            return m * r_sag**2, m * r_trans**2, m * r_long**2
        return m * r_long**2, m * r_trans**2, m * r_sag**2

    def forearm_with_hand(self) -> Body:
        """Merge the hand into the forearm: combined CM and parallel-axis inertia along x."""
        m_f, m_h = self.mass("forearm"), self.mass("hand")
        x_f = self.cm("forearm") * self.length("forearm")
        x_h = self.length("forearm") + self.cm("hand") * self.length("hand")
        m = m_f + m_h
        x = (m_f * x_f + m_h * x_h) / m
        i_f = self.principal_inertia("forearm", "x")
        i_h = self.principal_inertia("hand", "x")
        shift = m_f * (x_f - x) ** 2 + m_h * (x_h - x) ** 2
        return Body(m, (x, 0.0, 0.0), (i_f[0] + i_h[0], i_f[1] + i_h[1] + shift,
                                       i_f[2] + i_h[2] + shift))

    def neck_radius(self) -> float:
        """Radius of the neck cylinder [m]."""
        return self.a.across(NECK_CIRCUMFERENCE) / (2.0 * math.pi)

    def head_and_neck(self) -> tuple[Body, Body, float]:
        """Split de Leva's head (which includes the neck) into head and neck links.

        The neck is a uniform cylinder of tissue between C7/T1 and the occipital condyles;
        the head is the rest, so that the two together keep de Leva's mass, CM height and
        moments of inertia. The split is done along the vertical axis.

        Returns:
            (head, neck, neck length [m]); CMs in the head / neck link frames.

        Raises:
            ModelError: the neck would be as heavy as the head or longer than it allows.
        """
        a = self.a
        vertex_above_oc = a.lengthwise(VERTEX_ABOVE_OC)
        radius = self.neck_radius()
        neck_length = a.table.vert_cerv * a.scale - vertex_above_oc
        m_hn = self.mass("head_neck")
        m_n = TISSUE_DENSITY * math.pi * radius**2 * neck_length
        m_h = m_hn - m_n
        if neck_length <= 0.0 or m_h <= 0.0:
            raise ModelError(
                f"{a.name}: neck length {neck_length:.4f} m and head mass {m_h:.3f} kg "
                "(head and neck minus the neck cylinder) must both be > 0; check stature, "
                "mass and the length factor"
            )
        z_hn = vertex_above_oc - self.cm("head_neck") * self.length("head_neck")
        z_n = -neck_length / 2.0
        z_h = (m_hn * z_hn - m_n * z_n) / m_h
        i_hn = self.principal_inertia("head_neck", "z")
        i_n_axial = 0.5 * m_n * radius**2
        i_n_trans = m_n * (3.0 * radius**2 + neck_length**2) / 12.0
        shift = m_n * (z_n - z_hn) ** 2 + m_h * (z_h - z_hn) ** 2
        head = Body(m_h, (a.across(HEAD_CM_FORWARD), 0.0, z_h),
                    (i_hn[0] - i_n_trans - shift, i_hn[1] - i_n_trans - shift,
                     i_hn[2] - i_n_axial))
        neck = Body(m_n, (0.0, 0.0, neck_length / 2.0), (i_n_trans, i_n_trans, i_n_axial))
        return head, neck, neck_length

    def layout(self) -> dict[str, float]:
        """Return the heights and depths of the seated zero posture [m], H-point at 0."""
        a = self.a
        z_omph = self.length("lower_trunk")
        z_xyph = z_omph + self.length("middle_trunk")
        z_supr = z_xyph + self.length("upper_trunk")
        z_vertex = a.stature - self.length("thigh") - self.length("shank") - a.ankle_height
        z_c7 = z_vertex - a.table.vert_cerv * a.scale
        x_back = -(a.buttock_knee_length - self.length("thigh")
                   - a.across(KNEE_FRONT_AHEAD_OF_KJC))
        return {
            "z_omph": z_omph, "z_xyph": z_xyph, "z_supr": z_supr, "z_c7": z_c7,
            "z_oc": z_vertex - a.lengthwise(VERTEX_ABOVE_OC), "z_vertex": z_vertex,
            "z_seat": z_vertex - a.sitting_height, "x_back": x_back,
            "z_shoulder": z_supr - a.lengthwise(SHOULDER_BELOW_SUPR),
        }


COLOURS = {
    "skin": "0.87 0.72 0.60 1",
    "shirt": "0.25 0.40 0.65 1",
    "trousers": "0.22 0.22 0.28 1",
    "shoe": "0.10 0.10 0.10 1",
}


class Writer:
    """Build the URDF element tree link by link."""

    def __init__(self, name: str, header: str) -> None:
        self.robot = ET.Element("robot", name=name)
        self.robot.append(ET.Comment(header))

    def comment(self, text: str) -> None:
        """Append a comment at robot level."""
        self.robot.append(ET.Comment(f" {text} "))

    def link(self, name: str, body: Body, note: str) -> ET.Element:
        """Append a link with its inertial block; return it for geometry."""
        link = ET.SubElement(self.robot, "link", name=name)
        link.append(ET.Comment(f" {note} "))
        inertial = ET.SubElement(link, "inertial")
        ET.SubElement(inertial, "origin", xyz=fmt(*body.cm), rpy="0 0 0")
        ET.SubElement(inertial, "mass", value=f"{body.mass:.5f}")
        ixx, iyy, izz = body.inertia
        ET.SubElement(inertial, "inertia", ixx=fmt_inertia(ixx), ixy="0", ixz="0",
                      iyy=fmt_inertia(iyy), iyz="0", izz=fmt_inertia(izz))
        return link

    @staticmethod
    def visual(link: ET.Element, shape: str, size: dict[str, str], xyz: tuple[float, ...],
               colour: str, rpy: str = "0 0 0") -> None:
        """Append a visual primitive (box, cylinder, sphere) with an inline colour."""
        visual = ET.SubElement(link, "visual")
        ET.SubElement(visual, "origin", xyz=fmt(*xyz), rpy=rpy)
        geometry = ET.SubElement(visual, "geometry")
        ET.SubElement(geometry, shape, **size)
        material = ET.SubElement(visual, "material", name=colour)
        ET.SubElement(material, "color", rgba=COLOURS[colour])

    @staticmethod
    def note(link: ET.Element, text: str) -> None:
        """Append a comment inside a link."""
        link.append(ET.Comment(f" {text} "))

    @staticmethod
    def sphere(link: ET.Element, name: str, xyz: tuple[float, ...], radius: float) -> None:
        """Append a named collision sphere (a contact primitive)."""
        collision = ET.SubElement(link, "collision", name=name)
        ET.SubElement(collision, "origin", xyz=fmt(*xyz), rpy="0 0 0")
        geometry = ET.SubElement(collision, "geometry")
        ET.SubElement(geometry, "sphere", radius=fmt(radius))

    def joint(self, name: str, kind: str, parent: str, child: str, xyz: tuple[float, ...],
              limits: tuple[float, float] | None = None, note: str = "") -> None:
        """Append a joint; revolute joints get the y axis and a limit element [rad]."""
        if note:
            self.comment(note)
        joint = ET.SubElement(self.robot, "joint", name=name, type=kind)
        ET.SubElement(joint, "parent", link=parent)
        ET.SubElement(joint, "child", link=child)
        ET.SubElement(joint, "origin", xyz=fmt(*xyz), rpy="0 0 0")
        if kind == "revolute":
            ET.SubElement(joint, "axis", xyz="0 1 0")
            ET.SubElement(joint, "limit", lower=fmt(limits[0]), upper=fmt(limits[1]),
                          effort="1000", velocity="100")

    def text(self) -> str:
        """Return the document as text."""
        ET.indent(self.robot, space="  ")
        return '<?xml version="1.0"?>\n' + ET.tostring(self.robot, encoding="unicode") + "\n"


def urdf_text(a: Anthropometry) -> str:
    """Return the URDF text of the occupant ``a``.

    The links in URDF order: the trunk (pelvis, mid torso, chest), neck and head, then
    each side's arm and leg.

    Raises:
        ModelError: the dimensions give a non-physical model (see
            :meth:`_Segments.head_and_neck`).
    """
    s = _Segments(a)
    p = s.layout()
    head, neck, neck_length = s.head_and_neck()
    w = Writer(a.name, _header(a, p))
    _trunk(w, a, s, p)
    _neck_and_head(w, a, s, p, head, neck, neck_length)
    for side, sign in (("left", 1.0), ("right", -1.0)):
        _arm(w, a, s, p, side, sign)
        _leg(w, a, s, side, sign, p["z_seat"])
    return w.text()


def _header(a: Anthropometry, p: dict[str, float]) -> str:
    """Return the file's header comment: sources, measures and the seated layout."""
    L, W = a.lengthwise, a.across  # noqa: N806 (short names keep the geometry readable)
    return HEADER.format(
        file=f"{a.name}.urdf", title=a.title, generator=a.generator, mass=a.mass,
        mass_source=a.mass_source, stature=a.stature, sitting=a.sitting_height,
        table=a.table.description,
        lengths=f"Segment lengths scaled by {a.scale:.5f} = {a.stature:.3f}/{a.table.stature:.3f}",
        extra=a.extra, oc=L(VERTEX_ABOVE_OC), x_spine=W(X_LOWER_SPINE), x_neck=W(X_NECK),
        x_cm=W(X_TRUNK_CM), buttock_knee=a.buttock_knee_length,
        buttock_knee_source=a.buttock_knee_source, knee_front=W(KNEE_FRONT_AHEAD_OF_KJC),
        sitting_source=a.sitting_source, **p,
    )


def _trunk(w: Writer, a: Anthropometry, s: _Segments, p: dict[str, float]) -> None:
    """Append the pelvis, the lumbar joint, the mid torso, the thoracic joint and the chest."""
    L, W = a.lengthwise, a.across  # noqa: N806 (short names keep the geometry readable)
    x_spine, x_cm = W(X_LOWER_SPINE), W(X_TRUNK_CM)
    x_back, z_seat = p["x_back"], p["z_seat"]
    lt, mt, ut = (s.length(n) for n in ("lower_trunk", "middle_trunk", "upper_trunk"))
    pelvis = w.link("pelvis", Body(
        s.mass("lower_trunk"), (x_cm, 0.0, (1.0 - s.cm("lower_trunk")) * lt),
        s.principal_inertia("lower_trunk", "z")),
        "de Leva lower trunk (omphalion to hip joint midpoint); origin at the H-point")
    w.visual(pelvis, "box", {"size": fmt(W(0.23), W(0.34), lt - z_seat)},
             (x_back + W(0.115), 0.0, (lt + z_seat) / 2.0), "trousers")
    w.note(pelvis, f"buttocks: r {num(W(0.085))} m, one under each ischial tuberosity, "
           "resting on the seat")
    for side, y in (("left", W(0.07)), ("right", -W(0.07))):
        w.sphere(pelvis, f"buttock_{side}", (-W(0.04), y, z_seat + W(0.085)), W(0.085))
    w.note(pelvis, f"sacrum: r {num(W(0.07))} m, tangent to the seatback plane")
    w.sphere(pelvis, "back_pelvis", (x_back + W(0.07), 0.0, L(0.11)), W(0.07))

    w.joint("lumbar", "spherical", "pelvis", "mid_torso", (x_spine, 0.0, lt),
            note="lumbar: lower trunk to middle trunk at the omphalion level")
    x_local = x_back - x_spine
    mid = w.link("mid_torso", Body(
        s.mass("middle_trunk"), (x_cm - x_spine, 0.0, (1.0 - s.cm("middle_trunk")) * mt),
        s.principal_inertia("middle_trunk", "z")),
        "de Leva middle trunk (xiphoid to omphalion); origin at the lumbar joint")
    w.visual(mid, "box", {"size": fmt(W(0.22), W(0.30), mt)},
             (x_local + W(0.11), 0.0, mt / 2.0), "shirt")
    w.note(mid, f"lumbar back: r {num(W(0.06))} m pair over the paraspinal muscles, tangent "
           "to the plane")
    for side, y in (("left", W(0.05)), ("right", -W(0.05))):
        w.sphere(mid, f"back_lower_{side}", (x_local + W(0.06), y, L(0.10)), W(0.06))

    w.joint("thoracic", "spherical", "mid_torso", "chest", (0.0, 0.0, mt),
            note="thoracic: middle trunk to upper trunk at the xiphoid level")
    chest_height = p["z_c7"] - p["z_xyph"]
    chest = w.link("chest", Body(
        s.mass("upper_trunk"), (x_cm - x_spine, 0.0, (1.0 - s.cm("upper_trunk")) * ut),
        s.principal_inertia("upper_trunk", "z")),
        "de Leva upper trunk (suprasternale to xiphoid), with the shoulders; origin at "
        "the thoracic joint; it reaches up to C7/T1")
    w.visual(chest, "box", {"size": fmt(W(0.24), W(0.36), chest_height)},
             (x_local + W(0.12), 0.0, chest_height / 2.0), "shirt")
    w.note(chest, f"mid back r {num(W(0.07))} m at the xiphoid level, shoulder blades r "
           f"{num(W(0.06))} m centred {num(L(0.05))} m below the shoulder joints; all tangent "
           "to the seatback plane")
    w.sphere(chest, "back_upper", (x_local + W(0.07), 0.0, L(0.02)), W(0.07))
    z_blade = p["z_shoulder"] - p["z_xyph"] - L(0.05)
    for side, y in (("left", W(0.09)), ("right", -W(0.09))):
        w.sphere(chest, f"shoulder_blade_{side}", (x_local + W(0.06), y, z_blade), W(0.06))


def _neck_and_head(w: Writer, a: Anthropometry, s: _Segments, p: dict[str, float],
                   head: Body, neck: Body, neck_length: float) -> None:
    """Append the lower neck joint, the neck, the upper neck joint and the head."""
    L, W = a.lengthwise, a.across  # noqa: N806 (short names keep the geometry readable)
    x_spine, x_neck = W(X_LOWER_SPINE), W(X_NECK)
    vertex_above_oc, head_back = L(VERTEX_ABOVE_OC), W(OC_TO_HEAD_BACK)
    chest_height = p["z_c7"] - p["z_xyph"]
    w.joint("lower_neck", "spherical", "chest", "neck", (x_neck - x_spine, 0.0, chest_height),
            note="lower_neck: C7/T1, de Leva vertex-cervicale length below the vertex")
    neck_link = w.link("neck", neck, (
        f"neck: uniform cylinder r {s.neck_radius():.4f} m (circumference "
        f"{num(W(NECK_CIRCUMFERENCE))} m), length {neck_length:.4f} m, density "
        f"{TISSUE_DENSITY:.0f} kg/m^3, taken out of de Leva's head, which includes the neck"))
    w.visual(neck_link, "cylinder", {"radius": fmt(W(0.05)), "length": fmt(neck_length)},
             (0.0, 0.0, neck_length / 2.0), "skin")

    w.joint("upper_neck", "spherical", "neck", "head", (0.0, 0.0, neck_length),
            note=f"upper_neck: occipital condyles, {num(vertex_above_oc)} m below the vertex")
    head_link = w.link("head", head, (
        "de Leva head minus the neck: head and neck together keep de Leva's mass, CM "
        "height and inertia (parallel-axis theorem along z); the head CM is put "
        f"{num(W(HEAD_CM_FORWARD))} m ahead of the condyles"))
    w.visual(head_link, "sphere", {"radius": fmt(W(0.095))},
             (W(0.01), 0.0, vertex_above_oc - W(0.095)), "skin")
    w.note(head_link, f"back of the head (headrest contact): occiput r {num(W(0.08))} m (head "
           f"breadth about {num(W(0.155))} m), upper back of the skull r {num(W(0.07))} m; "
           f"rearmost at {num(head_back)} m behind the condyles")
    w.sphere(head_link, "head_back", (W(0.08) - head_back, 0.0, L(0.03)), W(0.08))
    w.sphere(head_link, "head_back_upper",
             (W(0.07) - head_back, 0.0, min(L(0.075), vertex_above_oc - W(0.07))), W(0.07))


def _arm(w: Writer, a: Anthropometry, s: _Segments, p: dict[str, float], side: str,
         sign: float) -> None:
    """Append one side's shoulder, upper arm, elbow and forearm (hand merged in)."""
    L, W = a.lengthwise, a.across  # noqa: N806 (short names keep the geometry readable)
    x_spine = W(X_LOWER_SPINE)
    ua, fa = s.length("upper_arm"), s.length("forearm")
    forearm = s.forearm_with_hand()
    w.joint(f"shoulder_{side}", "spherical", "chest", f"upper_arm_{side}",
            (W(X_SHOULDER) - x_spine, sign * W(SHOULDER_HALF_WIDTH),
             p["z_shoulder"] - p["z_xyph"]),
            note=f"shoulder_{side}: {num(L(SHOULDER_BELOW_SUPR))} m below the "
                 f"suprasternale level, {num(W(SHOULDER_HALF_WIDTH))} m from the midline")
    arm = w.link(f"upper_arm_{side}", Body(
        s.mass("upper_arm"), (0.0, 0.0, -s.cm("upper_arm") * ua),
        s.principal_inertia("upper_arm", "z")),
        "de Leva upper arm (shoulder to elbow joint centre), hanging down")
    w.visual(arm, "cylinder", {"radius": fmt(W(0.045)), "length": fmt(ua)},
             (0.0, 0.0, -ua / 2.0), "shirt")
    w.note(arm, f"elbow: r {num(W(0.04))} m (elbow circumference about {num(W(0.27))} m)")
    w.sphere(arm, f"elbow_{side}", (-W(0.005), 0.0, -ua), W(0.04))

    w.joint(f"elbow_{side}", "revolute", f"upper_arm_{side}", f"forearm_{side}",
            (0.0, 0.0, -ua), limits=(-math.radians(143.0 - 90.0), math.pi / 2.0),
            note=f"elbow_{side}: zero = 90 deg flexion; limits from 143 deg flexion "
                 "(Boone and Azen) to full extension")
    arm = w.link(f"forearm_{side}", forearm,
                 "de Leva forearm with the hand merged in (combined CM, parallel-axis "
                 "inertia); horizontal forward")
    w.visual(arm, "cylinder", {"radius": fmt(W(0.035)), "length": fmt(fa)},
             (fa / 2.0, 0.0, 0.0), "shirt", rpy=f"0 {math.pi / 2:.5f} 0")
    w.visual(arm, "box", {"size": fmt(L(0.18), W(0.035), W(0.09))},
             (fa + L(0.09), 0.0, 0.0), "skin")


def _leg(w: Writer, a: Anthropometry, s: _Segments, side: str, sign: float,
         z_seat: float) -> None:
    """Append one side's hip, thigh, knee, shank, ankle and foot."""
    L, W = a.lengthwise, a.across  # noqa: N806 (short names keep the geometry readable)
    th, sh = s.length("thigh"), s.length("shank")
    ankle_height, heel_behind = a.ankle_height, HEEL_BEHIND_ANKLE * a.scale
    w.joint(f"hip_{side}", "spherical", "pelvis", f"thigh_{side}",
            (0.0, sign * W(HIP_HALF_WIDTH), 0.0), note=f"hip_{side}: hip joint centre")
    leg = w.link(f"thigh_{side}", Body(
        s.mass("thigh"), (s.cm("thigh") * th, 0.0, 0.0), s.principal_inertia("thigh", "x")),
        "de Leva thigh (hip to knee joint centre), horizontal forward")
    w.visual(leg, "cylinder", {"radius": fmt(W(0.075)), "length": fmt(th)},
             (th / 2.0, 0.0, 0.0), "trousers", rpy=f"0 {math.pi / 2:.5f} 0")
    w.note(leg, f"under the thigh: r {num(W(0.07))} m near the buttock (on the seat), r "
           f"{num(W(0.055))} m near the knee (thigh girth tapers)")
    w.sphere(leg, f"thigh_{side}_rear", (L(0.15), 0.0, z_seat + W(0.07)), W(0.07))
    w.sphere(leg, f"thigh_{side}_front", (L(0.33), 0.0, max(0.0, z_seat + W(0.055))),
             W(0.055))

    w.joint(f"knee_{side}", "revolute", f"thigh_{side}", f"shank_{side}", (th, 0.0, 0.0),
            limits=(-math.pi / 2.0 - 0.13, 2.4 - math.pi / 2.0),
            note=f"knee_{side}: zero = 90 deg flexion; limits from 0.13 rad hyperextension "
                 "to 2.4 rad flexion (3dpredictsim passive-moment limits)")
    leg = w.link(f"shank_{side}", Body(
        s.mass("shank"), (0.0, 0.0, -s.cm("shank") * sh), s.principal_inertia("shank", "z")),
        "de Leva shank (knee to ankle joint centre), vertical down")
    w.visual(leg, "cylinder", {"radius": fmt(W(0.05)), "length": fmt(sh)},
             (0.0, 0.0, -sh / 2.0), "trousers")
    w.note(leg, f"calf: r {num(W(0.05))} m behind the tibia, below the knee")
    w.sphere(leg, f"calf_{side}", (-W(0.025), 0.0, -L(0.12)), W(0.05))

    w.joint(f"ankle_{side}", "revolute", f"shank_{side}", f"foot_{side}", (0.0, 0.0, -sh),
            limits=(-math.radians(20.0), math.radians(50.0)),
            note=f"ankle_{side}: zero = neutral; 20 deg dorsiflexion to 50 deg "
                 "plantarflexion (AAOS)")
    foot_length = s.length("foot")
    foot = w.link(f"foot_{side}", Body(
        s.mass("foot"),
        (s.cm("foot") * foot_length - heel_behind, 0.0, -ankle_height / 2.0),
        s.principal_inertia("foot", "x")),
        f"de Leva foot (heel to toe tip), horizontal forward; sole {ankle_height:.4f} m "
        f"below the ankle joint, heel {heel_behind:.4f} m behind it")
    w.visual(foot, "box", {"size": fmt(foot_length, W(0.09), ankle_height)},
             (foot_length / 2.0 - heel_behind, 0.0, -ankle_height / 2.0), "shoe")
    w.note(foot, f"heel r {num(W(0.03))} m and ball of the foot r {num(W(0.025))} m, "
           "resting on the sole plane")
    w.sphere(foot, f"heel_{side}", (W(0.03) - heel_behind, 0.0, W(0.03) - ankle_height),
             W(0.03))
    w.sphere(foot, f"toe_{side}", (L(0.16), 0.0, W(0.025) - ankle_height), W(0.025))
