"""Turn an integrated trajectory into a :class:`~rearimpact.results.result.Result`.

For each sample the right-hand side is evaluated once more to get the accelerations (and,
from the same evaluation, the element channels and stored energies). One RNEA per sample
gives the section loads (:mod:`rearimpact.engine.section_forces`) and, on the way, every joint
frame's placement, spatial velocity and acceleration, copied in one piece from Pinocchio's
storage. Joint-centre and mass-centre kinematics and the kinetic and potential energies
are then computed for all samples at once with numpy.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from rearimpact.analysis.injury import criteria_channels
from rearimpact.analysis.sagittal import standard_channels
from rearimpact.engine.dynamics import OccupantDynamics
from rearimpact.engine.integrators import Trajectory
from rearimpact.engine.section_forces import SectionForces
from rearimpact.model.roles import Roles
from rearimpact.results.result import Result


def _point_kinematics(rotation, position, velocity, acceleration, offset):
    """Classical kinematics of body-fixed points from joint-frame spatial quantities.

    Args:
        rotation: (n, nb, 3, 3) B1 <- joint frame.
        position: (n, nb, 3) joint origins [m].
        velocity: (n, nb, 6) local spatial velocity (linear, angular).
        acceleration: (n, nb, 6) local spatial acceleration.
        offset: (nb, 3) point in each joint frame [m].

    Returns:
        B1 position [m], velocity [m/s] and classical acceleration [m/s^2] of the points.
    """
    vo, w = velocity[..., :3], velocity[..., 3:]
    ao, alpha = acceleration[..., :3], acceleration[..., 3:]
    c = np.broadcast_to(offset, vo.shape)
    v_local = vo + np.cross(w, c)
    a_local = ao + np.cross(alpha, c) + np.cross(w, v_local)
    to_world = lambda x: np.einsum("tbij,tbj->tbi", rotation, x)  # noqa: E731
    return position + to_world(c), to_world(v_local), to_world(a_local)


def record(
    dynamics: OccupantDynamics,
    trajectory: Trajectory,
    link_of_joint: dict[int, str],
    metadata: dict,
    progress: Callable[[float], None] | None = None,
) -> Result:
    """Build the result of a run.

    Args:
        dynamics: the ODE that produced the trajectory.
        trajectory: sampled states.
        link_of_joint: link name carried by each moving joint (1 .. njoints-1).
        metadata: facts to store with the result; its ``"roles"``
            (:meth:`~rearimpact.model.roles.Roles.to_json`) say which joints the section
            loads are taken at and which links the standard channels follow.
        progress: called with the fraction of samples recorded, now and then.
    """
    model, data = dynamics.model, dynamics.data
    n, nb = len(trajectory.time), model.njoints - 1
    acc = np.empty((n, model.nv))
    placements = np.empty((n, nb + 1, 12))
    velocity = np.empty((n, nb + 1, 6))
    acceleration = np.empty((n, nb + 1, 6))
    stored = np.empty((n, len(dynamics.elements)))
    element_rows = np.empty((n, len(dynamics.channel_names)))
    sections = SectionForces(model, names=Roles.from_metadata(metadata).joints)
    loads = np.empty((n, len(sections), 6))
    every = max(n // 100, 1)
    for k, (t, q, v, memory, state) in enumerate(zip(
        trajectory.time, trajectory.q, trajectory.v, trajectory.memory, trajectory.state,
        strict=True,
    )):
        acc[k] = dynamics.evaluate(t, q, v, memory, state)[0]
        dynamics.record(memory, element_rows[k], stored[k])
        loads[k] = sections.evaluate(model, data, q, v, acc[k], dynamics.fext)
        placements[k] = dynamics.placements
        velocity[k] = dynamics.velocities
        acceleration[k] = dynamics.accelerations
        if progress is not None and k % every == 0:
            progress(k / n)
    if progress is not None:
        progress(1.0)
    rotation = placements[:, 1:, :9].reshape(n, nb, 3, 3).transpose(0, 1, 3, 2)
    position = placements[:, 1:, 9:]
    velocity, acceleration = velocity[:, 1:], acceleration[:, 1:]
    zero = np.zeros((nb, 3))
    levers = np.array([model.inertias[b + 1].lever for b in range(nb)])
    masses = np.array([model.inertias[b + 1].mass for b in range(nb)])
    spatial = np.array([model.inertias[b + 1].matrix() for b in range(nb)])
    joint_pva = _point_kinematics(rotation, position, velocity, acceleration, zero)
    com_pva = _point_kinematics(rotation, position, velocity, acceleration, levers)
    kinetic = 0.5 * np.einsum("tbi,bij,tbj->t", velocity, spatial, velocity)
    potential = -np.einsum("b,tbi,i->t", masses, com_pva[0], dynamics.gravity)
    pulse = dynamics.pulse
    t = trajectory.time
    sled = np.column_stack([np.broadcast_to(f(t), (n,)) for f in (
        pulse.displacement, pulse.velocity, pulse.acceleration_array)]).astype(float)
    element_work = trajectory.work[:, :-1]
    elastic = stored - stored[0]
    dissipated = -element_work - elastic
    pulse_work = trajectory.work[:, -1]
    mechanical = kinetic + potential - kinetic[0] - potential[0]
    energy = {
        "kinetic": kinetic,
        "potential": potential,
        "elastic": stored.sum(axis=1),
        "dissipated": dissipated.sum(axis=1),
        "pulse_work": pulse_work,
        "residual": mechanical + elastic.sum(axis=1) + dissipated.sum(axis=1) - pulse_work,
    }
    element_channels = dict(zip(dynamics.channel_names, np.ascontiguousarray(element_rows.T),
                                strict=True))
    for i, element in enumerate(dynamics.elements):
        element_channels[f"{element.name}_dissipated_J"] = dissipated[:, i]
    element_channels.update(sections.channels(loads))
    body_names = np.array([link_of_joint[b + 1] for b in range(nb)])
    result = Result(
        time=trajectory.time,
        q=trajectory.q,
        v=trajectory.v,
        a=acc,
        body_names=body_names,
        joint_names=np.array(list(model.names)[1:]),
        joint_position=joint_pva[0],
        joint_velocity=joint_pva[1],
        joint_acceleration=joint_pva[2],
        com_position=com_pva[0],
        com_velocity=com_pva[1],
        com_acceleration=com_pva[2],
        body_rotation=np.ascontiguousarray(rotation),
        sled=sled,
        channels=element_channels,
        energy=energy,
        metadata=metadata,
    )
    result.channels.update(standard_channels(result))
    result.channels.update(criteria_channels(result))
    return result
