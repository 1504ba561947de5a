"""Contact of body-fixed spheres with a finite plane (Huang 1998, Eqs 1-7).

The plane is fixed in the vehicle frame B1 or attached to a body of the multibody model
(a seatback on its recliner joint); see :class:`PlaneContact`.

Each contacting segment carries one or more spheres. A sphere whose centre lies at
height ``h`` above the plane penetrates it by ``r - h``. The law acts per sphere (each
sphere's ``Xp = r - h``, the default) or, Huang's reading, per segment-plane pair (the
segment's ``Xp`` the deepest of its spheres'); see :class:`PlaneContact` and
:data:`LAW_PER`. The normal force follows Huang's hysteretic law, loading on Eq 4 and
unloading on Eq 5 with ``K2`` from Eq 7:

* loading: ``Fn = K0·Xp`` for ``Xp <= S``, ``K0·Xp + K1·(Xp - S)²`` beyond;
* unloading: ``Fn = H·K0·Xp`` for ``Xp <= S``, ``H·K0·Xp + K2·(Xp - S)³`` beyond, with
  ``H = 1 - E`` and ``K2 = [(1 - H)·K0·Smax + K1·(Smax - S)²] / (Smax - S)³``.

The paper prints the bracket as ``(S - Xp)``, a sign typo: only ``(Xp - S)`` makes the
unloading curve meet the loading curve at ``Xp = Smax``, which is what Eq 7 is built for
(``K0·Smax + K1·(Smax - S)²`` on both). Loading adds the damping force ``c·Δvn`` of Eq 1,
built up over the first ``damping_depth`` of penetration (see :class:`ContactLaw`);
the force acts at the contact point together with Coulomb friction ``mu·Fn`` opposite the
sliding velocity (Eq 2, with sticking; see :class:`ContactLaw`), which is the paper's
force at the mass centre plus the moment ``r × Fs`` of Eq 3.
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
)

DEFAULT_CONTACT_DAMPING = 200.0  # [N·s/m]
_TINY = 1e-300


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
}
"""Allowed values of each :class:`ContactLaw` field."""


@dataclass(frozen=True)
class ContactLaw:
    """Parameters of the hysteretic sphere-plane contact law (Huang 1998, Table 2).

    Loading versus unloading is decided by the sign of the approach speed ``Δvn`` as in
    the paper, but blended to avoid chattering at rest: the loading weight is
    ``w = clip(Δvn / v_switch, 0, 1)`` and
    ``Fn = F_unload + w·(F_load - F_unload + c·Δvn·min(Xp / damping_depth, 1))``.
    The blend is one-sided (pure unloading for ``Δvn <= 0``) so that the element never
    returns more energy than :meth:`PlaneContact.stored_energy` holds: at rest a sphere
    sits on the unloading curve.

    Friction is Coulomb's ``mu·Fn`` (Eq 2) with sticking, through a bristle state ``s``
    per pair (sphere or segment; a LuGre-type model without Stribeck effect):
    ``F_t = -mu·Fn·s_t`` (``s_t`` the tangential part) and ``ds/dt = (Δvt - |Δvt|·s)/δ``,
    ``δ`` the slip distance. In steady sliding ``s = Δvt/|Δvt|``, Coulomb's law exactly;
    a sphere that stops sliding keeps its bristle deflection, a static friction force up
    to ``mu·Fn``, held by a presliding spring of stiffness ``mu·Fn/δ`` that stores
    ``½·mu·Fn·δ·|s_t|²``. The integrator advances ``s`` with the motion. The earlier regularisation
    ``-mu·Fn·Δvt/sqrt(|Δvt|² + v_slip²)`` behaves at rest like a damper of ``mu·Fn/v_slip``
    (45 kN·s/m on a foot carrying 700 N at 1 cm/s), far too stiff for a 0.1 ms step: the
    floor force moved 4 % from 0.1 ms to 25 µs; with the bristle the rate ``|Δvt|/δ``
    bounds the stiffness (1000 1/s at 2 m/s sliding) and the viano_22deg floor force agrees
    within 0.5 % between 0.4 and 0.1 ms steps. A load-dependent stick stiffness makes the
    stored energy depend on ``Fn``: raising ``Fn`` under a deflected bristle adds up to
    ``½·mu·ΔFn·δ·|s_t|²`` of elastic energy without work, so the friction's dissipated
    energy can dip by that much.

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
            speed change of one integration step (1 mm/s earlier) turns the switch into a
            step discontinuity that fixed-step integration samples differently at every
            step size (forces and criteria moved by 5 % when the step was quartered).
        slip_distance: presliding displacement ``δ`` of the friction bristles [m]; the
            default 2 mm is an assumption (padding and clothing shear before the body
            slides), large enough to keep the bristle rate resolvable at a 0.4 ms step.
            Loads depend on it (viano_22deg NIC 25.5 m²/s² at 2 mm, 20.7 at 10 mm,
            measured before the damping ramp); the shipped calibration was fitted with
            2 mm.
        damping_depth: penetration over which the loading damping builds up linearly
            from zero to ``c·Δvn`` [m]. Eq 1 read literally puts the full ``c·Δvn`` on at
            first touch: a head meeting the headrest at 4 m/s takes 800 N at zero
            deformation, a force step that fixed-step integration places differently at
            every step size (HIC15 moved 2 % and peak loads 1-2.4 % from a 0.4 to a
            0.1 ms step in 7 of the 15 shipped scenarios). A foam's viscous force grows
            with the contact area from zero, as in Hunt and Crossley's (1975) damping
            proportional to penetration; the default 5 mm (a quarter of the seat pan's
            ``S``) puts the ramp over 1-5 ms of a 1-5 m/s approach, resolved by the
            0.4 ms step. It moved the six maxima of Figs 14-15 by at most 0.8 deg
            (headrest runs) and converged every shipped scenario (worst figure 20 % of
            the 1 % allowance).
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


