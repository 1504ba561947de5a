"""The plane-contact kernels: spheres on finite planes, the law per pair, the channels.

:func:`contact_kernel` places each plane in B1 (fixed, or carried by its body), finds each
sphere's edge-faded penetration ``y = w·x`` and its gradient, forms each pair's ``Y`` (the
smooth maximum of its spheres' ``y``, :data:`SMOOTH_MAX_POWER`), applies the contact law
(:mod:`rearimpact.forces.contact_law`) and adds the forces (and their reactions on an
attached plane's body) to the wrench; :func:`contact_channels` reduces its output to each
plane's channels and stored energy. What the element does with them:
:class:`~rearimpact.forces.plane_contact.PlaneContact`.
"""

from __future__ import annotations

import numpy as np

from rearimpact.forces.base import add_point_force, clip, helper_kernel, kernel, point_velocity
from rearimpact.forces.contact_law import friction_law, normal_law
from rearimpact.forces.contact_layout import (
    AXIS_U,
    AXIS_V,
    FRAME_COLUMNS,
    HALF_U,
    HALF_V,
    NORMAL,
    ORIGIN,
    PAIR_BRISTLE_ENERGY,
    PAIR_DAMPING,
    PAIR_END,
    PAIR_ENERGY,
    PAIR_FIRST,
    PAIR_FORCE,
    PAIR_FRICTION,
    PAIR_FRICTION_LOSS,
    PAIR_HYSTERESIS,
    PAIR_NORMAL,
    PAIR_PLANE,
    PAIR_PLANE_VELOCITY,
    PAIR_POINT,
    PAIR_RATE,
    PAIR_SHARE,
    PAIR_SLOT,
    PAIR_VELOCITY,
    PAIR_Y,
    SPHERE_CENTRE,
    SPHERE_FORCE,
    SPHERE_GRADIENT,
    SPHERE_PLANE_VELOCITY,
    SPHERE_POINT,
    SPHERE_RATE,
    SPHERE_SHARE,
    SPHERE_VELOCITY,
    SPHERE_WEIGHT,
    SPHERE_X,
    SPHERE_Y,
    TAPER,
)

_STILL = np.zeros(3)
SMOOTH_MAX_POWER = 16.0
"""Exponent ``p`` of the segment's smooth maximum ``Y = (Σ y_i^p)^(1/p)`` [-]."""


@helper_kernel
def _place_plane(
    rotation: np.ndarray, position: np.ndarray, plane: np.ndarray, slot: int, frame: np.ndarray
) -> None:
    """Write a packed plane's origin [m], normal, u and v in B1 into ``frame`` (12,).

    A fixed plane (``slot < 0``) is copied as it is; an attached one is carried by the
    placement of its body's slot, ``x_B1 = o + R·x`` for the origin and ``R·x`` for axes.
    """
    if slot < 0:
        for i in range(FRAME_COLUMNS):
            frame[i] = plane[i]
        return
    for a in range(4):
        for i in range(3):
            x = (
                rotation[slot, i, 0] * plane[3 * a]
                + rotation[slot, i, 1] * plane[3 * a + 1]
                + rotation[slot, i, 2] * plane[3 * a + 2]
            )
            frame[3 * a + i] = position[slot, i] + x if a == 0 else x


@helper_kernel
def _edge_fade(margin: float, taper: float) -> tuple[float, float]:
    """Return the edge factor ``g`` [-] and ``dg/d(margin)`` [1/m] of one in-plane axis.

    ``g = smoothstep(clip(margin / taper, 0, 1))``; with ``taper = 0`` a hard cut (1 on or
    inside the border, 0 outside, no gradient).
    """
    if taper == 0.0:
        return (1.0 if margin >= 0.0 else 0.0), 0.0
    s = clip(margin / taper, 0.0, 1.0)
    return s * s * (3.0 - 2.0 * s), 6.0 * s * (1.0 - s) / taper


