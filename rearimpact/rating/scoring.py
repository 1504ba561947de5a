"""The rules that turn measured values into points or a rating, from a protocol's data.

Every measure is a magnitude for which lower is better (:mod:`rearimpact.rating.measures`).

- :func:`sliding_points`: full points at or below the higher performance limit, none at or
  above the lower one, linear between (equal limits: a step, full only below the limit).
  The same rule scores a height, whose higher limit lies above its lower one.
- :func:`reaches`: a value at or past a capping limit; a contact that never starts
  (``None``) reaches any limit on its start time.
- :func:`score_pulse`: Euro NCAP, one pulse: the sum of its criteria's points, 0 when a
  criterion without a group reaches its capping limit, or every member of a capping group
  reaches its own.
- :func:`points_geometry`: Euro NCAP, the worse test-position rule plus the
  lowest/rearmost credit, at most ``max_points``.
- :func:`iihs_rating`: the seat-design pass (any test met), the neck-force class, the
  dynamic rating from the table, the geometry zone, the overall rating (the worse of
  geometry and dynamic; untested geometry rated ``untested``).
"""

from __future__ import annotations

from dataclasses import dataclass

from rearimpact.rating.protocol import RATINGS, Criterion, PointsGeometry, RatingRules


def sliding_points(value: float, higher: float, lower: float, max_points: float) -> float:
    """Return the points of ``value`` on the scale from ``higher`` (full) to ``lower`` (none)."""
    if higher == lower:
        return max_points if value < higher else 0.0
    fraction = (lower - value) / (lower - higher)
    return max_points * min(1.0, max(0.0, fraction))


def reaches(value: float | None, limit: float) -> bool:
    """Return whether ``value`` is at or past ``limit`` (``None``: a contact never made)."""
    return value is None or value >= limit


@dataclass(frozen=True)
class Scored:
    """One criterion's outcome: its value [its unit], time [s], points and capping."""

    criterion: Criterion
    value: float | None
    time: float | None
    points: float | None
    reaches_capping: bool


def score_criterion(criterion: Criterion, value: float | None, time: float | None) -> Scored:
    """Return ``criterion``'s points (None if unscored) and whether it reaches its capping limit."""
    points = None
    if criterion.scored:
        points = sliding_points(
            0.0 if value is None else value,
            criterion.higher_limit,
            criterion.lower_limit,
            criterion.max_points,
        )
    capping = criterion.capping_limit is not None and reaches(value, criterion.capping_limit)
    return Scored(criterion, value, time, points, capping)


@dataclass(frozen=True)
class PulseScore:
    """One pulse's points: the raw sum, what capped it, and the points it scores."""

    scored: tuple[Scored, ...]
    raw_points: float
    capped_by: tuple[str, ...]
    max_points: float

    @property
    def points(self) -> float:
        """The pulse's points: 0 when capped, else the raw sum (at most ``max_points``)."""
        return 0.0 if self.capped_by else min(self.raw_points, self.max_points)


def score_pulse(scored: tuple[Scored, ...], max_points: float) -> PulseScore:
    """Return the score of one pulse from its criteria's outcomes (module docstring)."""
    raw = sum(s.points for s in scored if s.points is not None)
    capped = [
        s.criterion.name for s in scored if s.reaches_capping and s.criterion.capping_group is None
    ]
    groups: dict[str, list[bool]] = {}
    for s in scored:
        if s.criterion.capping_group is not None:
            groups.setdefault(s.criterion.capping_group, []).append(s.reaches_capping)
    capped += [group for group, members in groups.items() if all(members)]
    return PulseScore(scored, raw, tuple(capped), max_points)


@dataclass(frozen=True)
class GeometryScore:
    """Euro NCAP geometry: each test-position rule's score (0-1), the credit, the points."""

    rules: dict[str, float]
    test_position: float
    credit: float
    points: float


def points_geometry(geometry: PointsGeometry, measured: dict[str, float]) -> GeometryScore:
    """Return the geometry score of a seat whose one position is ``measured`` [mm].

    The simulated seat has one head-restraint position: it is the test position and the
    lowest, rearmost one, and every front seat is this seat.
    """
    rules = {
        rule.name: sliding_points(measured[rule.measure], rule.higher_limit, rule.lower_limit, 1.0)
        for rule in geometry.test_position
    }
    test = min(rules.values())
    low = geometry.lowest_rearmost
    meets = (
        measured["effective_height"] >= low.height_at_least
        and measured["backset"] <= low.backset_at_most
    )
    credit = low.credit if meets else 0.0
    return GeometryScore(rules, test, credit, min(geometry.max_points, test + credit))


@dataclass(frozen=True)
class IihsRating:
    """The IIHS outcome: seat design pass, neck class, dynamic, geometry and overall ratings."""

    seat_design_pass: bool
    neck_force: str
    dynamic: str
    geometry: str
    overall: str
    tested: bool


def neck_class(rules: RatingRules, shear: float, tension: float) -> str:
    """Return the first neck-force class whose limits both values meet, else the last."""
    return next(
        (name for name, fx, fz in rules.neck_classes if shear <= fx and tension <= fz),
        rules.neck_otherwise,
    )


def geometry_zone(rules: RatingRules, backset: float, below_head_top: float) -> str:
    """Return the first geometry zone whose limits both values meet, else the last."""
    return next(
        (rating for rating, b, h in rules.zones if backset <= b and below_head_top <= h),
        rules.zone_otherwise,
    )


def iihs_rating(
    rules: RatingRules, values: dict[str, float | None], backset: float, below_head_top: float
) -> IihsRating:
    """Return the IIHS rating of a seat.

    Args:
        rules: the protocol's rating rules.
        values: the criteria's values by name (``None``: no head-restraint contact).
        backset: measured backset [mm].
        below_head_top: measured distance from the head top down to the restraint top [mm].
    """
    passed = any(
        values[name] is not None and values[name] <= at_most for name, at_most in rules.seat_design
    )
    neck = neck_class(rules, values[rules.shear] or 0.0, values[rules.tension] or 0.0)
    dynamic = rules.dynamic[passed][neck]
    zone = geometry_zone(rules, backset, below_head_top)
    tested = zone in rules.tested_geometry
    overall = max(zone, dynamic, key=RATINGS.index) if tested else rules.untested
    return IihsRating(passed, neck, dynamic, zone, overall, tested)
