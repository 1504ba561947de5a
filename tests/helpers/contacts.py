"""A sphere on a floor plane: the plane contact that the contact tests load by hand.

The plane is z = 0 with normal +z, 1 m x 1 m; the sphere, radius 0.1 m, sits at the origin
of body joint 3.
"""

import dataclasses

import numpy as np

from rearimpact.forces.contact_law import SEAT_PAN
from rearimpact.forces.plane_contact import PlaneContact
from rearimpact.model.plane import Plane

SPRING = dataclasses.replace(SEAT_PAN, c=0.0, mu=0.0)
FLOOR = Plane(origin=(0, 0, 0), normal=(0, 0, 1), u_axis=(1, 0, 0), half_u=0.5, half_v=0.5)


def contact(law=SPRING, plane=FLOOR, center=(0.0, 0.0, 0.0), radius=0.1):
    element = PlaneContact("pan", plane, law, [3], [center], [radius], ["pelvis"])
    element.bind({3: 0})
    return element


def moment_about(out, origin):
    """Resultant moment [N·m] of a contribution's point forces about ``origin``."""
    return np.cross(out.points - np.asarray(origin), out.forces).sum(axis=0)
