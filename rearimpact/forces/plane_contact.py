"""Contact of body-fixed spheres with a finite plane (Huang 1998, Eqs 1-7).

The plane is fixed in the vehicle frame B1 or attached to a body of the multibody model
(a seatback on its recliner joint); see :class:`PlaneContact`.

Each contacting segment carries one or more spheres. A sphere whose centre lies at
height ``h`` above the plane penetrates it by ``x = r - h``, faded near the plane's edges
to ``y = w·x``. The law acts on a pair's penetration ``Y``: per sphere ``Y = y``, or,
Huang's reading (the scenario default), per segment-plane pair with ``Y`` a smooth
maximum of its spheres' ``y``; see :class:`PlaneContact` and :data:`LAW_PER`. Every
force is the gradient of the stored energy along the unloading curve, so an elastic law
stores exactly what it is given. The normal force follows Huang's hysteretic law,
loading on Eq 4 and unloading on Eq 5 with ``K2`` from Eq 7 (``Xp`` the pair's ``Y``):

* loading: ``Fn = K0·Xp`` for ``Xp <= S``, ``K0·Xp + K1·(Xp - S)²`` beyond;
* unloading: ``Fn = H·K0·Xp`` for ``Xp <= S``, ``H·K0·Xp + K2·(Xp - S)³`` beyond, with
  ``H = 1 - E`` and ``K2 = [(1 - H)·K0·Smax + K1·(Smax - S)²] / (Smax - S)³``.

The paper prints the bracket as ``(S - Xp)``, a sign typo: only ``(Xp - S)`` makes the
unloading curve meet the loading curve at ``Xp = Smax``, which is what Eq 7 is built for
(``K0·Smax + K1·(Smax - S)²`` on both). Loading adds the damping force ``c·dY/dt`` of
Eq 1, built up over the first ``damping_depth`` of penetration (see :class:`ContactLaw`);
Coulomb friction ``mu·N`` opposite the sliding velocity (Eq 2, with sticking; see
:class:`ContactLaw`) acts at the pair's contact point, which with the normal forces on
the spheres is the paper's force at the mass centre plus the moment ``r × Fs`` of Eq 3.
The law books what it dissipates from its own terms (hysteresis, damping, friction; see
:class:`PlaneContact`), which the run's energy account checks against the work done.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from rearimpact.checks import Span, check_fields
from rearimpact.exceptions import ScenarioError
from rearimpact.forces.base import (
    BodyKinematics,
    ChannelPattern,
    Contribution,
    ElementGroup,
    ForceElement,
    add_point_force,
    clip,
    helper_kernel,
    kernel,
    point_velocity,
)
from rearimpact.model.plane import Plane

DEFAULT_CONTACT_DAMPING = 200.0  # [N·s/m]
_TINY = 1e-300
_STILL = np.zeros(3)


POSITIVE = dict(lo=0.0, lo_open=True)
LAW_SPANS = {
    "K0": Span(**POSITIVE, unit="N/m"),
    "K1": Span(0.0, unit="N/m²"),
    "S": Span(**POSITIVE, unit="m"),
    "E": Span(0.0, 1.0, hi_open=True),
    "mu": Span(0.0),
    "c": Span(0.0, unit="N·s/m"),
    "v_switch": Span(**POSITIVE, unit="m/s"),
    "slip_distance": Span(**POSITIVE, unit="m"),
    "damping_depth": Span(**POSITIVE, unit="m"),
    "thickness": Span(**POSITIVE, unit="m", inf_ok=True),
    "frame_stiffness": Span(0.0, unit="N/m"),
}
"""Allowed values of each :class:`ContactLaw` field."""


@dataclass(frozen=True)
class ContactLaw:
    """Parameters of the hysteretic sphere-plane contact law (Huang 1998, Table 2).

    Loading versus unloading is decided by the sign of the approach speed ``Δvn = dY/dt``
    as in the paper, but blended to avoid chattering at rest: the loading weight is
    ``w = clip(Δvn / v_switch, 0, 1)`` and
    ``Fn = F_unload + w·(F_load - F_unload + c·Δvn·min(Y / damping_depth, 1))``.
    The blend is one-sided (pure unloading for ``Δvn <= 0``) so that the element never
    returns more energy than :meth:`PlaneContact.stored_energy` holds: at rest a sphere
    sits on the unloading curve.

    Friction is Coulomb's ``mu·N`` (Eq 2, ``N`` the pair's normal force) with sticking,
    through a bristle load ``q`` [N] per pair (sphere or segment; a LuGre-type model
    without Stribeck effect) and the normal load ``N_f`` it is held by, which follows
    ``N`` with the time constant ``τ`` of :data:`LOAD_LAG`:
    ``F_t = -mu·q``, ``dN_f/dt = (N - N_f)/τ`` and
    ``dq/dt = (N_f·Δvt - |Δvt|·q)/δ + q·min(dN_f/dt, 0)/N_f``, ``δ`` the slip distance.
    In steady sliding ``q = N_f·Δvt/|Δvt|``, Coulomb's law; a sphere that stops sliding
    keeps its bristle load, a static friction force up to ``mu·N_f``, held by a presliding
    spring of stiffness ``mu·N_f/δ`` that stores ``½·mu·δ·|q|²/N_f``. A rising load adds
    unloaded bristles (``q`` unchanged, the deflection ``q/N_f`` falls); a falling load
    takes bristles away with their share (``q`` falls with ``N_f``). Both only dissipate:
    the law loses ``mu·|Δvt|·|q|²/N_f + ½·mu·δ·|q|²·|dN_f/dt|/N_f² >= 0``, so what it
    stores is what it was given less what it books. A stiffness ``mu·N/δ`` held at the
    current load instead (the earlier bristle ``s`` with ``F_t = -mu·N·s``) stores
    ``½·mu·δ·|s|²·ΔN`` without work when the load rises under a deflected bristle, up to
    0.5 J on a seatback: energy from nowhere. The lag ``τ`` (1 ms, an assumption) is what
    makes ``dN_f/dt`` known without the accelerations; friction follows the normal load
    within about 1 ms. The integrator advances ``q`` and ``N_f`` with the motion. The
    earlier regularisation
    ``-mu·Fn·Δvt/sqrt(|Δvt|² + v_slip²)`` behaves at rest like a damper of ``mu·Fn/v_slip``
    (45 kN·s/m on a foot carrying 700 N at 1 cm/s), far too stiff for a fixed step; with
    the bristle the rate ``|Δvt|/δ`` bounds the stiffness (1000 1/s at 2 m/s sliding).
    What the change did to the step-size convergence: ``docs/results.md`` (History).

    Attributes:
        K0: linear stiffness [N/m].
        K1: quadratic stiffness beyond ``S`` [N/m²].
        S: penetration where the nonlinear part starts [m].
        E: energy dissipation index [-]; the unloading ratio is ``H = 1 - E``.
        mu: Coulomb friction coefficient [-].
        c: damping while loading [N·s/m]. Not given by Huang; the default 200 N·s/m is
            about 10 % of critical for a 20 kg segment on ``K0`` (2·0.1·sqrt(48 570·20)),
            a calibration parameter.
        v_switch: approach speed over which unloading blends into loading [m/s]. The
            default 50 mm/s is narrow in displacement, not only in speed: a sphere
            reversing from penetration depth ``A`` at contact frequency ``ω`` (so
            deceleration ``ω²A``) spends only ``v_switch²/(2ω²A)`` of travel inside the
            band, 25 µm for ``A`` = 20 mm and ``ω`` = 50 rad/s (a 20 kg segment on
            ``K0``), against impact approach speeds of 1-5 m/s; so the loops of Eqs 4-5
            are met outside a sliver of each reversal. A band much narrower than the
            speed change of one integration step turns the switch into a step
            discontinuity that fixed-step integration samples differently at every step
            size.
        slip_distance: presliding displacement ``δ`` of the friction bristles [m]; the
            default 2 mm is an assumption (padding and clothing shear before the body
            slides), large enough to keep the bristle rate resolvable at a 0.4 ms step.
            Loads depend on it (``docs/results.md``, History); the shipped calibration
            was fitted with 2 mm.
        damping_depth: penetration over which the loading damping builds up linearly
            from zero to ``c·Δvn`` [m]. Eq 1 read literally puts the full ``c·Δvn`` on at
            first touch: a head meeting the headrest at 4 m/s takes 800 N at zero
            deformation, a force step that fixed-step integration places differently at
            every step size. A foam's viscous force grows with the contact area from
            zero, as in Hunt and Crossley's (1975) damping proportional to penetration;
            the default 5 mm (a quarter of the seat pan's ``S``) puts the ramp over
            1-5 ms of a 1-5 m/s approach, resolved by the 0.4 ms step. What it changed:
            ``docs/results.md`` (History).
        thickness: the padding's thickness over a frame [m]; ``inf`` (the default): no
            frame, Huang's law alone.
        frame_stiffness: stiffness of the frame behind the padding [N/m], an elastic
            ``frame_stiffness·(Y - thickness)`` added to both curves once the penetration
            exceeds ``thickness`` (stored ``½·frame_stiffness·(Y - thickness)²``): a head
            restraint's foam bottoming out on its frame and posts.
    """

    K0: float
    K1: float
    S: float
    E: float
    mu: float
    c: float = DEFAULT_CONTACT_DAMPING
    v_switch: float = 5e-2
    slip_distance: float = 2e-3
    damping_depth: float = 5e-3
    thickness: float = np.inf
    frame_stiffness: float = 0.0

    def __post_init__(self) -> None:
        check_fields(self, "contact law", LAW_SPANS)

    @property
    def H(self) -> float:  # noqa: N802
        """Ratio of unloading to loading force in the linear region, ``1 - E`` [-]."""
        return 1.0 - self.E


LAW_PER = ("sphere", "segment")
"""What one contact law acts on: each sphere, or each segment-plane pair (the spheres of
one segment together); see :class:`PlaneContact`."""

SEAT_PAN = ContactLaw(K0=48_570.0, K1=32_246_220.0, S=0.02, E=0.56, mu=0.65)
SEATBACK = ContactLaw(K0=48_570.0, K1=32_246_220.0, S=0.06, E=0.56, mu=0.65)


PLANE_COLUMNS = 27
"""Row layout of a packed plane, in the frame the plane is fixed in: :data:`ORIGIN` [m],
:data:`NORMAL`, :data:`AXIS_U`, :data:`AXIS_V` (3 each), :data:`HALF_U`, :data:`HALF_V`,
:data:`TAPER` [m], then the law from :data:`LAW_K0` to :data:`LAW_FRAME_STIFFNESS` (SI
units)."""
ORIGIN, NORMAL, AXIS_U, AXIS_V = 0, 3, 6, 9
"""First column of the plane's origin, normal and in-plane axes (3 each); also the layout
of a plane placed in B1 (:data:`FRAME_COLUMNS`)."""
HALF_U, HALF_V, TAPER = 12, 13, 14
LAW_K0, LAW_K1, LAW_S, LAW_H, LAW_ONE_MINUS_H, LAW_MU, LAW_C = 15, 16, 17, 18, 19, 20, 21
LAW_V_SWITCH, LAW_SLIP_DISTANCE, LAW_DAMPING_DEPTH = 22, 23, 24
LAW_THICKNESS, LAW_FRAME_STIFFNESS = 25, 26
"""Columns of the law (:class:`ContactLaw`; ``LAW_H`` its ``H = 1 - E``)."""
FRAME_COLUMNS = 12
"""Row layout of a plane placed in B1: :data:`ORIGIN` [m], :data:`NORMAL`, :data:`AXIS_U`,
:data:`AXIS_V` (3 each)."""
SPHERE_COLUMNS = 23
"""Row layout of a sphere's scratch output (the columns below, B1 vectors of 3)."""
SPHERE_Y, SPHERE_X, SPHERE_WEIGHT, SPHERE_GRADIENT = 0, 1, 2, 3
"""Faded penetration ``y = w·x`` [m], penetration ``x`` [m], edge weight ``w`` [-] and the
gradient of ``y`` with respect to the centre [-] (3)."""
SPHERE_CENTRE, SPHERE_POINT, SPHERE_VELOCITY, SPHERE_PLANE_VELOCITY = 6, 9, 12, 15
"""Centre [m], contact point [m], velocity of the sphere's body point at the centre and of
the plane body's point there [m/s] (3 each)."""
SPHERE_RATE, SPHERE_SHARE, SPHERE_FORCE = 18, 19, 20
"""``dy/dt`` [m/s], force share ``∂Y/∂y`` [-], force on the sphere's body at its centre
[N] (3)."""
PAIR_COLUMNS = 24
"""Row layout of a pair's (sphere's or segment's) output (the columns below)."""
PAIR_Y, PAIR_SHARE, PAIR_NORMAL, PAIR_ENERGY = 0, 1, 2, 3
"""``Y`` [m], normal share ``A = Σ s_i·w_i`` [-], normal force ``A·Fn`` [N] and the
unloading-curve energy ``V`` [J]."""
PAIR_FORCE, PAIR_POINT, PAIR_VELOCITY, PAIR_BRISTLE_ENERGY = 4, 7, 10, 13
"""Resultant force on the body [N], contact point [m], the body point's velocity [m/s]
(3 each, B1) and the friction bristles' elastic energy [J]."""
PAIR_PLANE_VELOCITY, PAIR_FRICTION = 14, 17
"""Velocity of the plane body's point at the contact point [m/s] (zero for a fixed plane)
and the friction force [N] (3 each, B1)."""
PAIR_HYSTERESIS, PAIR_RATE, PAIR_DAMPING, PAIR_FRICTION_LOSS = 20, 21, 22, 23
"""The hysteresis's dissipated power [W], ``dY/dt`` [m/s], the damping's and the
friction's dissipated power [W]."""
DISSIPATION_TERMS = ("hysteresis", "damping", "friction")
"""What a plane contact books its dissipated power in, term by term."""
STATE_COLUMNS = 4
"""Continuous states of a pair: the bristle load ``q`` [N] (3, B1, from
:data:`STATE_BRISTLE`) and the lagged normal force ``N_f`` [N] (:data:`STATE_LOAD`; see
:class:`ContactLaw`)."""
STATE_BRISTLE, STATE_LOAD = 0, 3
PAIR_SLOT, PAIR_PLANE, PAIR_FIRST, PAIR_END = 0, 1, 2, 3
"""Columns of a pair in the group's pair table: body slot, plane row, first and
one-past-last sphere."""
SMOOTH_MAX_POWER = 16.0
"""Exponent ``p`` of the segment's smooth maximum ``Y = (Σ y_i^p)^(1/p)`` [-]."""
LOAD_LAG = 1e-3
"""Time constant ``τ`` [s] over which the friction's normal load ``N_f`` follows ``N``."""


@helper_kernel
def _place_plane(rotation: np.ndarray, position: np.ndarray, plane: np.ndarray, slot: int,
                 frame: np.ndarray) -> None:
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
            x = (rotation[slot, i, 0] * plane[3 * a] + rotation[slot, i, 1] * plane[3 * a + 1]
                 + rotation[slot, i, 2] * plane[3 * a + 2])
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
def _sphere_on_plane(rotation: np.ndarray, position: np.ndarray, linear: np.ndarray,
                     angular: np.ndarray, slot: int, plane_slot: int, sphere: np.ndarray,
                     plane: np.ndarray, frame: np.ndarray, row: np.ndarray) -> None:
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
        row[SPHERE_CENTRE + i] = position[slot, i] + (rotation[slot, i, 0] * sphere[0]
                                                      + rotation[slot, i, 1] * sphere[1]
                                                      + rotation[slot, i, 2] * sphere[2])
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
        x = clip(radius - (rel0 * frame[NORMAL] + rel1 * frame[NORMAL + 1]
                           + rel2 * frame[NORMAL + 2]), 0.0, np.inf)
    row[SPHERE_Y], row[SPHERE_X], row[SPHERE_WEIGHT] = weight * x, x, weight
    du = -np.sign(a_u) * dgu * gv * x
    dv = -np.sign(a_v) * dgv * gu * x
    nw = weight if x > 0.0 else 0.0
    for i in range(3):
        row[SPHERE_GRADIENT + i] = (-nw * frame[NORMAL + i] + du * frame[AXIS_U + i]
                                    + dv * frame[AXIS_V + i])
        row[SPHERE_POINT + i] = row[SPHERE_CENTRE + i] - (radius - 0.5 * x) * frame[NORMAL + i]
    centre = row[SPHERE_CENTRE:SPHERE_CENTRE + 3]
    point_velocity(linear, angular, position, slot, centre,
                   row[SPHERE_VELOCITY:SPHERE_VELOCITY + 3])
    plane_velocity = row[SPHERE_PLANE_VELOCITY:SPHERE_PLANE_VELOCITY + 3]
    if plane_slot >= 0:
        point_velocity(linear, angular, position, plane_slot, centre, plane_velocity)
    else:
        plane_velocity[0] = plane_velocity[1] = plane_velocity[2] = 0.0
    g, v = SPHERE_GRADIENT, SPHERE_VELOCITY
    row[SPHERE_RATE] = (row[g] * (row[v] - plane_velocity[0])
                        + row[g + 1] * (row[v + 1] - plane_velocity[1])
                        + row[g + 2] * (row[v + 2] - plane_velocity[2]))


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
def _normal_law(plane: np.ndarray, y: float, rate: float, smax_memory: float,
                row: np.ndarray) -> float:
    """Return Huang's normal force ``Fn`` [N] on ``Y`` (Eqs 4-7, damping while loading).

    A law with a finite ``thickness`` adds its frame's elastic force to both curves.

    Writes ``V`` (:data:`PAIR_ENERGY`) of the pair's row, ``V = ∫0^Y F_unload(x; Smax) dx``
    with ``Smax = max(memory, Y)``, and the dissipated power ``Fn·dY/dt - dV/dt`` [W] in
    two parts: the hysteresis's (:data:`PAIR_HYSTERESIS`; the loading excess over the
    unloading curve and the fall of that curve as ``Smax`` grows) and the damping's
    (:data:`PAIR_DAMPING`).

    Args:
        plane: (27,) the packed plane and law (:data:`PLANE_COLUMNS`).
        y: the pair's penetration ``Y`` [m].
        rate: ``dY/dt`` [m/s].
        smax_memory: ``Smax`` of the last accepted step [m].
        row: (24,) the pair's output row.
    """
    k0, k1, s_lin, h, one_minus_h = (plane[LAW_K0], plane[LAW_K1], plane[LAW_S], plane[LAW_H],
                                     plane[LAW_ONE_MINUS_H])
    c, v_switch, depth = plane[LAW_C], plane[LAW_V_SWITCH], plane[LAW_DAMPING_DEPTH]
    smax = clip(smax_memory, y, np.inf)
    over = clip(y - s_lin, 0.0, np.inf)
    span = smax - s_lin
    rho = over / clip(span, _TINY, np.inf)
    cubic = (one_minus_h * k0 * smax + k1 * span * span) * rho**3
    load = k0 * y + k1 * over * over
    unload = h * k0 * y + cubic
    bottomed = clip(y - plane[LAW_THICKNESS], 0.0, np.inf)
    frame = plane[LAW_FRAME_STIFFNESS] * bottomed
    row[PAIR_ENERGY] = 0.5 * h * k0 * y * y + 0.25 * cubic * over + 0.5 * frame * bottomed
    w = clip(rate / v_switch, 0.0, 1.0)
    damping = c * rate * clip(y / depth, -np.inf, 1.0)
    fn = unload + w * (load - unload + damping) + frame
    hardening = 0.0
    if y >= smax_memory and over > 0.0:
        hardening = 0.25 * (one_minus_h * k0 * (3.0 * y - over) + k1 * over * over)
    row[PAIR_HYSTERESIS] = (w * (load - unload) + hardening) * rate
    row[PAIR_DAMPING] = w * damping * rate
    return fn


@helper_kernel
def _friction(plane: np.ndarray, normal: float, t0: float, t1: float, t2: float,
              frame: np.ndarray, turn: np.ndarray, state: np.ndarray,
              rate: np.ndarray, row: np.ndarray) -> None:
    """Write the friction force, its stored energy and its dissipated power.

    Coulomb's ``mu·N_f`` through the bristle load ``q`` (see :class:`ContactLaw`): force
    ``-mu·q`` (:data:`PAIR_FRICTION`), stored ``½·mu·δ·|q|²/N_f``
    (:data:`PAIR_BRISTLE_ENERGY`), dissipated power ``mu·|Δvt|·|q|²/N_f + ½·mu·δ·|q|²·
    |dN_f/dt|/N_f²`` (:data:`PAIR_FRICTION_LOSS`). ``q`` turns with a moving plane (the
    rate's ``-n·(dn/dt·q)``), so it stays in the plane: a bristle load with a normal part
    would do work the law does not book.

    Args:
        plane: (27,) the packed plane and law.
        normal: the pair's normal force ``N`` [N].
        t0: the tangential sliding velocity ``Δvt`` along B1 x [m/s].
        t1: ``Δvt`` along B1 y [m/s].
        t2: ``Δvt`` along B1 z [m/s].
        frame: (12,) the plane placed in B1.
        turn: (3,) the angular velocity of the plane's body [rad/s] (zero if fixed).
        state: (4,) ``q`` [N] and ``N_f`` [N] (:data:`STATE_COLUMNS`).
        rate: (4,) output, ``dq/dt`` [N/s] and ``dN_f/dt`` [N/s].
        row: (24,) the pair's output row.
    """
    mu, slip = plane[LAW_MU], plane[LAW_SLIP_DISTANCE]
    speed = np.sqrt(t0 * t0 + t1 * t1 + t2 * t2)
    q0, q1, q2 = state[STATE_BRISTLE], state[STATE_BRISTLE + 1], state[STATE_BRISTLE + 2]
    nf = state[STATE_LOAD]
    load_rate = (normal - nf) / LOAD_LAG
    rate[STATE_LOAD] = load_rate
    shrink = clip(load_rate, -np.inf, 0.0) / nf if nf > _TINY else 0.0
    n0, n1, n2 = frame[NORMAL], frame[NORMAL + 1], frame[NORMAL + 2]
    d0 = turn[1] * n2 - turn[2] * n1
    d1 = turn[2] * n0 - turn[0] * n2
    d2 = turn[0] * n1 - turn[1] * n0
    carried = d0 * q0 + d1 * q1 + d2 * q2
    rate[STATE_BRISTLE] = shrink * q0 + (nf * t0 - speed * q0) / slip - carried * n0
    rate[STATE_BRISTLE + 1] = shrink * q1 + (nf * t1 - speed * q1) / slip - carried * n1
    rate[STATE_BRISTLE + 2] = shrink * q2 + (nf * t2 - speed * q2) / slip - carried * n2
    q2sum = q0 * q0 + q1 * q1 + q2 * q2
    row[PAIR_FRICTION], row[PAIR_FRICTION + 1], row[PAIR_FRICTION + 2] = (-mu * q0, -mu * q1,
                                                                          -mu * q2)
    if nf > _TINY:
        row[PAIR_BRISTLE_ENERGY] = 0.5 * mu * slip * q2sum / nf
        row[PAIR_FRICTION_LOSS] = mu * q2sum * (speed + 0.5 * slip * abs(load_rate) / nf) / nf
    else:
        row[PAIR_BRISTLE_ENERGY] = row[PAIR_FRICTION_LOSS] = 0.0


@helper_kernel
def _add_with_reaction(wrench: np.ndarray, slot: int, plane_slot: int, position: np.ndarray,
                       point: np.ndarray, force: np.ndarray) -> None:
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
def _contact_kernel(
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
    segment), see :class:`PlaneContact`.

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
            _sphere_on_plane(rotation, position, linear, angular, body, plane_slot,
                             geometry[i], plane, frame, spheres[i])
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
            row[PAIR_POINT], row[PAIR_POINT + 1], row[PAIR_POINT + 2] = (p0 / share, p1 / share,
                                                                         p2 / share)
        else:
            for a in range(3):
                row[PAIR_POINT + a] = spheres[last - 1, SPHERE_POINT + a]
        fn = _normal_law(plane, y, y_rate, memory[j], row)
        row[PAIR_Y], row[PAIR_SHARE], row[PAIR_NORMAL], row[PAIR_RATE] = (y, share, share * fn,
                                                                          y_rate)
        row[PAIR_FORCE] = row[PAIR_FORCE + 1] = row[PAIR_FORCE + 2] = 0.0
        for i in range(first, last):
            sphere = spheres[i]
            f = -fn * sphere[SPHERE_SHARE]
            for a in range(3):
                sphere[SPHERE_FORCE + a] = f * sphere[SPHERE_GRADIENT + a]
                row[PAIR_FORCE + a] += sphere[SPHERE_FORCE + a]
            _add_with_reaction(wrench, body, plane_slot, position,
                               sphere[SPHERE_CENTRE:SPHERE_CENTRE + 3],
                               sphere[SPHERE_FORCE:SPHERE_FORCE + 3])
            v, w, force = SPHERE_VELOCITY, SPHERE_PLANE_VELOCITY, SPHERE_FORCE
            power[p] += (sphere[force] * (sphere[v] - sphere[w])
                         + sphere[force + 1] * (sphere[v + 1] - sphere[w + 1])
                         + sphere[force + 2] * (sphere[v + 2] - sphere[w + 2]))
        point = row[PAIR_POINT:PAIR_POINT + 3]
        body_velocity = row[PAIR_VELOCITY:PAIR_VELOCITY + 3]
        plane_velocity = row[PAIR_PLANE_VELOCITY:PAIR_PLANE_VELOCITY + 3]
        point_velocity(linear, angular, position, body, point, body_velocity)
        if plane_slot >= 0:
            point_velocity(linear, angular, position, plane_slot, point, plane_velocity)
        else:
            plane_velocity[0] = plane_velocity[1] = plane_velocity[2] = 0.0
        d0 = body_velocity[0] - plane_velocity[0]
        d1 = body_velocity[1] - plane_velocity[1]
        d2 = body_velocity[2] - plane_velocity[2]
        vn = -(d0 * frame[NORMAL] + d1 * frame[NORMAL + 1] + d2 * frame[NORMAL + 2])
        _friction(plane, share * fn, d0 + vn * frame[NORMAL], d1 + vn * frame[NORMAL + 1],
                  d2 + vn * frame[NORMAL + 2], frame,
                  angular[plane_slot] if plane_slot >= 0 else _STILL, state[j], rate[j], row)
        friction = row[PAIR_FRICTION:PAIR_FRICTION + 3]
        _add_with_reaction(wrench, body, plane_slot, position, point, friction)
        for a in range(3):
            row[PAIR_FORCE + a] += friction[a]
        power[p] += friction[0] * d0 + friction[1] * d1 + friction[2] * d2
        dissipation[p, 0] += row[PAIR_HYSTERESIS]
        dissipation[p, 1] += row[PAIR_DAMPING]
        dissipation[p, 2] += row[PAIR_FRICTION_LOSS]


@kernel
def _contact_channels(out: np.ndarray, ranges: np.ndarray, located: np.ndarray,
                      channels: np.ndarray, stored: np.ndarray) -> None:
    """Reduce :func:`_contact_kernel`'s output to each plane's channels and stored energy.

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
            channels[c] = np.sqrt(out[j, PAIR_FORCE] ** 2 + out[j, PAIR_FORCE + 1] ** 2
                                  + out[j, PAIR_FORCE + 2] ** 2)
            c += 1
        if located[p]:
            for j in range(ranges[p, 0], ranges[p, 1]):
                for i in range(3):
                    channels[c + i] = out[j, PAIR_POINT + i]
                    channels[c + 3 + i] = out[j, PAIR_FORCE + i]
                c += 6
        stored[p] = energy


class PlaneContactGroup(ElementGroup):
    """Consecutive :class:`PlaneContact` elements evaluated in one kernel call.

    The spheres of all planes are packed into one table, each element's in the order of its
    pairs (spheres or segments); the memories (one ``Smax`` per pair), the friction states
    (:data:`STATE_COLUMNS` per pair) and the channels follow the elements' order. The
    group books each plane's dissipated power from its law (:meth:`booked_power`).

    Args:
        elements: the contacts, in order.
    """

    dissipation_terms = DISSIPATION_TERMS

    def __init__(self, elements: Sequence[PlaneContact]) -> None:
        self.elements = tuple(elements)
        for element in self.elements:
            element.require_bound("grouped")
        sizes = np.cumsum([0, *[len(e.radii) for e in self.elements]])
        self._pairs = np.concatenate(
            [np.column_stack([e.pair_slots, np.full(len(e.pair_names), p),
                              base + e.pair_bounds[:-1], base + e.pair_bounds[1:]])
             for p, (e, base) in enumerate(zip(self.elements, sizes[:-1], strict=True))]
        ).astype(np.int64)
        self._geometry = np.concatenate(
            [np.column_stack([e.centers, e.radii])[e.pair_order] for e in self.elements]
        )
        self._planes = np.array([e.packed_plane for e in self.elements])
        self._plane_slots = np.array([e.plane_slot for e in self.elements], dtype=np.int64)
        self._frames = np.zeros((len(self.elements), FRAME_COLUMNS))
        ends = np.cumsum([len(e.pair_names) for e in self.elements])
        self._ranges = np.column_stack(
            [ends - [len(e.pair_names) for e in self.elements], ends])
        self._located = np.array([e.segments is not None for e in self.elements])
        self.spheres = np.zeros((len(self._geometry), SPHERE_COLUMNS))
        self.out = np.zeros((len(self._pairs), PAIR_COLUMNS))
        self._dissipation = np.zeros((len(self.elements), len(DISSIPATION_TERMS)))

    def initial_state(self) -> np.ndarray:
        """Return relaxed friction states, ``q = 0`` and ``N_f = 0`` for every pair."""
        return np.zeros(STATE_COLUMNS * len(self._pairs))

    def apply(self, kin, memory, state, wrench, tau, power, rate) -> None:
        """Evaluate every pair; add the forces to ``wrench``, write powers and rates."""
        _contact_kernel(kin.rotation, kin.position, kin.linear, kin.angular, self._pairs,
                        self._geometry, self._planes, self._plane_slots, self._frames,
                        memory, state.reshape(-1, STATE_COLUMNS), self.spheres,
                        self.out, wrench, power, self._dissipation,
                        rate.reshape(-1, STATE_COLUMNS))

    def booked_power(self, kin, memory, out) -> None:
        """Write each plane's dissipated power [W] by term from the last :meth:`apply`.

        Hysteresis, damping and friction (:data:`DISSIPATION_TERMS`) from the law's own
        terms (see :class:`PlaneContact`), not from the work the forces did.
        """
        out[:] = self._dissipation

    def advance_memory(self, kin, memory) -> np.ndarray:
        """Return ``max(Smax, Y)`` per pair [m] from the last :meth:`apply`."""
        return np.maximum(memory, self.out[:, PAIR_Y])

    def record(self, kin, memory, channels, stored) -> None:
        """Write each plane's channels and stored energy from the last :meth:`apply`."""
        _contact_channels(self.out, self._ranges, self._located, channels, stored)


def _checked_spheres(
    name: str,
    body_ids: Sequence[int] | np.ndarray,
    centers: Sequence[Sequence[float]] | np.ndarray,
    radii: Sequence[float] | np.ndarray,
    sphere_names: Sequence[str],
) -> tuple[np.ndarray, np.ndarray, np.ndarray, tuple[str, ...]]:
    """Return the spheres' body ids, centres [m], radii [m] and names, checked.

    Raises:
        ScenarioError: a shape or value :class:`PlaneContact` does not allow.
    """
    ids = np.asarray(body_ids)
    k = ids.shape[0] if ids.ndim == 1 else -1
    if k < 1 or not np.issubdtype(ids.dtype, np.integer) or np.any(ids < 1):
        raise ScenarioError(
            f"plane contact '{name}': body_ids = {np.asarray(body_ids).tolist()}; "
            "allowed: a nonempty list of Pinocchio joint ids >= 1"
        )
    ctr = np.array(centers, dtype=float)
    if ctr.shape != (k, 3) or not np.all(np.isfinite(ctr)):
        raise ScenarioError(
            f"plane contact '{name}': centers has shape {ctr.shape}; "
            f"it must be ({k}, 3) finite [m]"
        )
    rad = np.array(radii, dtype=float)
    if rad.shape != (k,) or not np.all(np.isfinite(rad)) or np.any(rad <= 0.0):
        raise ScenarioError(
            f"plane contact '{name}': radii = {rad.tolist()} is not allowed; "
            f"it must be {k} finite values > 0 [m]"
        )
    names = tuple(sphere_names)
    if (
        len(names) != k
        or len(set(names)) != k
        or not all(isinstance(s, str) and s for s in names)
    ):
        raise ScenarioError(
            f"plane contact '{name}': sphere_names = {list(names)} is not allowed; "
            f"it must be {k} unique nonempty strings"
        )
    return ids, ctr, rad, names


def _checked_segments(name: str, ids: np.ndarray, segments: object) -> tuple[str, ...]:
    """Return the segment labels, one per sphere, each segment's spheres on one body.

    Raises:
        ScenarioError: not ``len(ids)`` nonempty strings, or a segment on two bodies.
    """
    labels = tuple(segments) if isinstance(segments, list | tuple) else ()
    if len(labels) != len(ids) or not all(isinstance(s, str) and s for s in labels):
        raise ScenarioError(
            f"plane contact '{name}': segments = {segments!r}; allowed: "
            f"{len(ids)} nonempty strings, the segment of each sphere"
        )
    for label in dict.fromkeys(labels):
        bodies = sorted({int(b) for b, s in zip(ids, labels, strict=True) if s == label})
        if len(bodies) > 1:
            raise ScenarioError(
                f"plane contact '{name}': segment '{label}' has spheres on bodies {bodies}; "
                "the spheres of one segment must be fixed to one body"
            )
    return labels


def _checked_plane_body(name: str, plane_body: object) -> int | None:
    """Return ``plane_body`` as a joint id >= 1, or ``None``.

    Raises:
        ScenarioError: it is neither ``None`` nor an integer joint id >= 1.
    """
    if plane_body is None:
        return None
    if isinstance(plane_body, bool) or not isinstance(plane_body, int | np.integer) or (
            plane_body < 1):
        raise ScenarioError(
            f"plane contact '{name}': plane_body = {plane_body!r}; allowed: "
            "None (a plane fixed in B1) or a Pinocchio joint id >= 1"
        )
    return int(plane_body)


def _vectors(rows: np.ndarray, first: int) -> np.ndarray:
    """Return the (k, 3) vectors of ``rows`` that start at column ``first``."""
    return rows[:, first:first + 3]


def _packed(plane: Plane, law: ContactLaw) -> np.ndarray:
    """Return the plane and its law as the flat row the kernel reads (:data:`PLANE_COLUMNS`)."""
    return np.concatenate([
        plane.origin, plane.normal, plane.u_axis, plane.v_axis,
        [plane.half_u, plane.half_v, plane.taper],
        [law.K0, law.K1, law.S, law.H, 1.0 - law.H, law.mu, law.c, law.v_switch,
         law.slip_distance, law.damping_depth, law.thickness, law.frame_stiffness],
    ])


class PlaneContact(ForceElement):
    """Body-fixed spheres pressing on one :class:`Plane` with one :class:`ContactLaw`.

    Per sphere the contact point is the middle of the penetrated depth,
    ``p = centre - (r - x/2)·n``, halfway between the sphere's deepest point and the
    plane surface. The normal force acts on the sphere's body at its centre (on the line
    through ``p`` along ``n``), the friction ``F_t`` at the pair's contact point, against
    the velocity ``Δv`` of the body point there relative to the plane's, tangential part
    ``Δvt``. ``Fn >= 0`` always (no adhesion), since both curves are nonnegative and
    damping acts only while loading (it builds up over ``damping_depth``).

    A plane is fixed in the vehicle frame B1 unless ``plane_body`` names the Pinocchio
    joint whose body carries it (a seatback on its recliner). Its :class:`Plane` is then
    given in that joint's frame, the frame :class:`BodyKinematics` reports for the joint;
    for a joint that is a child of the universe with an identity placement (a recliner
    pivoting about the seat reference point O, the origin of B1), that is the plane in B1
    at the joint's ``q = 0``. The plane moves with the body; ``Δv`` is the sphere's body
    point velocity minus the plane body's material point velocity at ``p``,
    ``v_b + ω_b × (p - o_b)``, so motion common to both bodies neither damps nor rubs; the
    opposite force ``-(Fn·n + F_t)`` acts on the plane's body at ``p``. The element's power
    is then ``F·Δv``, the work done on both bodies together.

    **One law per sphere or per segment.** The law is applied to *pairs*. Without
    ``segments`` each sphere is a pair, carrying the whole of Table 2 on its own: a
    segment described by m penetrating spheres then pushes back up to m times as hard as
    Huang's segment (the seatback's 10 spheres give about 486 kN/m together against Table
    2's 48.6 kN/m). With ``segments`` (the scenario's ``[contact] law_per = "segment"``)
    the spheres of one segment form one pair, the paper's reading (Eqs 1-7 per body
    segment and plane), and the segment's shape only places the contact.

    **A pair's penetration and where its force acts.** ``Y`` is the smooth maximum
    ``(Σ y_i^p)^(1/p)`` of its spheres' faded penetrations (``p`` =
    :data:`SMOOTH_MAX_POWER`; one sphere: ``Y = y``). It lies between the deepest
    ``y_i`` and ``m^(1/p)`` times it (m spheres equally deep: 4.4 % more for two, 7.1 %
    for three), is continuous and differentiable in the state, and a sphere entering
    contributes nothing at first. The law gives the pair's ``Fn`` from ``Y``; sphere ``i``
    carries ``-Fn·(∂Y/∂y_i)·∇y_i`` at its centre, with the share ``∂Y/∂y_i =
    (y_i/Y)^(p-1)`` and ``∇y_i = -w_i·n + x_i·∇w_i`` the gradient with respect to the
    centre (the second term only near a tapered edge). So the normal forces are exactly
    ``-∂V/∂(position)`` of the stored energy ``V(Y)`` on the unloading curve, the point of
    action moves continuously over the spheres as their shares change, and an elastic
    contact gives back what it stored, whether the segment presses, turns or slides. Its
    total normal force is ``N = Fn·Σ (∂Y/∂y_i)·w_i`` (for m spheres equally deep
    ``m^(2/p)·Fn(y)``: a flat contact of two spheres is 9 % stiffer than one). The
    deepest sphere's ``Xp`` with the force at the penetration-weighted point (the earlier
    reading) stored energy that the force did not deliver while a segment turned: 48 J of
    dv_9.6's 958 J pulse work.

    The approach rate is ``dY/dt = Σ (∂Y/∂y_i)·∇y_i·Δv_i``, ``Δv_i`` the sphere body's
    velocity at the centre relative to the plane body's point there; loading, unloading
    and damping follow its sign. The pair's contact point ``p`` is the mean of the
    spheres' contact points weighted by ``(∂Y/∂y_i)·w_i``; one ``Smax`` (memory) and one
    friction state per pair, the friction acting at ``p`` on the sliding there.

    **Booked dissipation.** The pair loses ``(Fn - F_unload)·dY/dt`` (the loading excess
    over the unloading curve, damping included), ``-∂V/∂Smax·dY/dt`` while ``Y`` exceeds
    ``Smax`` (the unloading curve drops as the memory grows; ``¼·[(1 - H)·K0·(3Y - (Y - S))
    + K1·(Y - S)²]`` beyond ``S``), and the friction's loss (:class:`ContactLaw`). Each is
    non-negative for a passive law; the group reports their sum
    (:meth:`PlaneContactGroup.booked_power`), and the run's energy account checks that
    the work done equals the change of stored energy plus that.

    The memory holds the maximum ``Y`` of each pair (zeros at start). Within a step the
    unloading curve uses ``max(Smax, Y)``, so it stays continuous with loading when the
    penetration exceeds the last accepted maximum. Spheres whose centre projects outside
    the rectangle neither feel force nor count in ``Y``.

    Attributes:
        name: element name; channels start with it.
        plane: the contact surface.
        law: the contact law.
        centers: (k, 3) sphere centres in their body joint frames [m].
        radii: (k,) sphere radii [m].
        sphere_names: (k,) sphere labels.
        plane_body: joint id of the body carrying the plane, ``None`` if fixed in B1.
        segments: (k,) segment of each sphere, or ``None`` (the law per sphere).
        pair_names: the label of each pair, used in channel names: the sphere names, or
            the segments in order of first appearance.
        pair_order: (k,) the spheres in pair order (indices into ``centers``).
        pair_bounds: (g + 1,) pair ``i`` holds ``pair_order[pair_bounds[i]:pair_bounds[i + 1]]``.
    """

    channel_patterns = (
        ChannelPattern("{element}_force_N", "N", "-",
                       "magnitude of the resultant force of the {element} plane on the occupant"),
        ChannelPattern("{element}_normal_force_N", "N", "plane normal",
                       "sum of the normal forces of the {element} plane on its spheres (or "
                       "segments)"),
        ChannelPattern("{element}_max_penetration_m", "m", "plane normal",
                       "largest penetration Y of a sphere or segment into the {element} "
                       "plane (edge-faded; a segment's the smooth maximum of its spheres')"),
        ChannelPattern("{element}_(?P<part>.+)_point_(?P<axis>[xyz])_m", "m", "B1",
                       "{axis} coordinate of the contact point of {part} on the {element} "
                       "plane (the law per segment; see PlaneContact.channel_names)"),
        ChannelPattern("{element}_(?P<part>.+)_force_(?P<axis>[xyz])_N", "N", "B1",
                       "{axis} component of the force of the {element} plane on {part} (the "
                       "law per segment)"),
        ChannelPattern("{element}_(?P<part>.+)_force_N", "N", "-",
                       "magnitude of the force of the {element} plane on {part} (a sphere, "
                       "or a segment with the law per segment)"),
    )

    def __init__(
        self,
        name: str,
        plane: Plane,
        law: ContactLaw,
        body_ids: Sequence[int] | np.ndarray,
        centers: Sequence[Sequence[float]] | np.ndarray,
        radii: Sequence[float] | np.ndarray,
        sphere_names: Sequence[str],
        plane_body: int | None = None,
        segments: Sequence[str] | None = None,
    ) -> None:
        """Build the element.

        Args:
            name: element name, unique in a scenario.
            plane: the contact surface.
            law: the contact law.
            body_ids: (k,) Pinocchio joint id each sphere is fixed to.
            centers: (k, 3) sphere centres in the body joint frames [m].
            radii: (k,) sphere radii [m].
            sphere_names: (k,) unique sphere labels.
            plane_body: Pinocchio joint id of the body the plane is fixed to, ``plane``
                given in that joint's frame; ``None`` for a plane fixed in B1.
            segments: (k,) segment (e.g. link name) of each sphere, the spheres of one
                segment on one body: one law per segment; ``None``: one law per sphere.

        Raises:
            ScenarioError: on a bad name, shape or value.
        """
        if not isinstance(name, str) or not name:
            raise ScenarioError(
                f"plane contact: name = {name!r}; allowed: a nonempty string"
            )
        if not isinstance(plane, Plane) or not isinstance(law, ContactLaw):
            raise ScenarioError(
                f"plane contact '{name}': plane and law must be a Plane and a ContactLaw, "
                f"got {type(plane).__name__} and {type(law).__name__}"
            )
        ids, ctr, rad, names = _checked_spheres(name, body_ids, centers, radii, sphere_names)
        self.name = name
        self.plane = plane
        self.law = law
        self.plane_body = _checked_plane_body(name, plane_body)
        carried = () if self.plane_body is None else (self.plane_body,)
        self.bodies = tuple(int(b) for b in np.unique([*ids, *carried]))
        self.centers = ctr
        self.radii = rad
        self.sphere_names = names
        self.segments = None if segments is None else _checked_segments(name, ids, segments)
        self.pair_names = names if self.segments is None else tuple(
            dict.fromkeys(self.segments))
        members = ([[i] for i in range(len(ids))] if self.segments is None else
                   [[i for i, seg in enumerate(self.segments) if seg == label]
                    for label in self.pair_names])
        self.pair_order = np.array([i for m in members for i in m])
        self.pair_bounds = np.cumsum([0, *map(len, members)])
        self.pair_slots: np.ndarray | None = None
        """Body slot of each pair, from :meth:`bind`."""
        self.plane_slot: int | None = None
        """Body slot of the plane's body (-1: fixed in B1), from :meth:`bind`."""
        self._sphere_slots: np.ndarray | None = None
        self._alone: PlaneContactGroup | None = None
        self._pair_body_index = np.searchsorted(np.array(self.bodies),
                                                [ids[m[0]] for m in members])
        self.packed_plane = _packed(plane, law)
        located = () if self.segments is None else (
            f"{name}_{s}_{quantity}_{axis}_{unit}" for s in self.pair_names
            for quantity, unit in (("point", "m"), ("force", "N")) for axis in "xyz")
        self._names = (f"{name}_force_N", f"{name}_normal_force_N",
                       f"{name}_max_penetration_m",
                       *(f"{name}_{s}_force_N" for s in self.pair_names), *located)

    @property
    def channel_names(self) -> tuple[str, ...]:
        """Resultant [N], summed normal [N], max ``Y`` [m], then each pair's force [N].

        With the law per segment they go on with each segment's contact point [m] and
        force [N] in B1, ``<name>_<segment>_point_x_m`` ... ``<name>_<segment>_force_z_N``:
        the segment's contact point moves over its spheres, so playback cannot place it
        from the body motion alone, as it does a sphere's. While no sphere of the segment
        penetrates, the point is its last sphere's (in pair order) and the force zero.
        """
        return self._names

    def drawing(self) -> dict:
        """Force arrows on the plane of this name.

        Per sphere (``plane_contact`` kind) at each sphere, placed from the body motion;
        per segment (``contact_pairs`` kind) at each segment's recorded contact point.
        """
        if self.segments is None:
            return {"kind": "plane_contact", "name": self.name,
                    "spheres": list(self.sphere_names)}
        return {"kind": "contact_pairs", "name": self.name, "pairs": list(self.pair_names)}

    @classmethod
    def group(cls, elements):
        """Evaluate consecutive plane contacts together (one :class:`PlaneContactGroup`)."""
        return [PlaneContactGroup(elements)]

    def bind(self, slots: dict[int, int]) -> None:
        """Learn the body slots and map each pair (and the plane) to its body's slot."""
        super().bind(slots)
        self.pair_slots = self.slots[self._pair_body_index]
        self._sphere_slots = np.repeat(self.pair_slots, np.diff(self.pair_bounds))
        self.plane_slot = -1 if self.plane_body is None else int(
            self.slots[self.bodies.index(self.plane_body)])
        self._alone = PlaneContactGroup([self])

    def initial_memory(self) -> np.ndarray:
        """Return zero maximum penetration for every pair [m]."""
        return np.zeros(len(self.pair_names))

    def initial_state(self) -> np.ndarray:
        """Return the friction states the simulator starts from: relaxed bristles.

        ``q = 0`` [N] and ``N_f = 0`` [N] for every pair (:data:`STATE_COLUMNS` each, in
        pair order), the layout :meth:`evaluate` takes.
        """
        return np.zeros(STATE_COLUMNS * len(self.pair_names))

    def advance_memory(self, kin: BodyKinematics, memory: np.ndarray) -> np.ndarray:
        """Return ``max(Smax, Y)`` per pair [m]."""
        return np.maximum(memory, self._contact(kin, memory, None)[1][:, PAIR_Y])

    def evaluate(self, kin: BodyKinematics, memory: np.ndarray,
                 state: np.ndarray | None = None) -> Contribution:
        """Return the contact forces: one row per sphere, then one per pair.

        A sphere's row is its share of the normal (and edge) force at its centre; a pair's
        row its friction at the pair's contact point. An attached plane adds the opposite
        forces on the plane's body at the same points, with the plane body points'
        velocities. The same kernel call as the simulator's, with the friction in
        ``state``.

        Args:
            kin: the state.
            memory: ``Smax`` of each pair [m].
            state: the pairs' friction states, bristle load ``q`` [N] (3, B1) and lagged
                normal load ``N_f`` [N] each, as the simulator integrates them (layout of
                :meth:`initial_state`); ``None``: relaxed, as at the start of a run, so no
                friction yet.

        Raises:
            UnboundElementError: called before :meth:`bind`.
        """
        spheres, out = self._contact(kin, memory, state)
        slots = np.concatenate([self._sphere_slots, self.pair_slots])
        forces = np.concatenate([_vectors(spheres, SPHERE_FORCE), _vectors(out, PAIR_FRICTION)])
        points = np.concatenate([_vectors(spheres, SPHERE_CENTRE), _vectors(out, PAIR_POINT)])
        velocities = np.concatenate([_vectors(spheres, SPHERE_VELOCITY),
                                     _vectors(out, PAIR_VELOCITY)])
        if self.plane_body is None:
            return Contribution(slots=slots, forces=forces, points=points,
                                point_velocities=velocities)
        return Contribution(
            slots=np.concatenate([slots, np.full(len(slots), self.plane_slot)]),
            forces=np.concatenate([forces, -forces]),
            points=np.concatenate([points, points]),
            point_velocities=np.concatenate(
                [velocities, _vectors(spheres, SPHERE_PLANE_VELOCITY),
                 _vectors(out, PAIR_PLANE_VELOCITY)]))

    def stored_energy(self, kin: BodyKinematics, memory: np.ndarray,
                      state: np.ndarray | None = None) -> float:
        """Return ``∫0^Y F_unload(x; Smax) dx`` plus the bristles' energy, over the pairs [J].

        With ``Smax`` the larger of the memory and ``Y``, in closed form
        ``H·K0·Y²/2 + K2·(Y - S)⁴/4`` (the cubic term only beyond ``S``). Along the
        unloading curve at fixed ``Smax`` the normal forces are exactly its gradient.
        Loading beyond ``S`` dissipates even with ``E = 0``, since the unloading cubic
        lies below the loading parabola for ``Y < Smax``. The bristles store
        ``½·mu·δ·|q|²/N_f`` of the friction ``state`` (:meth:`evaluate`; none relaxed).
        """
        return self._reduced(kin, memory, state)[1]

    def channels(self, kin: BodyKinematics, memory: np.ndarray,
                 state: np.ndarray | None = None) -> dict[str, float]:
        """Return the resultant [N], summed normal [N] and per-pair [N] forces, max Y [m].

        With the friction ``state`` of :meth:`evaluate`.
        """
        return dict(zip(self._names, self._reduced(kin, memory, state)[0].tolist(),
                        strict=True))

    def _contact(self, kin: BodyKinematics, memory: np.ndarray,
                 state: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        """Return the per-sphere and per-pair output of this element alone.

        Raises:
            UnboundElementError: called before :meth:`bind`.
        """
        self.require_bound("evaluated")
        wrench = np.zeros((len(kin.position), 6))
        state = self.initial_state() if state is None else np.asarray(state, dtype=float)
        if state.shape != (STATE_COLUMNS * len(self.pair_names),):
            raise ScenarioError(
                f"plane contact '{self.name}': state has shape {state.shape}; it must be "
                f"({STATE_COLUMNS * len(self.pair_names)},), q [N] (3) and N_f [N] per pair")
        rate = np.empty_like(state)
        self._alone.apply(kin, memory, state, wrench, None, np.zeros(1), rate)
        return self._alone.spheres.copy(), self._alone.out.copy()

    def _reduced(self, kin: BodyKinematics, memory: np.ndarray,
                 state: np.ndarray | None) -> tuple[np.ndarray, float]:
        """Return the channel values and the stored energy [J] in state ``kin``."""
        self._contact(kin, memory, state)
        channels, stored = np.empty(len(self._names)), np.empty(1)
        self._alone.record(kin, memory, channels, stored)
        return channels, float(stored[0])
