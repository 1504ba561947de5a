"""Write a URDF element by element: :class:`Writer` and the number formats of the file."""

from __future__ import annotations

import xml.etree.ElementTree as ET

from rearimpact.model.body_segments import Body


def fmt(*values: float) -> str:
    """Format numbers for the URDF: 5 decimals for lengths, no negative zero."""
    return " ".join(f"{v + 0.0:.5f}".replace("-0.00000", "0.00000") for v in values)


def fmt_inertia(value: float) -> str:
    """Format a moment of inertia with 6 significant digits [kg m^2]."""
    return f"{value:.5e}"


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
        ET.SubElement(
            inertial,
            "inertia",
            ixx=fmt_inertia(ixx),
            ixy="0",
            ixz="0",
            iyy=fmt_inertia(iyy),
            iyz="0",
            izz=fmt_inertia(izz),
        )
        return link

    @staticmethod
    def visual(
        link: ET.Element,
        shape: str,
        size: dict[str, str],
        xyz: tuple[float, ...],
        colour: str,
        rpy: str = "0 0 0",
    ) -> None:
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

    def joint(
        self,
        name: str,
        kind: str,
        parent: str,
        child: str,
        xyz: tuple[float, ...],
        limits: tuple[float, float] | None = None,
        note: str = "",
    ) -> None:
        """Append a joint; revolute joints get the y axis and a limit element [rad]."""
        if note:
            self.comment(note)
        joint = ET.SubElement(self.robot, "joint", name=name, type=kind)
        ET.SubElement(joint, "parent", link=parent)
        ET.SubElement(joint, "child", link=child)
        ET.SubElement(joint, "origin", xyz=fmt(*xyz), rpy="0 0 0")
        if kind == "revolute":
            ET.SubElement(joint, "axis", xyz="0 1 0")
            ET.SubElement(
                joint,
                "limit",
                lower=fmt(limits[0]),
                upper=fmt(limits[1]),
                effort="1000",
                velocity="100",
            )

    def text(self) -> str:
        """Return the document as text."""
        ET.indent(self.robot, space="  ")
        return '<?xml version="1.0"?>\n' + ET.tostring(self.robot, encoding="unicode") + "\n"