@helper_kernel
def _sphere_on_plane(
    rotation: np.ndarray,
    position: np.ndarray,
    linear: np.ndarray,
    angular: np.ndarray,
    slot: int,
    plane_slot: int,
    sphere: np.ndarray,
    plane: np.ndarray,
    frame: np.ndarray,
    row: np.ndarray,
) -> None:
    """Write one sphere's scratch row (:data:`SPHERE_COLUMNS`).

    The sphere's penetration ``x = max(r - h, 0)`` (``h`` its centre's height above the
    plane) faded by the edge weight ``w`` to ``y = w·x``, the gradient of ``y`` with
    respect to the centre ``-w·n + x·∇w``, and ``dy/dt``, the gradient dotted with the
    centre's velocity relative to the plane body's point there.

    Args:
        rotation: (n, 3, 3) :attr:`BodyKinematics.rotation`.
        position: (n, 3) :attr:`BodyKinematics.position` [m].
        linear: (n, 3) :attr:`BodyKinematics.linear` [m/s].
        angular: (n, 3) :attr:`BodyKinematics.angular` [rad/s].
        slot: the sphere's body slot.
        plane_slot: the plane's body slot, -1 for a fixed plane.
        sphere: (4,) centre in the body joint frame [m] and radius [m].
        plane: (27,) the packed plane (:data:`PLANE_COLUMNS`).
        frame: (12,) the plane placed in B1 (:data:`FRAME_COLUMNS`).
        row: (23,) output.
    """
    radius = sphere[3]
    for i in range(3):
        row[SPHERE_CENTRE + i] = position[slot, i] + (
            rotation[slot, i, 0] * sphere[0]
            + rotation[slot, i, 1] * sphere[1]
            + rotation[slot, i, 2] * sphere[2]
        )
    rel0 = row[SPHERE_CENTRE] - frame[ORIGIN]
    rel1 = row[SPHERE_CENTRE + 1] - frame[ORIGIN + 1]
    rel2 = row[SPHERE_CENTRE + 2] - frame[ORIGIN + 2]
    a_u = rel0 * frame[AXIS_U] + rel1 * frame[AXIS_U + 1] + rel2 * frame[AXIS_U + 2]
    a_v = rel0 * frame[AXIS_V] + rel1 * frame[AXIS_V + 1] + rel2 * frame[AXIS_V + 2]
    gu, dgu = _edge_fade(plane[HALF_U] - abs(a_u), plane[TAPER])
    gv, dgv = _edge_fade(plane[HALF_V] - abs(a_v), plane[TAPER])
    weight = gu * gv
    x = 0.0
    if weight > 0.0:
        x = clip(
            radius - (rel0 * frame[NORMAL] + rel1 * frame[NORMAL + 1] + rel2 * frame[NORMAL + 2]),
            0.0,
            np.inf,
        )
    row[SPHERE_Y], row[SPHERE_X], row[SPHERE_WEIGHT] = weight * x, x, weight
    du = -np.sign(a_u) * dgu * gv * x
    dv = -np.sign(a_v) * dgv * gu * x
    nw = weight if x > 0.0 else 0.0
    for i in range(3):
        row[SPHERE_GRADIENT + i] = (
            -nw * frame[NORMAL + i] + du * frame[AXIS_U + i] + dv * frame[AXIS_V + i]
        )
        row[SPHERE_POINT + i] = row[SPHERE_CENTRE + i] - (radius - 0.5 * x) * frame[NORMAL + i]
    centre = row[SPHERE_CENTRE : SPHERE_CENTRE + 3]
    point_velocity(
        linear, angular, position, slot, centre, row[SPHERE_VELOCITY : SPHERE_VELOCITY + 3]
    )
    plane_velocity = row[SPHERE_PLANE_VELOCITY : SPHERE_PLANE_VELOCITY + 3]
    if plane_slot >= 0:
        point_velocity(linear, angular, position, plane_slot, centre, plane_velocity)
    else:
        plane_velocity[0] = plane_velocity[1] = plane_velocity[2] = 0.0
    g, v = SPHERE_GRADIENT, SPHERE_VELOCITY
    row[SPHERE_RATE] = (
        row[g] * (row[v] - plane_velocity[0])
        + row[g + 1] * (row[v + 1] - plane_velocity[1])
        + row[g + 2] * (row[v + 2] - plane_velocity[2])
    )