def _vector(owner: str, key: str, value: object) -> np.ndarray:
    arr = np.array(value, dtype=float)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ScenarioError(
            f"{owner}: {key} = {value!r} is not allowed; {key} must be 3 finite numbers"
        )
    return arr


@dataclass(frozen=True, eq=False)
class Plane:
    """A finite rectangle, in the vehicle frame B1 or in the joint frame of a plane body.

    The coordinates are those of the frame the plane is fixed in: B1 for a fixed plane,
    the joint frame of its body for one attached to a body (``plane_body`` of
    :class:`PlaneContact`).

    A sphere interacts only while its centre projects inside the rectangle. At the border
    the force is either cut (``taper = 0``: a centre projecting outside gets no force, one
    exactly on the border gets the full force) or faded: each in-plane coordinate ``a``
    scales the force by ``smoothstep(clip((half - |a|) / taper, 0, 1))``, so the force
    falls smoothly (C¹) to zero over a band of width ``taper`` inside the border. The
    taper makes the element slightly non-conservative (the fade carries no tangential
    force). ``normal`` and ``u`` are normalised on construction.

    Attributes:
        origin: centre of the rectangle [m].
        normal: unit normal pointing out of the surface toward the occupant.
        u: unit in-plane axis; the second axis is ``v = normal × u``.
        half_u: half extent along ``u`` [m] (``inf`` for unbounded).
        half_v: half extent along ``v`` [m] (``inf`` for unbounded).
        taper: width of the fade band inside the border [m].
    """

    origin: np.ndarray
    normal: np.ndarray
    u: np.ndarray
    half_u: float
    half_v: float
    taper: float = 0.0

    def __post_init__(self) -> None:
        owner = "plane"
        origin = _vector(owner, "origin", self.origin)
        normal = _vector(owner, "normal", self.normal)
        u = _vector(owner, "u", self.u)
        for key, vec in (("normal", normal), ("u", u)):
            if np.linalg.norm(vec) < 1e-9:
                raise ScenarioError(
                    f"{owner}: {key} = {vec.tolist()} is not allowed; it must be nonzero"
                )
        normal = normal / np.linalg.norm(normal)
        u = u / np.linalg.norm(u)
        if abs(float(normal @ u)) > 1e-6:
            raise ScenarioError(
                f"{owner}: u = {u.tolist()} is not allowed; it must be perpendicular to "
                f"normal = {normal.tolist()} (|u·n| = {abs(float(normal @ u)):.3g})"
            )
        u = u - (normal @ u) * normal
        u = u / np.linalg.norm(u)
        check_fields(self, owner, dict.fromkeys(
            ("half_u", "half_v"), Span(**POSITIVE, unit="m", inf_ok=True)))
        check_fields(self, owner, {"taper": Span(0.0, min(self.half_u, self.half_v), "m")})
        for key, arr in (("origin", origin), ("normal", normal), ("u", u)):
            arr.flags.writeable = False
            object.__setattr__(self, key, arr)
        object.__setattr__(self, "half_u", float(self.half_u))
        object.__setattr__(self, "half_v", float(self.half_v))
        object.__setattr__(self, "taper", float(self.taper))

    @property
    def v(self) -> np.ndarray:
        """Second in-plane unit axis, ``normal × u``."""
        return np.cross(self.normal, self.u)


