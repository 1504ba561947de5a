"""Hand-made body kinematics for evaluating one force element outside a simulation."""

import numpy as np

from rearimpact.forces.base import BodyKinematics


def kin_for(positions, linear=None, angular=None, rotations=None, joint_ids=(3,)):
    """Kinematics at t = 0 of the slots ``joint_ids``: origins at ``positions`` [m], linear
    velocities ``linear`` [m/s] and angular ``angular`` [rad/s] (default zero), rotations
    ``rotations`` (default identity)."""
    positions = np.atleast_2d(np.asarray(positions, dtype=float))
    n = len(positions)
    zeros = np.zeros((n, 3))
    return BodyKinematics(
        t=0.0,
        q=np.zeros(0),
        v=np.zeros(0),
        joint_ids=np.array(joint_ids),
        rotation=np.tile(np.eye(3), (n, 1, 1)) if rotations is None else np.asarray(rotations),
        position=positions,
        linear=zeros if linear is None else np.atleast_2d(np.asarray(linear, dtype=float)),
        angular=zeros if angular is None else np.atleast_2d(np.asarray(angular, dtype=float)),
    )


def generalised(q, v):
    """Kinematics of the generalised state alone, ``q`` and ``v``, with no body slots (for
    joint elements)."""
    none = np.zeros((0, 3))
    return BodyKinematics(0.0, q, v, np.zeros(0, dtype=int), np.zeros((0, 3, 3)), none, none, none)