@helper_kernel
def _smooth_max(spheres: np.ndarray) -> float:
    """Return ``Y = (Σ y_i^p)^(1/p)`` [m] and write each share ``∂Y/∂y_i``.

    ``p`` is :data:`SMOOTH_MAX_POWER`; one sphere gives ``Y = y`` and share 1 (0 while it
    does not penetrate). The shares go to column :data:`SPHERE_SHARE`.
    """
    top = 0.0
    for i in range(len(spheres)):
        top = clip(top, spheres[i, SPHERE_Y], np.inf)
    if top == 0.0:
        for i in range(len(spheres)):
            spheres[i, SPHERE_SHARE] = 0.0
        return 0.0
    total = 0.0
    for i in range(len(spheres)):
        total += (spheres[i, SPHERE_Y] / top) ** SMOOTH_MAX_POWER
    y = top * total ** (1.0 / SMOOTH_MAX_POWER)
    for i in range(len(spheres)):
        spheres[i, SPHERE_SHARE] = (spheres[i, SPHERE_Y] / y) ** (SMOOTH_MAX_POWER - 1.0)
    return y


@helper_kernel
def _add_with_reaction(
    wrench: np.ndarray,
    slot: int,
    plane_slot: int,
    position: np.ndarray,
    point: np.ndarray,
    force: np.ndarray,
) -> None:
    """Add ``force`` [N] at ``point`` [m] to ``slot``, its reaction to an attached plane's.

    The reaction ``-force`` goes to ``plane_slot`` if it is >= 0; ``force`` is left as
    given.
    """
    add_point_force(wrench, slot, position, point, force)
    if plane_slot >= 0:
        force[0], force[1], force[2] = -force[0], -force[1], -force[2]
        add_point_force(wrench, plane_slot, position, point, force)
        force[0], force[1], force[2] = -force[0], -force[1], -force[2]