_PLANE_COLUMNS = 25
"""Row layout of a packed plane: origin, normal, u, v (3 each) in the frame the plane is
fixed in, half_u, half_v, taper, then the law ``K0, K1, S, H, 1 - H, mu, c, v_switch,
slip_distance, damping_depth``."""
_FRAME_COLUMNS = 12
"""Row layout of a plane placed in B1: origin [m], normal, u, v (3 each)."""
_OUT_COLUMNS = 20
"""Row layout of a pair's (sphere's or segment's) output: ``Xp`` [m], edge weight [-],
``Fn`` [N], unweighted unloading-curve energy [J], then force [N], contact point [m] and
the body point's velocity [m/s] in B1 (3 each), then the friction bristles' elastic energy
[J], then the velocity of the plane body's point at the contact point [m/s] (zero for a
fixed plane) and the force on the plane body [N] (minus the force; zero for a fixed
plane), B1 axes."""


@helper_kernel
def _point_velocity(linear: np.ndarray, angular: np.ndarray, position: np.ndarray, slot: int,
                    point: np.ndarray, out: np.ndarray) -> None:
    """Write the B1 velocity [m/s] ``v + ω × (p - o)`` of slot's body point at ``point``."""
    r0 = point[0] - position[slot, 0]
    r1 = point[1] - position[slot, 1]
    r2 = point[2] - position[slot, 2]
    w0, w1, w2 = angular[slot, 0], angular[slot, 1], angular[slot, 2]
    out[0] = linear[slot, 0] + (w1 * r2 - w2 * r1)
    out[1] = linear[slot, 1] + (w2 * r0 - w0 * r2)
    out[2] = linear[slot, 2] + (w0 * r1 - w1 * r0)


@helper_kernel
def _place_plane(rotation: np.ndarray, position: np.ndarray, plane: np.ndarray, slot: int,
                 frame: np.ndarray) -> None:
    """Write a packed plane's origin [m], normal, u and v in B1 into ``frame`` (12,).

    A fixed plane (``slot < 0``) is copied as it is; an attached one is carried by the
    placement of its body's slot, ``x_B1 = o + R·x`` for the origin and ``R·x`` for axes.
    """
    if slot < 0:
        for i in range(_FRAME_COLUMNS):
            frame[i] = plane[i]
        return
    for a in range(4):
        for i in range(3):
            x = (rotation[slot, i, 0] * plane[3 * a] + rotation[slot, i, 1] * plane[3 * a + 1]
                 + rotation[slot, i, 2] * plane[3 * a + 2])
            frame[3 * a + i] = position[slot, i] + x if a == 0 else x


