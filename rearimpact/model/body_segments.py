"""de Leva segment lengths, masses and inertias of one occupant, and its seated layout.

:class:`BodySegments` scales de Leva's table (:mod:`rearimpact.model.segment_tables`) to an
:class:`~rearimpact.model.anthropometry.Anthropometry`: each segment's length, mass and
principal inertia, the hand merged into the forearm, de Leva's head split into head and
neck, and the heights and depths of the seated zero posture. Frames and the zero posture
follow ``urdf/README.md``: x forward, y left, z up, seated upright.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from rearimpact.exceptions import ModelError
from rearimpact.model.anthropometry import (
    HEAD_CM_FORWARD,
    KNEE_FRONT_AHEAD_OF_KJC,
    NECK_CIRCUMFERENCE,
    SHOULDER_BELOW_SUPR,
    TISSUE_DENSITY,
    VERTEX_ABOVE_OC,
    Anthropometry,
)
from rearimpact.model.segment_tables import AXIAL


@dataclass(frozen=True)
class Body:
    """One link's inertial data in its own frame [kg, m, kg m^2]."""

    mass: float
    cm: tuple[float, float, float]
    inertia: tuple[float, float, float]


class BodySegments:
    """de Leva segment lengths, masses and inertias for one :class:`Anthropometry`."""

    def __init__(self, a: Anthropometry) -> None:
        self.a = a
        self.data = a.table.segments
        self.total_fraction = sum(self.data[s][0] * (1 if s in AXIAL else 2) for s in self.data)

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
        return Body(
            m, (x, 0.0, 0.0), (i_f[0] + i_h[0], i_f[1] + i_h[1] + shift, i_f[2] + i_h[2] + shift)
        )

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
        head = Body(
            m_h,
            (a.across(HEAD_CM_FORWARD), 0.0, z_h),
            (i_hn[0] - i_n_trans - shift, i_hn[1] - i_n_trans - shift, i_hn[2] - i_n_axial),
        )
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
        x_back = -(a.buttock_knee_length - self.length("thigh") - a.across(KNEE_FRONT_AHEAD_OF_KJC))
        return {
            "z_omph": z_omph,
            "z_xyph": z_xyph,
            "z_supr": z_supr,
            "z_c7": z_c7,
            "z_oc": z_vertex - a.lengthwise(VERTEX_ABOVE_OC),
            "z_vertex": z_vertex,
            "z_seat": z_vertex - a.sitting_height,
            "x_back": x_back,
            "z_shoulder": z_supr - a.lengthwise(SHOULDER_BELOW_SUPR),
        }