@kernel
def contact_kernel(
    rotation: np.ndarray,
    position: np.ndarray,
    linear: np.ndarray,
    angular: np.ndarray,
    pairs: np.ndarray,
    geometry: np.ndarray,
    planes: np.ndarray,
    plane_slots: np.ndarray,
    frames: np.ndarray,
    memory: np.ndarray,
    state: np.ndarray,
    spheres: np.ndarray,
    out: np.ndarray,
    wrench: np.ndarray,
    power: np.ndarray,
    dissipation: np.ndarray,
    rate: np.ndarray,
) -> None:
    """Evaluate the contact law of every sphere or segment on its plane.

    A pair is one sphere (the law per sphere) or the spheres of one segment (the law per
    segment), see :class:`~rearimpact.forces.plane_contact.PlaneContact`.

    Args:
        rotation: (n, 3, 3) :attr:`BodyKinematics.rotation`.
        position: (n, 3) :attr:`BodyKinematics.position` [m].
        linear: (n, 3) :attr:`BodyKinematics.linear` [m/s].
        angular: (n, 3) :attr:`BodyKinematics.angular` [rad/s].
        pairs: (g, 4) body slot, plane row, first and one-past-last sphere of each pair
            (:data:`PAIR_SLOT` ... :data:`PAIR_END`).
        geometry: (k, 4) sphere centre in its body joint frame [m] and radius [m].
        planes: (P, 27) packed planes (:data:`PLANE_COLUMNS`), SI units.
        plane_slots: (P,) body slot each plane is attached to, -1 for a fixed plane.
        frames: (P, 12) scratch: the planes placed in B1 (:data:`FRAME_COLUMNS`).
        memory: (g,) maximum penetration ``Smax`` of the last accepted step [m].
        state: (g, 4) friction states of each pair (:data:`STATE_COLUMNS`).
        spheres: (k, 23) per-sphere output (:data:`SPHERE_COLUMNS`), overwritten.
        out: (g, 24) per-pair output (:data:`PAIR_COLUMNS`), overwritten.
        wrench: (n, 6) per-slot B1 wrench about the joint-frame origin; the contact
            forces are added (and their reactions on attached planes' bodies).
        power: (P,) power of each plane's forces on both bodies [W], overwritten.
        dissipation: (P, 3) power each plane's law dissipates [W] in hysteresis, damping
            and friction (:data:`DISSIPATION_TERMS`), overwritten.
        rate: (g, 4) rates of ``state``, overwritten.
    """
    for p in range(len(power)):
        power[p] = dissipation[p, 0] = dissipation[p, 1] = dissipation[p, 2] = 0.0
        _place_plane(rotation, position, planes[p], plane_slots[p], frames[p])
    for j in range(len(pairs)):
        body, p = pairs[j, PAIR_SLOT], pairs[j, PAIR_PLANE]
        first, last = pairs[j, PAIR_FIRST], pairs[j, PAIR_END]
        plane, frame, plane_slot, row = planes[p], frames[p], plane_slots[p], out[j]
        for i in range(first, last):
            _sphere_on_plane(
                rotation,
                position,
                linear,
                angular,
                body,
                plane_slot,
                geometry[i],
                plane,
                frame,
                spheres[i],
            )
        y = _smooth_max(spheres[first:last])
        y_rate = share = p0 = p1 = p2 = 0.0
        for i in range(first, last):
            a = spheres[i, SPHERE_SHARE] * spheres[i, SPHERE_WEIGHT]
            y_rate += spheres[i, SPHERE_SHARE] * spheres[i, SPHERE_RATE]
            share += a
            p0 += a * spheres[i, SPHERE_POINT]
            p1 += a * spheres[i, SPHERE_POINT + 1]
            p2 += a * spheres[i, SPHERE_POINT + 2]
        if share > 0.0:
            row[PAIR_POINT], row[PAIR_POINT + 1], row[PAIR_POINT + 2] = (
                p0 / share,
                p1 / share,
                p2 / share,
            )
        else:
            for a in range(3):
                row[PAIR_POINT + a] = spheres[last - 1, SPHERE_POINT + a]
        fn = normal_law(plane, y, y_rate, memory[j], row)
        row[PAIR_Y], row[PAIR_SHARE], row[PAIR_NORMAL], row[PAIR_RATE] = (
            y,
            share,
            share * fn,
            y_rate,
        )
        row[PAIR_FORCE] = row[PAIR_FORCE + 1] = row[PAIR_FORCE + 2] = 0.0
        for i in range(first, last):
            sphere = spheres[i]
            f = -fn * sphere[SPHERE_SHARE]
            for a in range(3):
                sphere[SPHERE_FORCE + a] = f * sphere[SPHERE_GRADIENT + a]
                row[PAIR_FORCE + a] += sphere[SPHERE_FORCE + a]
            _add_with_reaction(
                wrench,
                body,
                plane_slot,
                position,
                sphere[SPHERE_CENTRE : SPHERE_CENTRE + 3],
                sphere[SPHERE_FORCE : SPHERE_FORCE + 3],
            )
            v, w, force = SPHERE_VELOCITY, SPHERE_PLANE_VELOCITY, SPHERE_FORCE
            power[p] += (
                sphere[force] * (sphere[v] - sphere[w])
                + sphere[force + 1] * (sphere[v + 1] - sphere[w + 1])
                + sphere[force + 2] * (sphere[v + 2] - sphere[w + 2])
            )
        point = row[PAIR_POINT : PAIR_POINT + 3]
        body_velocity = row[PAIR_VELOCITY : PAIR_VELOCITY + 3]
        plane_velocity = row[PAIR_PLANE_VELOCITY : PAIR_PLANE_VELOCITY + 3]
        point_velocity(linear, angular, position, body, point, body_velocity)
        if plane_slot >= 0:
            point_velocity(linear, angular, position, plane_slot, point, plane_velocity)
        else:
            plane_velocity[0] = plane_velocity[1] = plane_velocity[2] = 0.0
        d0 = body_velocity[0] - plane_velocity[0]
        d1 = body_velocity[1] - plane_velocity[1]
        d2 = body_velocity[2] - plane_velocity[2]
        vn = -(d0 * frame[NORMAL] + d1 * frame[NORMAL + 1] + d2 * frame[NORMAL + 2])
        friction_law(
            plane,
            share * fn,
            d0 + vn * frame[NORMAL],
            d1 + vn * frame[NORMAL + 1],
            d2 + vn * frame[NORMAL + 2],
            frame,
            angular[plane_slot] if plane_slot >= 0 else _STILL,
            state[j],
            rate[j],
            row,
        )
        friction = row[PAIR_FRICTION : PAIR_FRICTION + 3]
        _add_with_reaction(wrench, body, plane_slot, position, point, friction)
        for a in range(3):
            row[PAIR_FORCE + a] += friction[a]
        power[p] += friction[0] * d0 + friction[1] * d1 + friction[2] * d2
        dissipation[p, 0] += row[PAIR_HYSTERESIS]
        dissipation[p, 1] += row[PAIR_DAMPING]
        dissipation[p, 2] += row[PAIR_FRICTION_LOSS]