@helper_kernel
def _sphere_on_plane(rotation: np.ndarray, position: np.ndarray, slot: int,
                     sphere: np.ndarray, plane: np.ndarray, frame: np.ndarray,
                     point: np.ndarray) -> tuple[float, float]:
    """Return a sphere's edge weight [-] and penetration ``Xp`` [m]; write its contact point.

    Args:
        rotation: (n, 3, 3) :attr:`BodyKinematics.rotation`.
        position: (n, 3) :attr:`BodyKinematics.position` [m].
        slot: the sphere's body slot.
        sphere: (4,) centre in the body joint frame [m] and radius [m].
        plane: (25,) the packed plane (:data:`_PLANE_COLUMNS`).
        frame: (12,) the plane placed in B1 (:data:`_FRAME_COLUMNS`).
        point: (3,) output, the contact point ``centre - (r - Xp/2)·n`` in B1 [m].
    """
    radius = sphere[3]
    g0, g1, g2 = sphere[0], sphere[1], sphere[2]
    c0 = position[slot, 0] + (rotation[slot, 0, 0] * g0 + rotation[slot, 0, 1] * g1
                              + rotation[slot, 0, 2] * g2)
    c1 = position[slot, 1] + (rotation[slot, 1, 0] * g0 + rotation[slot, 1, 1] * g1
                              + rotation[slot, 1, 2] * g2)
    c2 = position[slot, 2] + (rotation[slot, 2, 0] * g0 + rotation[slot, 2, 1] * g1
                              + rotation[slot, 2, 2] * g2)
    rel0, rel1, rel2 = c0 - frame[0], c1 - frame[1], c2 - frame[2]
    margin_u = plane[12] - abs(rel0 * frame[6] + rel1 * frame[7] + rel2 * frame[8])
    margin_v = plane[13] - abs(rel0 * frame[9] + rel1 * frame[10] + rel2 * frame[11])
    taper = plane[14]
    if taper == 0.0:
        weight = 1.0 if margin_u >= 0.0 and margin_v >= 0.0 else 0.0
    else:
        su = clip(margin_u / taper, 0.0, 1.0)
        sv = clip(margin_v / taper, 0.0, 1.0)
        weight = (su * su * (3.0 - 2.0 * su)) * (sv * sv * (3.0 - 2.0 * sv))
    xp = 0.0
    if weight > 0.0:
        xp = clip(radius - (rel0 * frame[3] + rel1 * frame[4] + rel2 * frame[5]), 0.0, np.inf)
    lift = radius - 0.5 * xp
    point[0] = c0 - lift * frame[3]
    point[1] = c1 - lift * frame[4]
    point[2] = c2 - lift * frame[5]
    return weight, xp


