"""Huang's hysteretic sphere-plane contact law (Huang 1998, Eqs 1-2, 4-7, Table 2).

The law acts on a pair's penetration ``Y`` (a sphere's, or the smooth maximum of one
segment's spheres; see :class:`~rearimpact.forces.plane_contact.PlaneContact`). The normal
force follows Huang's hysteretic law, loading on Eq 4 and unloading on Eq 5 with ``K2``
from Eq 7 (``Xp`` the pair's ``Y``):

* loading: ``Fn = K0·Xp`` for ``Xp <= S``, ``K0·Xp + K1·(Xp - S)²`` beyond;
* unloading: ``Fn = H·K0·Xp`` for ``Xp <= S``, ``H·K0·Xp + K2·(Xp - S)³`` beyond, with
  ``H = 1 - E`` and ``K2 = [(1 - H)·K0·Smax + K1·(Smax - S)²] / (Smax - S)³``.

The paper prints the bracket as ``(S - Xp)``, a sign typo: only ``(Xp - S)`` makes the
unloading curve meet the loading curve at ``Xp = Smax``, which is what Eq 7 is built for
(``K0·Smax + K1·(Smax - S)²`` on both). Loading adds the damping force ``c·dY/dt`` of
Eq 1, built up over the first ``damping_depth`` of penetration (see :class:`ContactLaw`);
Coulomb friction ``mu·N`` opposite the sliding velocity (Eq 2, with sticking; see
:class:`ContactLaw`). The law books what it dissipates from its own terms (hysteresis,
damping, friction). :class:`ContactLaw` holds the parameters, :func:`normal_law` and
:func:`friction_law` are the kernels that evaluate them on a packed plane
(:data:`~rearimpact.forces.contact_layout.PLANE_COLUMNS`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rearimpact.checks import Span, check_fields
from rearimpact.forces.base import clip, helper_kernel
from rearimpact.forces.contact_layout import (
    LAW_C,
    LAW_DAMPING_DEPTH,
    LAW_FRAME_STIFFNESS,
    LAW_H,
    LAW_K0,
    LAW_K1,
    LAW_MU,
    LAW_ONE_MINUS_H,
    LAW_S,
    LAW_SLIP_DISTANCE,
    LAW_THICKNESS,
    LAW_V_SWITCH,
    NORMAL,
    PAIR_BRISTLE_ENERGY,
    PAIR_DAMPING,
    PAIR_ENERGY,
    PAIR_FRICTION,
    PAIR_FRICTION_LOSS,
    PAIR_HYSTERESIS,
    STATE_BRISTLE,
    STATE_LOAD,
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
    returns more energy than
    :meth:`~rearimpact.forces.plane_contact.PlaneContact.stored_energy` holds: at rest a
    sphere sits on the unloading curve.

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


SEAT_PAN = ContactLaw(K0=48_570.0, K1=32_246_220.0, S=0.02, E=0.56, mu=0.65)
SEATBACK = ContactLaw(K0=48_570.0, K1=32_246_220.0, S=0.06, E=0.56, mu=0.65)
LOAD_LAG = 1e-3
"""Time constant ``τ`` [s] over which the friction's normal load ``N_f`` follows ``N``."""


@helper_kernel
def normal_law(
    plane: np.ndarray, y: float, rate: float, smax_memory: float, row: np.ndarray
) -> float:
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
    k0, k1, s_lin, h, one_minus_h = (
        plane[LAW_K0],
        plane[LAW_K1],
        plane[LAW_S],
        plane[LAW_H],
        plane[LAW_ONE_MINUS_H],
    )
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
def friction_law(
    plane: np.ndarray,
    normal: float,
    t0: float,
    t1: float,
    t2: float,
    frame: np.ndarray,
    turn: np.ndarray,
    state: np.ndarray,
    rate: np.ndarray,
    row: np.ndarray,
) -> None:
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
    row[PAIR_FRICTION], row[PAIR_FRICTION + 1], row[PAIR_FRICTION + 2] = (
        -mu * q0,
        -mu * q1,
        -mu * q2,
    )
    if nf > _TINY:
        row[PAIR_BRISTLE_ENERGY] = 0.5 * mu * slip * q2sum / nf
        row[PAIR_FRICTION_LOSS] = mu * q2sum * (speed + 0.5 * slip * abs(load_rate) / nf) / nf
    else:
        row[PAIR_BRISTLE_ENERGY] = row[PAIR_FRICTION_LOSS] = 0.0
