"""Small inline models shared by the tests (URDF strings written to temporary files)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rearimpact.pulses.pulse import Pulse

LINK = """
  <link name="{name}">
    <inertial>
      <origin xyz="{com}" rpy="0 0 0"/>
      <mass value="{mass}"/>
      <inertia ixx="{ixx}" iyy="{iyy}" izz="{izz}" ixy="{ixy}" ixz="{ixz}" iyz="{iyz}"/>
    </inertial>{extra}
  </link>"""

JOINT = """
  <joint name="{name}" type="{type}">
    <parent link="{parent}"/>
    <child link="{child}"/>
    <origin xyz="{xyz}" rpy="0 0 0"/>
    <axis xyz="{axis}"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>"""


def link(name, mass=1.0, com="0 0 0", ixx=0.01, iyy=0.01, izz=0.01, extra="", ixy=0, ixz=0, iyz=0):
    return LINK.format(
        name=name,
        mass=mass,
        com=com,
        ixx=ixx,
        iyy=iyy,
        izz=izz,
        ixy=ixy,
        ixz=ixz,
        iyz=iyz,
        extra=extra,
    )


def joint(name, parent, child, type="revolute", xyz="0 0 0", axis="0 1 0"):
    return JOINT.format(name=name, parent=parent, child=child, type=type, xyz=xyz, axis=axis)


def write_urdf(tmp_path: Path, body: str, name: str = "test") -> Path:
    path = tmp_path / f"{name}.urdf"
    path.write_text(f'<?xml version="1.0"?>\n<robot name="{name}">{body}\n</robot>\n')
    return path


@dataclass(frozen=True)
class ConstantPulse(Pulse):
    """A constant vehicle acceleration for ``0 <= t <= length`` (test stand-in)."""

    value: float = 0.0
    length: float = 1.0
    shape = "constant"

    @property
    def duration(self) -> float:
        return self.length

    @property
    def delta_v(self) -> float:
        return self.value * self.length

    @property
    def peak(self) -> float:
        return self.value

    def acceleration(self, t: float) -> float:
        return self.value if 0.0 <= t <= self.length else 0.0

    def acceleration_array(self, t):
        return self.value * ((t >= 0) & (t <= self.length))

    def velocity(self, t):
        return self.value * np.clip(t, 0.0, self.length)

    def displacement(self, t):
        tt = np.clip(t, 0.0, self.length)
        return 0.5 * self.value * tt * tt + self.value * tt * np.maximum(t - self.length, 0.0)