@helper_kernel
def _segment_on_plane(rotation: np.ndarray, position: np.ndarray, slot: int,
                      spheres: np.ndarray, plane: np.ndarray, frame: np.ndarray,
                      point: np.ndarray) -> tuple[float, float]:
    """Return a segment's edge weight [-] and penetration ``Xp`` [m]; write its contact point.

    ``Xp`` is the largest of its spheres' penetrations ``x_i``; the contact point and the
    edge weight are the means of the spheres' weighted by ``x_i`` (see
    :class:`PlaneContact`). Arguments as :func:`_sphere_on_plane`, ``spheres`` (m, 4).
    """
    xp = total = weighted = p0 = p1 = p2 = 0.0
    for i in range(len(spheres)):
        weight, x = _sphere_on_plane(rotation, position, slot, spheres[i], plane, frame, point)
        xp = clip(xp, x, np.inf)
        total += x
        weighted += x * weight
        p0 += x * point[0]
        p1 += x * point[1]
        p2 += x * point[2]
    if total == 0.0:
        return 0.0, 0.0
    point[0], point[1], point[2] = p0 / total, p1 / total, p2 / total
    return weighted / total, xp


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
    steady: bool,
    out: np.ndarray,
    wrench: np.ndarray,
    power: np.ndarray,
    rate: np.ndarray,
) -> None:
    """Evaluate the contact law of every sphere or segment on its plane.

    A pair is one sphere (the law per sphere) or the spheres of one segment (the law per
    segment), see :class:`PlaneContact`; a pair of one sphere is evaluated as a sphere.

    Args:
        rotation: (n, 3, 3) :attr:`BodyKinematics.rotation`.
        position: (n, 3) :attr:`BodyKinematics.position` [m].
        linear: (n, 3) :attr:`BodyKinematics.linear` [m/s].
        angular: (n, 3) :attr:`BodyKinematics.angular` [rad/s].
        pairs: (g, 4) body slot, plane row, first and one-past-last sphere of each pair.
        geometry: (k, 4) sphere centre in its body joint frame [m] and radius [m].
        planes: (P, 25) packed planes (:data:`_PLANE_COLUMNS`), SI units.
        plane_slots: (P,) body slot each plane is attached to, -1 for a fixed plane.
        frames: (P, 12) scratch: the planes placed in B1 (:data:`_FRAME_COLUMNS`).
        memory: (g,) maximum penetration of the last accepted step [m].
        state: (g, 3) friction bristle state ``s`` of each pair [-], B1 axes.
        steady: take every bristle in its steady sliding state ``s = Δvt/|Δvt|``
            (Coulomb's law) instead of ``state``.
        out: (g, 20) per-pair output (:data:`_OUT_COLUMNS`), overwritten.
        wrench: (n, 6) per-slot B1 wrench about the joint-frame origin; the contact
            forces are added (and their reactions on attached planes' bodies).
        power: (P,) power of each plane's forces on both bodies [W], overwritten.
        rate: (g, 3) ``ds/dt`` of each bristle state [1/s], overwritten.
    """
    for p in range(len(power)):
        power[p] = 0.0
        _place_plane(rotation, position, planes[p], plane_slots[p], frames[p])
    for j in range(len(pairs)):
        s, plane, first, last = pairs[j, 0], pairs[j, 1], pairs[j, 2], pairs[j, 3]
        pl = planes[plane]
        fr = frames[plane]
        ps = plane_slots[plane]
        row = out[j]
        if last - first == 1:
            weight, xp = _sphere_on_plane(rotation, position, s, geometry[first], pl, fr,
                                          row[7:10])
        else:
            weight, xp = _segment_on_plane(rotation, position, s, geometry[first:last], pl,
                                           fr, row[7:10])
        k0, k1, s_lin, h, one_minus_h = pl[15], pl[16], pl[17], pl[18], pl[19]
        mu, c, v_switch, slip, depth = pl[20], pl[21], pl[22], pl[23], pl[24]
        smax = clip(memory[j], xp, np.inf)
        over = clip(xp - s_lin, 0.0, np.inf)
        span = smax - s_lin
        rho = over / clip(span, _TINY, np.inf)
        cubic = (one_minus_h * k0 * smax + k1 * span * span) * rho**3
        load = k0 * xp + k1 * over * over
        unload = h * k0 * xp + cubic
        row[0] = xp
        row[1] = weight
        row[3] = 0.5 * h * k0 * xp * xp + 0.25 * cubic * over
        _point_velocity(linear, angular, position, s, row[7:10], row[10:13])
        if ps >= 0:
            _point_velocity(linear, angular, position, ps, row[7:10], row[14:17])
        else:
            row[14] = row[15] = row[16] = 0.0
        d0, d1, d2 = row[10] - row[14], row[11] - row[15], row[12] - row[16]
        vn = -(d0 * fr[3] + d1 * fr[4] + d2 * fr[5])
        vt0, vt1, vt2 = d0 + vn * fr[3], d1 + vn * fr[4], d2 + vn * fr[5]
        w = clip(vn / v_switch, 0.0, 1.0)
        damping = c * vn * clip(xp / depth, -np.inf, 1.0)
        fn = weight * (unload + w * (load - unload + damping))
        row[2] = fn
        speed = np.sqrt(vt0 * vt0 + vt1 * vt1 + vt2 * vt2)
        if steady:
            scale = 1.0 / speed if speed > 0.0 else 0.0
            s0, s1, s2 = vt0 * scale, vt1 * scale, vt2 * scale
        else:
            s0, s1, s2 = state[j, 0], state[j, 1], state[j, 2]
        rate[j, 0] = (vt0 - speed * s0) / slip
        rate[j, 1] = (vt1 - speed * s1) / slip
        rate[j, 2] = (vt2 - speed * s2) / slip
        sn = s0 * fr[3] + s1 * fr[4] + s2 * fr[5]
        s0, s1, s2 = s0 - sn * fr[3], s1 - sn * fr[4], s2 - sn * fr[5]
        friction = mu * fn
        row[13] = 0.5 * friction * slip * (s0 * s0 + s1 * s1 + s2 * s2)
        row[4] = fn * fr[3] - friction * s0
        row[5] = fn * fr[4] - friction * s1
        row[6] = fn * fr[5] - friction * s2
        add_point_force(wrench, s, position, row[7:10], row[4:7])
        if ps >= 0:
            row[17], row[18], row[19] = -row[4], -row[5], -row[6]
            add_point_force(wrench, ps, position, row[7:10], row[17:20])
        else:
            row[17] = row[18] = row[19] = 0.0
        power[plane] += row[4] * d0 + row[5] * d1 + row[6] * d2