@kernel
def contact_channels(
    out: np.ndarray,
    ranges: np.ndarray,
    located: np.ndarray,
    channels: np.ndarray,
    stored: np.ndarray,
) -> None:
    """Reduce :func:`contact_kernel`'s output to each plane's channels and stored energy.

    Args:
        out: (g, 24) per-pair output (:data:`PAIR_COLUMNS`).
        ranges: (P, 2) first and one-past-last pair of each plane.
        located: (P,) whether a plane's channels go on with its pairs' contact points and
            forces (the law per segment).
        channels: per plane, ``resultant [N], summed normal [N], max Y [m]`` then the
            force magnitude of each of its pairs (spheres or segments) [N], then if
            ``located`` each pair's contact point [m] and force [N] in B1 (3 each);
            overwritten.
        stored: (P,) stored energy of each plane [J]; overwritten.
    """
    c = 0
    for p in range(len(ranges)):
        f0 = f1 = f2 = normal = energy = 0.0
        deepest = 0.0
        for j in range(ranges[p, 0], ranges[p, 1]):
            f0 += out[j, PAIR_FORCE]
            f1 += out[j, PAIR_FORCE + 1]
            f2 += out[j, PAIR_FORCE + 2]
            normal += out[j, PAIR_NORMAL]
            deepest = clip(deepest, out[j, PAIR_Y], np.inf)
            energy += out[j, PAIR_ENERGY] + out[j, PAIR_BRISTLE_ENERGY]
        channels[c] = np.sqrt(f0 * f0 + f1 * f1 + f2 * f2)
        channels[c + 1] = normal
        channels[c + 2] = deepest
        c += 3
        for j in range(ranges[p, 0], ranges[p, 1]):
            channels[c] = np.sqrt(
                out[j, PAIR_FORCE] ** 2 + out[j, PAIR_FORCE + 1] ** 2 + out[j, PAIR_FORCE + 2] ** 2
            )
            c += 1
        if located[p]:
            for j in range(ranges[p, 0], ranges[p, 1]):
                for i in range(3):
                    channels[c + i] = out[j, PAIR_POINT + i]
                    channels[c + 3 + i] = out[j, PAIR_FORCE + i]
                c += 6
        stored[p] = energy
