"""Rating protocols as data: one TOML file per protocol version in ``rearimpact/data/protocols``.

:func:`load_protocol` reads a file strictly into a frozen :class:`Protocol`: every key is
checked, and an error is one line naming the file, the dotted key, the bad value and what
is allowed (:class:`~rearimpact.exceptions.ProtocolError`). A new protocol version is a new
file; the shipped ones are listed by :func:`protocol_names`. Layout::

    [protocol]
    name = "euroncap-2026"         # the --protocol name; the file is <name>.toml
    title = "..."
    document = "..."               # the protocol document it encodes
    kind = "points"                # "points" (Euro NCAP) or "rating" (IIHS)
    max_points = 4.0               # kind "points" only
    source = "..."
    checked = false                # read in the protocol document itself?

    [pulses.medium]                # one table per pulse the protocol runs
    scenario_pulse = "euroncap_medium"   # the scenario [pulse] shape that is this pulse
    max_points = 1.5               # kind "points" only
    source = "..."
    checked = false

    [[criteria]]                   # one per criterion and pulse
    pulse = "medium"
    name = "NIC"
    measure = "nic"                # rearimpact.rating.measures.MEASURES
    cfc = 60                       # filtered measures only: 60, 180, 600, 1000
    window = "t_hrc_end"           # or "record"
    frame = "sensor"               # framed measures only (nic, t1_x_acceleration): the
                                   # accelerations' frame, "sensor" or "vehicle"
    frame_source = "..."           # where the protocol states that frame
    higher_limit = 11.0            # full points at or below (scored criteria)
    lower_limit = 24.0             # no points at or above
    capping_limit = 27.0           # reaching it gives the pulse 0 points (optional)
    capping_group = "..."          # caps only when every member of the group reaches its limit
    max_points = 0.5               # scored criteria
    source = "..."
    checked = false

Kind ``"points"`` adds ``[geometry]`` (``max_points``, ``[[geometry.test_position]]`` sliding
rules on ``effective_height`` / ``backset`` [mm] combined by the worse, and
``[geometry.lowest_rearmost]``) and ``[[modifiers]]``. Kind ``"rating"`` adds
``[seat_design]``, ``[neck_force]``, ``[dynamic_rating]``, ``[geometry]`` zones and
``[overall]`` (see ``iihs-2008.toml`` and :mod:`rearimpact.rating.scoring`).
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rearimpact.checks import is_number
from rearimpact.exceptions import ProtocolError, ScenarioError
from rearimpact.rating.measures import FILTER_CLASSES, FRAMES, MEASURES, WINDOWS
from rearimpact.toml_reader import MISSING, Table, is_name, read_toml

PROTOCOL_DIR = Path(__file__).resolve().parents[1] / "data" / "protocols"
KINDS = ("points", "rating")
RATINGS = ("good", "acceptable", "marginal", "poor")
"""The IIHS ratings, best first."""
NECK_CLASSES = ("low", "moderate", "high")


@dataclass(frozen=True)
class Provenance:
    """Where a value comes from and whether it was read in the protocol document itself."""

    source: str
    checked: bool


@dataclass(frozen=True)
class PulseSpec:
    """One pulse the protocol runs: its name, the scenario pulse shape, its points."""

    name: str
    scenario_pulse: str
    max_points: float | None
    provenance: Provenance


@dataclass(frozen=True)
class Criterion:
    """One criterion on one pulse (module docstring); limits ``None`` where there are none."""

    pulse: str
    name: str
    measure: str
    cfc: int | None
    window: str
    higher_limit: float | None
    lower_limit: float | None
    capping_limit: float | None
    capping_group: str | None
    max_points: float
    provenance: Provenance
    frame: str | None = None
    frame_source: str | None = None

    @property
    def unit(self) -> str:
        """The unit of the value (its measure's)."""
        return MEASURES[self.measure].unit

    @property
    def scored(self) -> bool:
        """Whether the criterion earns points (has a sliding scale)."""
        return self.higher_limit is not None


@dataclass(frozen=True)
class SlidingRule:
    """A geometry quantity on a sliding scale [mm] (equal limits: a step, the limit scoring 0)."""

    name: str
    measure: str
    higher_limit: float
    lower_limit: float
    provenance: Provenance


@dataclass(frozen=True)
class LowestRearmost:
    """The credit per front seat whose lowest, rearmost restraint meets both limits [mm]."""

    height_at_least: float
    backset_at_most: float
    credit: float
    front_seats: int
    provenance: Provenance


@dataclass(frozen=True)
class PointsGeometry:
    """Euro NCAP's geometry score: the worse test-position rule plus the lowest/rearmost credit."""

    max_points: float
    test_position: tuple[SlidingRule, ...]
    lowest_rearmost: LowestRearmost
    provenance: Provenance


@dataclass(frozen=True)
class Modifier:
    """A modifier of the score: its points and the rule that applies it."""

    name: str
    points: float
    rule: str
    provenance: Provenance


@dataclass(frozen=True)
class RatingRules:
    """IIHS: seat design, neck-force classes, the dynamic table, geometry zones, overall."""

    seat_design: tuple[tuple[str, float], ...]
    seat_design_provenance: Provenance
    shear: str
    tension: str
    neck_classes: tuple[tuple[str, float, float], ...]
    neck_otherwise: str
    neck_provenance: Provenance
    dynamic: dict[bool, dict[str, str]]
    dynamic_provenance: Provenance
    zones: tuple[tuple[str, float, float], ...]
    zone_otherwise: str
    zones_provenance: Provenance
    tested_geometry: tuple[str, ...]
    untested: str
    overall_provenance: Provenance


@dataclass(frozen=True)
class Protocol:
    """A rating protocol read from its file (module docstring)."""

    path: Path
    name: str
    title: str
    document: str
    kind: str
    max_points: float | None
    provenance: Provenance
    pulses: dict[str, PulseSpec]
    criteria: tuple[Criterion, ...]
    geometry: PointsGeometry | None = None
    modifiers: tuple[Modifier, ...] = ()
    rules: RatingRules | None = None

    def pulse_of_shape(self, shape: str) -> PulseSpec | None:
        """Return the protocol pulse whose scenario pulse is ``shape``, or None."""
        return next((p for p in self.pulses.values() if p.scenario_pulse == shape), None)

    def criteria_of(self, pulse: str) -> tuple[Criterion, ...]:
        """Return the criteria of ``pulse``, in file order."""
        return tuple(c for c in self.criteria if c.pulse == pulse)

    def criterion(self, pulse: str, name: str) -> Criterion:
        """Return the criterion ``name`` of ``pulse``."""
        return next(c for c in self.criteria if c.pulse == pulse and c.name == name)


def protocol_names() -> tuple[str, ...]:
    """Return the names of the shipped protocols (the files' stems), sorted."""
    return tuple(sorted(p.stem for p in PROTOCOL_DIR.glob("*.toml")))


ALIASES = {"iihs": "iihs-2008", "euroncap": "euroncap-2026"}
"""Short ``--protocol`` names and the shipped version each means."""


def load_protocol(name_or_path: str | Path) -> Protocol:
    """Read a shipped protocol by name (or alias in :data:`ALIASES`) or a protocol file.

    Raises:
        ProtocolError: an unknown name (the message lists the known ones), or a bad file:
            one line naming the file, the key and what is allowed.
    """
    text = str(name_or_path)
    name = ALIASES.get(text, text)
    path = PROTOCOL_DIR / f"{name}.toml" if name in protocol_names() else Path(text)
    if not (path.suffix == ".toml" and path.is_file()):
        known = ", ".join((*protocol_names(), *ALIASES))
        raise ProtocolError(
            f"--protocol {text}: no such protocol; allowed: {known}, or a protocol TOML file"
        )
    with _as_protocol_error():
        return _read(path.resolve())


@contextmanager
def _as_protocol_error() -> Iterator[None]:
    try:
        yield
    except ScenarioError as exc:
        raise ProtocolError(str(exc)) from None


def _number(
    table: Table, key: str, default: Any = MISSING, low: float | None = None
) -> float | None:
    """Read a finite number (at least ``low``); ``None`` when absent and the default is None."""
    value = table.raw(key, default)
    if value is None and default is None:
        return None
    if not is_number(value) or (low is not None and value < low):
        raise table.fail(
            key, value, "allowed: a finite number" + ("" if low is None else f" >= {low:g}")
        )
    return float(value)


def _provenance(table: Table) -> Provenance:
    source = table.string("source")
    checked = table.raw("checked")
    if not isinstance(checked, bool):
        raise table.fail(
            "checked", checked, "allowed: true or false (read in the protocol document itself?)"
        )
    return Provenance(source, checked)


def _array(top: Table, key: str, default: Any = MISSING) -> list[Table]:
    """Read an array of tables, each as a :class:`Table` named ``key[i]``."""
    value = top.raw(key, default)
    if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
        raise top.fail(key, value, "allowed: an array of tables")
    return [Table(top.path, f"{top.key(key)}[{i}]", v) for i, v in enumerate(value)]


def _read(path: Path) -> Protocol:
    top = Table(path, "", read_toml(path))
    head = top.table("protocol")
    name = head.string("name")
    if name != path.stem:
        raise head.fail(
            "name", name, f"allowed: the file's stem {path.stem!r} (the name selects the file)"
        )
    title, document = head.string("title"), head.string("document")
    kind = head.string("kind", choices=KINDS)
    max_points = _number(head, "max_points", low=0.0) if kind == "points" else None
    provenance = _provenance(head)
    head.done()
    pulses = _pulses(top.table("pulses"), kind)
    criteria = tuple(_criterion(t, pulses, kind) for t in _array(top, "criteria"))
    _check_groups(path, criteria)
    extra: dict[str, Any] = {}
    if kind == "points":
        extra["geometry"] = _points_geometry(top.table("geometry"))
        extra["modifiers"] = tuple(_modifier(t) for t in _array(top, "modifiers", []))
        _check_points(path, max_points, pulses, criteria, extra["geometry"].max_points)
    else:
        extra["rules"] = _rating_rules(top, pulses, criteria)
    top.done()
    return Protocol(
        path, name, title, document, kind, max_points, provenance, pulses, criteria, **extra
    )


def _pulses(table: Table, kind: str) -> dict[str, PulseSpec]:
    from rearimpact.pulses.standard_pulses import STANDARD_PULSES

    if not table.data:
        raise ProtocolError(f"{table.path}: [pulses] is empty; allowed: one table per pulse")
    out = {}
    for name in list(table.data):
        if not is_name(name):
            raise table.fail(name, name, "allowed: a plain pulse name")
        sub = table.table(name)
        shape = sub.string("scenario_pulse", choices=tuple(STANDARD_PULSES))
        twin = next((p.name for p in out.values() if p.scenario_pulse == shape), None)
        if twin is not None:
            raise sub.fail(
                "scenario_pulse",
                shape,
                f"allowed: a shape no other pulse runs (pulses.{twin} runs it)",
            )
        points = _number(sub, "max_points", low=0.0) if kind == "points" else None
        out[name] = PulseSpec(name, shape, points, _provenance(sub))
        sub.done()
    table.done()
    return out


def _criterion(table: Table, pulses: dict[str, PulseSpec], kind: str) -> Criterion:
    pulse = table.string("pulse", choices=tuple(pulses))
    name = table.string("name")
    measure = table.string("measure", choices=tuple(MEASURES))
    if MEASURES[measure].filtered:
        cfc = table.raw("cfc")
        if cfc not in FILTER_CLASSES or isinstance(cfc, bool):
            raise table.fail("cfc", cfc, "allowed: one of " + ", ".join(map(str, FILTER_CLASSES)))
    else:
        cfc = table.raw("cfc", None)
        if cfc is not None:
            raise table.fail("cfc", cfc, f"allowed: none (measure {measure} is not filtered)")
    window = table.string("window", choices=WINDOWS)
    frame = frame_source = None
    if MEASURES[measure].framed:
        frame = table.string("frame", choices=tuple(FRAMES))
        frame_source = table.string("frame_source")
    elif table.raw("frame", None) is not None:
        raise table.fail(
            "frame", table.raw("frame"), f"allowed: none (measure {measure} reads no acceleration)"
        )
    higher = _number(table, "higher_limit", None)
    lower = _number(table, "lower_limit", None)
    if (higher is None) != (lower is None):
        raise table.fail(
            "higher_limit" if higher is None else "lower_limit",
            None,
            "allowed: both higher_limit and lower_limit, or neither",
        )
    if higher is not None and not higher < lower:
        raise table.fail("lower_limit", lower, f"allowed: a number > higher_limit = {higher:g}")
    capping = _number(table, "capping_limit", None)
    if capping is not None and lower is not None and capping < lower:
        raise table.fail("capping_limit", capping, f"allowed: >= lower_limit = {lower:g}")
    group = table.string("capping_group", None)
    if group is not None and capping is None:
        raise table.fail("capping_group", group, "allowed: only with a capping_limit")
    points = _number(table, "max_points", 0.0, low=0.0)
    if (points > 0.0) != (higher is not None) and kind == "points":
        raise table.fail(
            "max_points",
            points,
            "allowed: > 0 exactly when the criterion has higher and lower limits",
        )
    criterion = Criterion(
        pulse,
        name,
        measure,
        cfc,
        window,
        higher,
        lower,
        capping,
        group,
        points,
        _provenance(table),
        frame,
        frame_source,
    )
    table.done()
    return criterion


def _check_groups(path: Path, criteria: tuple[Criterion, ...]) -> None:
    seen: set[tuple[str, str]] = set()
    for c in criteria:
        if (c.pulse, c.name) in seen:
            raise ProtocolError(
                f"{path}: criteria: {c.name!r} twice on pulse {c.pulse!r}; "
                "allowed: one entry per criterion and pulse"
            )
        seen.add((c.pulse, c.name))
    groups: dict[tuple[str, str], int] = {}
    for c in criteria:
        if c.capping_group is not None:
            groups[(c.pulse, c.capping_group)] = groups.get((c.pulse, c.capping_group), 0) + 1
    lonely = [key for key, count in groups.items() if count < 2]
    if lonely:
        raise ProtocolError(
            f"{path}: criteria: capping_group {lonely[0][1]!r} on pulse "
            f"{lonely[0][0]!r} has one member; allowed: two or more"
        )


def _check_points(
    path: Path,
    max_points: float,
    pulses: dict[str, PulseSpec],
    criteria: tuple[Criterion, ...],
    geometry: float,
) -> None:
    """Each pulse's criteria add up to its points, and the pulses and geometry to the total."""
    for pulse in pulses.values():
        total = sum(c.max_points for c in criteria if c.pulse == pulse.name)
        if abs(total - pulse.max_points) > 1e-9:
            raise ProtocolError(
                f"{path}: pulses.{pulse.name}.max_points = "
                f"{pulse.max_points:g}; allowed: the sum of its criteria's "
                f"max_points, {total:g}"
            )
    total = sum(p.max_points for p in pulses.values()) + geometry
    if abs(total - max_points) > 1e-9:
        raise ProtocolError(
            f"{path}: protocol.max_points = {max_points:g}; allowed: the "
            f"pulses' and the geometry's max_points together, {total:g}"
        )


def _points_geometry(table: Table) -> PointsGeometry:
    max_points = _number(table, "max_points", low=0.0)
    rules = []
    positions = _array(table, "test_position")
    if not positions:
        raise table.fail(
            "test_position", [], "allowed: one or more [[geometry.test_position]] rules"
        )
    for sub in positions:
        name = sub.string("name")
        measure = sub.string("measure", choices=("effective_height", "backset"))
        higher, lower = _number(sub, "higher_limit"), _number(sub, "lower_limit")
        rules.append(SlidingRule(name, measure, higher, lower, _provenance(sub)))
        sub.done()
    low = table.table("lowest_rearmost")
    seats = low.raw("front_seats")
    if not isinstance(seats, int) or isinstance(seats, bool) or seats < 1:
        raise low.fail("front_seats", seats, "allowed: an integer >= 1")
    lowest = LowestRearmost(
        _number(low, "height_at_least"),
        _number(low, "backset_at_most"),
        _number(low, "credit", low=0.0),
        seats,
        _provenance(low),
    )
    low.done()
    geometry = PointsGeometry(max_points, tuple(rules), lowest, _provenance(table))
    table.done()
    return geometry


def _modifier(table: Table) -> Modifier:
    modifier = Modifier(
        table.string("name"), _number(table, "points"), table.string("rule"), _provenance(table)
    )
    table.done()
    return modifier


def _rating_rules(
    top: Table, pulses: dict[str, PulseSpec], criteria: tuple[Criterion, ...]
) -> RatingRules:
    if len(pulses) != 1:
        raise ProtocolError(
            f'{top.path}: [pulses] has {len(pulses)} pulses; allowed: one for kind = "rating"'
        )
    names = tuple(c.name for c in criteria)
    design = top.table("seat_design")
    tests = []
    for sub in _array(design, "pass_if_any"):
        tests.append((sub.string("criterion", choices=names), _number(sub, "at_most")))
        sub.done()
    design_provenance = _provenance(design)
    design.done()
    neck = top.table("neck_force")
    shear, tension = neck.string("shear", choices=names), neck.string("tension", choices=names)
    classes = []
    for sub in _array(neck, "classes"):
        classes.append(
            (
                sub.string("name", choices=NECK_CLASSES),
                _number(sub, "shear_at_most"),
                _number(sub, "tension_at_most"),
            )
        )
        sub.done()
    otherwise = neck.string("otherwise", choices=NECK_CLASSES)
    _check_ladder(
        neck, "classes", [c[0] for c in classes], otherwise, NECK_CLASSES, [c[1:] for c in classes]
    )
    neck_provenance = _provenance(neck)
    neck.done()
    table = top.table("dynamic_rating")
    dynamic = {}
    for passed, key in ((True, "pass"), (False, "fail")):
        row = table.table(key)
        dynamic[passed] = {c: row.string(c, choices=RATINGS) for c in NECK_CLASSES}
        row.done()
    dynamic_provenance = _provenance(table)
    table.done()
    geometry = top.table("geometry")
    zones = []
    for sub in _array(geometry, "zones"):
        zones.append(
            (
                sub.string("rating", choices=RATINGS),
                _number(sub, "backset_at_most"),
                _number(sub, "below_head_top_at_most"),
            )
        )
        sub.done()
    zone_otherwise = geometry.string("otherwise", choices=RATINGS)
    _check_ladder(
        geometry, "zones", [z[0] for z in zones], zone_otherwise, RATINGS, [z[1:] for z in zones]
    )
    zones_provenance = _provenance(geometry)
    geometry.done()
    overall = top.table("overall")
    tested = overall.raw("tested_geometry")
    if not isinstance(tested, list) or not tested or any(r not in RATINGS for r in tested):
        raise overall.fail("tested_geometry", tested, f"allowed: a list from {', '.join(RATINGS)}")
    untested = overall.string("untested", choices=RATINGS)
    overall.string("rule", choices=("worse of geometry and dynamic",))
    overall_provenance = _provenance(overall)
    overall.done()
    return RatingRules(
        tuple(tests),
        design_provenance,
        shear,
        tension,
        tuple(classes),
        otherwise,
        neck_provenance,
        dynamic,
        dynamic_provenance,
        tuple(zones),
        zone_otherwise,
        zones_provenance,
        tuple(tested),
        untested,
        overall_provenance,
    )


def _check_ladder(
    table: Table,
    key: str,
    names: list[str],
    otherwise: str,
    order: tuple[str, ...],
    limits: list[tuple[float, ...]],
) -> None:
    """Check IIHS classes or zones: each of ``order`` once, in order, limits increasing.

    ``otherwise`` is the last of ``order``; every limit rises from one entry to the next.

    Raises:
        ProtocolError: one line naming the key, the bad value and what is allowed.
    """
    wanted = list(order)
    if names + [otherwise] != wanted:
        raise table.fail(
            key,
            names + [otherwise],
            f"allowed: each of {', '.join(order)} once, in that order ({key} then otherwise)",
        )
    for k in range(1, len(limits)):
        if not all(a < b for a, b in zip(limits[k - 1], limits[k], strict=True)):
            raise table.fail(
                f"{key}[{k}]",
                list(limits[k]),
                f"allowed: every limit above the one of {key}[{k - 1}], {list(limits[k - 1])}",
            )