@kernel
def _contact_channels(out: np.ndarray, ranges: np.ndarray, located: np.ndarray,
                      channels: np.ndarray, stored: np.ndarray) -> None:
    """Reduce :func:`_contact_kernel`'s output to each plane's channels and energy.

    Args:
        out: (g, 20) per-pair output (:data:`_OUT_COLUMNS`).
        ranges: (P, 2) first and one-past-last pair of each plane.
        located: (P,) whether a plane's channels go on with its pairs' contact points and
            forces (the law per segment).
        channels: per plane, ``resultant [N], summed normal [N], max Xp [m]`` then the
            force magnitude of each of its pairs (spheres or segments) [N], then if
            ``located`` each pair's contact point [m] and force [N] in B1 (3 each);
            overwritten.
        stored: (P,) weighted unloading-curve energy of each plane [J]; overwritten.
    """
    c = 0
    for p in range(len(ranges)):
        f0 = f1 = f2 = normal = energy = 0.0
        deepest = 0.0
        for j in range(ranges[p, 0], ranges[p, 1]):
            f0 += out[j, 4]
            f1 += out[j, 5]
            f2 += out[j, 6]
            normal += out[j, 2]
            deepest = clip(deepest, out[j, 0], np.inf)
            energy += out[j, 1] * out[j, 3] + out[j, 13]
        channels[c] = np.sqrt(f0 * f0 + f1 * f1 + f2 * f2)
        channels[c + 1] = normal
        channels[c + 2] = deepest
        c += 3
        for j in range(ranges[p, 0], ranges[p, 1]):
            channels[c] = np.sqrt(out[j, 4] ** 2 + out[j, 5] ** 2 + out[j, 6] ** 2)
            c += 1
        if located[p]:
            for j in range(ranges[p, 0], ranges[p, 1]):
                for i in range(3):
                    channels[c + i] = out[j, 7 + i]
                    channels[c + 3 + i] = out[j, 4 + i]
                c += 6
        stored[p] = energy


class PlaneContactGroup(ElementGroup):
    """Consecutive :class:`PlaneContact` elements evaluated in one kernel call.

    The spheres of all planes are packed into one table, each element's in the order of its
    pairs (spheres or segments); the memories (one ``Smax`` per pair), the bristle states
    (three per pair) and the channels follow the elements' order.

    Args:
        elements: the contacts, in order.
        steady: evaluate with the bristles in their steady sliding state (Coulomb's law)
            instead of the integrated state, as a single element evaluated on its own is.
    """

    def __init__(self, elements: Sequence[PlaneContact], steady: bool = False) -> None:
        self.elements = tuple(elements)
        self.steady = steady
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
        self._frames = np.zeros((len(self.elements), _FRAME_COLUMNS))
        ends = np.cumsum([len(e.pair_names) for e in self.elements])
        self._ranges = np.column_stack(
            [ends - [len(e.pair_names) for e in self.elements], ends])
        self._located = np.array([e.segments is not None for e in self.elements])
        self.out = np.zeros((len(self._pairs), _OUT_COLUMNS))

    def initial_state(self) -> np.ndarray:
        """Return relaxed friction bristles, ``s = 0`` for every pair."""
        return np.zeros(3 * len(self._pairs))

    def apply(self, kin, memory, state, wrench, tau, power, rate) -> None:
        """Evaluate every pair; add the forces to ``wrench``, write powers and rates."""
        _contact_kernel(kin.rotation, kin.position, kin.linear, kin.angular, self._pairs,
                        self._geometry, self._planes, self._plane_slots, self._frames,
                        memory, state.reshape(-1, 3),
                        self.steady, self.out, wrench, power, rate.reshape(-1, 3))

    def advance_memory(self, kin, memory) -> np.ndarray:
        """Return ``max(Smax, Xp)`` per pair [m] from the last :meth:`apply`."""
        return np.maximum(memory, self.out[:, 0])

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
            f"plane contact '{name}': body_ids = {np.asarray(body_ids).tolist()} is not "
            "allowed; it must be a nonempty list of Pinocchio joint ids >= 1"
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
            f"plane contact '{name}': segments = {segments!r} is not allowed; it must be "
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
            f"plane contact '{name}': plane_body = {plane_body!r} is not allowed; it must be "
            "None (a plane fixed in B1) or a Pinocchio joint id >= 1"
        )
    return int(plane_body)


def _packed(plane: Plane, law: ContactLaw) -> np.ndarray:
    """Return the plane and its law as the flat row :func:`_contact_kernel` reads."""
    return np.concatenate([
        plane.origin, plane.normal, plane.u, plane.v,
        [plane.half_u, plane.half_v, plane.taper],
        [law.K0, law.K1, law.S, law.H, 1.0 - law.H, law.mu, law.c, law.v_switch,
         law.slip_distance, law.damping_depth],
    ])


class PlaneContact(ForceElement):
    """Body-fixed spheres pressing on one :class:`Plane` with one :class:`ContactLaw`.

    Per sphere the contact point is the middle of the penetrated depth,
    ``p = centre - (r - Xp/2)·n``, halfway between the sphere's deepest point and the
    plane surface. ``Δv`` is the velocity of the sphere's body point at ``p`` relative to
    the plane's, ``Δvn = -Δv·n`` (positive while penetrating deeper, i.e. loading) and
    ``Δvt`` its tangential part. The force on the sphere's body is ``Fn·n + F_t`` applied
    at ``p``; ``Fn >= 0`` always (no adhesion), since both curves are nonnegative and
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
    segment and plane), and the segment's shape only places the contact:

    * ``Xp`` is the largest penetration ``x_i`` of its spheres (0 for a sphere whose centre
      projects outside the rectangle). It is continuous in the state, and splitting a
      sphere, or adding one inside another, does not change it; a sum would count the
      overlap twice, a mean would fall as shallow spheres touch.
    * The contact point is the mean of the penetrating spheres' contact points weighted by
      ``x_i``, and the edge weight likewise: continuous as spheres enter and leave (a
      sphere enters with weight 0), where the deepest sphere's point would jump from one
      sphere to the next.
    * One ``Smax`` (memory) and one friction bristle state per pair; ``Δv`` is taken at the
      contact point, so damping acts on the approach rate there and Coulomb friction on
      the sliding there.

    The per-segment reading is not exactly conservative while a segment turns against the
    plane: the stored energy follows ``Xp`` (the deepest sphere), the normal force acts
    at the mean point, and the difference of their rates, ``Fn·((ω_rel × (p - p*))·n)``
    with ``p*`` the deepest sphere's contact point, is booked with the element's dissipated
    energy (it vanishes when one sphere carries the contact). In dv_9.6 (head and pelvis
    turning against headrest and seat pan) it makes the headrest's dissipated energy dip
    by 3.2 J and the seat pan's by 2.4 J (at most 0.05 J per sphere), within the 9.3 J
    (1 % of the pulse work) that the run's energy check allows; measured 2026-12-16 with
    the per-sphere calibration. A segment of one sphere is evaluated exactly as a sphere.

    The memory holds the maximum penetration ``Smax`` of each pair (zeros at start).
    Within a step the unloading curve uses ``max(Smax, Xp)``, so it stays continuous with
    loading when the penetration exceeds the last accepted maximum. Spheres whose centre
    projects outside the rectangle neither feel force nor update ``Smax``.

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
                       "deepest penetration of any sphere into the {element} plane"),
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
                f"plane contact: name = {name!r} is not allowed; it must be a nonempty string"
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
        """Resultant [N], summed normal [N], max ``Xp`` [m], then each pair's force [N].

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
        self.plane_slot = -1 if self.plane_body is None else int(
            self.slots[self.bodies.index(self.plane_body)])
        self._alone = PlaneContactGroup([self], steady=True)

    def initial_memory(self) -> np.ndarray:
        """Return zero maximum penetration for every pair [m]."""
        return np.zeros(len(self.pair_names))

    def advance_memory(self, kin: BodyKinematics, memory: np.ndarray) -> np.ndarray:
        """Return ``max(Smax, Xp)`` per pair [m]."""
        return np.maximum(memory, self._contact(kin, memory)[:, 0])

    def evaluate(self, kin: BodyKinematics, memory: np.ndarray) -> Contribution:
        """Return the contact forces at the contact points, one row per pair.

        An attached plane adds one row per pair after those: the opposite force on the
        plane's body at the same point, with the plane body point's velocity.
        """
        out = self._contact(kin, memory)
        if self.plane_body is None:
            return Contribution(slots=self.pair_slots, forces=out[:, 4:7],
                                points=out[:, 7:10], point_velocities=out[:, 10:13])
        k = len(out)
        return Contribution(
            slots=np.concatenate([self.pair_slots, np.full(k, self.plane_slot)]),
            forces=np.concatenate([out[:, 4:7], out[:, 17:20]]),
            points=np.concatenate([out[:, 7:10], out[:, 7:10]]),
            point_velocities=np.concatenate([out[:, 10:13], out[:, 14:17]]))

    def stored_energy(self, kin: BodyKinematics, memory: np.ndarray) -> float:
        """Return ``∫0^Xp F_unload(x; Smax) dx`` summed over the pairs [J].

        With ``Smax`` the larger of the memory and ``Xp``, in closed form
        ``H·K0·Xp²/2 + K2·(Xp - S)⁴/4`` (the cubic term only beyond ``S``), scaled by the
        edge weight. Along the unloading curve at fixed ``Smax`` the normal force is
        exactly ``dV/dXp``. Loading beyond ``S`` dissipates even with ``E = 0``, since the
        unloading cubic lies below the loading parabola for ``Xp < Smax``.
        """
        return self._reduced(kin, memory)[1]

    def channels(self, kin: BodyKinematics, memory: np.ndarray) -> dict[str, float]:
        """Return the resultant [N], summed normal [N] and per-pair [N] forces, max Xp [m]."""
        return dict(zip(self._names, self._reduced(kin, memory)[0].tolist(), strict=True))

    def _contact(self, kin: BodyKinematics, memory: np.ndarray) -> np.ndarray:
        """Return :func:`_contact_kernel`'s per-pair output for this element alone."""
        wrench = np.zeros((len(kin.position), 6))
        state, rate = self._alone.initial_state(), np.empty(3 * len(self.pair_names))
        self._alone.apply(kin, memory, state, wrench, None, np.zeros(1), rate)
        return self._alone.out.copy()

    def _reduced(self, kin: BodyKinematics, memory: np.ndarray) -> tuple[np.ndarray, float]:
        """Return the channel values and the stored energy [J] in state ``kin``."""
        self._contact(kin, memory)
        channels, stored = np.empty(len(self._names)), np.empty(1)
        self._alone.record(kin, memory, channels, stored)
        return channels, float(stored[0])
