"""Scenario files: TOML describing one complete run, parsed once into frozen records.

Layout (every key optional unless marked; paths relative to the scenario file)::

    name = "viano_22deg"            # default: the file stem; letters, digits, _ - .
    description = "..."

    [occupant]                              # default: the 50th-percentile male
    urdf = "../urdf/occupant_50m.urdf"     # default: the shipped urdf/occupant_50m.urdf
    joints = "calibrated"                   # or "literature", or a joints TOML path

    [simulation]
    duration = 0.3                          # [s] after the pulse starts
    output_interval = 1e-4                  # [s]
    settle_time = 0.4                       # [s] of settling before t = 0

    [integrator]                            # see IntegratorSettings
    method = "rk4"                          # or "dopri5"
    step = 1e-4                             # [s]

    [pulse]                                 # required
    shape = "half_sine"   # triangle, trapezoid, table, euroncap_low/medium/high
                          # table: file = "x.csv" (time_s, accel_g or accel_m_s2), or with
                          # columns = ["time_ms", "a"], units = ["ms", "mm/ms^2"]
    peak_g = 10.0         # exactly two of peak_g (0, 100] [g], duration [0.001, 1] [s],
    delta_v = 4.2         # delta_v (0, 30] [m/s]; the derived third must be in range too

    [rig]                                   # hold part of the occupant on the sled
    held = "chest"                          # link role or link name: rearimpact/model/rig.py
    pitch_deg = 0.0                         # [deg] about +y from the zero posture, + forward
                                            # (without [seat]; a rig has no seat unless
                                            # the file has a [seat] table)

    [seat]                                  # see SeatSpec
    back_angle_deg = 22.0

    [seat.recliner]                         # a yielding seatback: rearimpact/forces/recliner.py
    yield_moment = 1500.0                   # [N·m]
    stiffness = 8000.0                      # [N·m/rad]
    unloading_stiffness = 20000.0           # [N·m/rad]

    [posture]
    head_level = true                       # or false, or a fraction of the recline in [0, 1]
    knee_left = 10.0                        # [deg]; spherical: [x, y, z] rotation vector

    [contact]
    law_per = "segment"                     # or "sphere": Huang's law per segment-plane
                                            # pair (default) or per sphere (PlaneContact)
    [contact.seat_pan]                      # seat_pan, seatback, headrest, floor
    K0 = 48570.0                            # law keys: K0 K1 S E mu c v_switch
                                            # slip_distance damping_depth thickness
                                            # frame_stiffness
    links = ["pelvis", "thigh_left", "thigh_right"]   # link roles or link names

    [belts.lap]
    k_strain = 140000.0                     # [N per unit strain]
    slack = 0.05                            # [m]
    path = [{ anchor = [-0.1, 0.25, -0.1] }, { link = "pelvis", point = [0.1, 0.14, 0.0] },
            { link = "pelvis", point = [0.1, -0.14, 0.0] }, { anchor = [-0.1, -0.25, -0.1] }]

    [joints.neck.y]                         # values replacing the joint set's: see
    k1_neg = 40.0                           # rearimpact.model.joint_laws.read_law_values

    [springs.tether]                        # see rearimpact/forces/spring.py
    from = { link = "head", point = [-0.1, 0.0, 0.05] }
    to = { anchor = [-0.35, 0.0, 0.85] }
    stiffness = 2.0e4                       # [N/m]

    Every table of :data:`~rearimpact.forces.registry.ELEMENT_TYPES` (``belts``,
    ``springs``) is read by its element type; element names are unique in a scenario.

A scenario may start from another file: ``base = "bases/huang1998.toml"`` (top level,
relative to the file that writes it) takes the base's tables and lets the child override
them key by key (sub-tables recursively; arrays and other values replace whole). Relative
paths (``occupant.urdf``, ``occupant.joints``, ``pulse.file``) resolve against the file
that wrote them; a base may itself name a base, and a cycle is refused (see
:func:`read_scenario_data`).

Any unknown key, wrong type or out-of-range value raises ScenarioError naming the file,
the key, the value and what is allowed. The ranges and cross-field rules are the records'
own (their ``__post_init__``, :mod:`rearimpact.checks`): this reader checks keys, types and
names and names the file and dotted key in a record's error, so a :class:`Scenario` built
or ``replace``d in Python is refused with the same message tail. ``name`` (it names the
output folder), element names, link names and posture joint keys are plain names
(:data:`~rearimpact.checks.NAME_RULE`); the pulse ranges and the directions the model
supports are in :mod:`rearimpact.pulses.limits` and ``scenarios/README.md``.

Link and joint names (contact ``links``, a belt point's ``link``, ``[posture]`` keys) may
be roles (:mod:`rearimpact.model.roles`): at build a role means the link or joint the
occupant's URDF maps it to, so a scenario that names roles runs any occupant.
"""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass, field
from pathlib import Path

from rearimpact.checks import FieldError, Span, check_number
from rearimpact.config.integrator_settings import IntegratorSettings
from rearimpact.exceptions import ScenarioError
from rearimpact.forces.contact_law import SEAT_PAN, SEATBACK, ContactLaw
from rearimpact.forces.plane_contact import LAW_PER
from rearimpact.forces.registry import ELEMENT_TYPES
from rearimpact.model.joint_laws import (
    LawValues,
    load_joint_laws,
    read_law_values,
    with_law_values,
)
from rearimpact.model.rig import RigSpec
from rearimpact.model.seat import Posture, SeatSpec
from rearimpact.pulses.analytic import make_pulse
from rearimpact.pulses.limits import PULSE_LIMITS
from rearimpact.pulses.pulse import Pulse
from rearimpact.pulses.standard_pulses import STANDARD_PULSES
from rearimpact.pulses.tabulated import ACCEL_UNITS, TIME_UNITS, Tabulated
from rearimpact.shipped import default_occupant, scenario_file
from rearimpact.toml_reader import (
    NAME_RULE,
    Table,
    is_file,
    is_name,
    printable,
    read_toml,
    show,
)

DATA = Path(__file__).resolve().parents[1] / "data"
JOINT_SETS = {
    "calibrated": DATA / "joints_calibrated.toml",
    "literature": DATA / "joints.toml",
    "human": DATA / "joints_human.toml",
}
"""The shipped joint sets an ``[occupant] joints`` value may name: the Hybrid III corridor
neck fitted to Huang (1998) (``calibrated``) or as published (``literature``), and the
human neck (``human``, docs/neck.md); every other joint the same in all three."""
ANALYTIC_SHAPES = ("half_sine", "triangle", "trapezoid")
SHAPE_PARAMETERS = ("peak_fraction", "rise_fraction", "fall_fraction")
PULSE_SHAPES = (*ANALYTIC_SHAPES, "table", *STANDARD_PULSES)

HEADREST = ContactLaw(
    K0=48_570.0, K1=0.0, S=0.02, E=0.56, mu=0.3, thickness=0.05, frame_stiffness=70_000.0
)
"""Headrest law: not in Huang (1998); foam of finite thickness on a frame.

The foam is Table 2's seat foam without its quadratic hardening (``K1 = 0``): linear
``K0``, hysteresis ``E``, over a 50 mm ``thickness`` (an assumption: no head-restraint
foam force-deflection or thickness data were found), so it pushes at most
``K0·thickness`` = 2.4 kN before it reaches the frame. The frame (posts and their mounts)
adds ``frame_stiffness`` = 70 kN/m beyond: the stiffest round value with which this
head restraint meets FMVSS 202a S4.2.5 (49 CFR 571.202a; a 6.8 kg headform at 24.1 km/h,
152 J, must not exceed 80 g for more than 3 ms): the foam takes 61 J at up to 2.43 kN,
the rest is stopped within 24 mm more at 5.26 kN (78.8 g) without the foam's damping,
which absorbs some earlier and lowers the peak (tests/test_headrest_foam.py). Lower
friction than the seat (vinyl-covered headrest). The seat foam with its unlimited
hardening, the earlier headrest, exceeds 80 g for several milliseconds on that test."""

FLOOR = ContactLaw(K0=48_570.0, K1=32_246_220.0, S=0.02, E=0.56, mu=0.6)
"""Floor and toe board: not in Huang (1998); the seat-pan law of Table 2 (a carpeted,
padded floor) with the friction of rubber soles on carpet, so the feet rest."""

CONTACT_DEFAULTS: dict[str, tuple[ContactLaw, tuple[str, ...]]] = {  # links: link roles
    "seat_pan": (SEAT_PAN, ("pelvis", "thigh_left", "thigh_right")),
    "seatback": (SEATBACK, ("pelvis", "mid_torso", "chest", "upper_arm_left", "upper_arm_right")),
    "headrest": (HEADREST, ("head",)),
    "floor": (FLOOR, ("foot_left", "foot_right")),
}


@dataclass(frozen=True)
class ContactSpec:
    """One seat plane's contact law and the links whose spheres touch it."""

    law: ContactLaw
    links: tuple[str, ...]

    def __post_init__(self) -> None:
        links = self.links
        if not (isinstance(links, list | tuple) and links and all(map(is_name, links))):
            raise FieldError(
                "contact", "links", links, f"a non-empty list of link names ({NAME_RULE})"
            )
        object.__setattr__(self, "links", tuple(links))


RUN_SPANS = {
    "duration": Span(0.0, 5.0, "s", lo_open=True),
    "output_interval": Span(1e-6, 0.01, "s"),
    "settle_time": Span(0.0, 5.0, "s"),
}
"""Allowed run length, output interval and settling time [s] (``[simulation]``)."""
STEP_CAPS = {
    "step": Span(0.0, 0.01, "s", lo_open=True),
    "rtol": Span(0.0, 0.1, lo_open=True),
    "atol": Span(0.0, 0.1, lo_open=True),
    "max_step": Span(0.0, 0.05, "s", lo_open=True),
    "min_step": Span(0.0, 1e-3, "s", lo_open=True),
}
"""Largest integrator settings a scenario of the occupant allows: beyond them the stiff
contacts and joint stops are not resolved (the integrator itself takes any value > 0)."""


@dataclass(frozen=True)
class Scenario:
    """A complete, validated run description (see the module docstring for the file)."""

    path: Path
    name: str
    description: str
    occupant: Path
    joints: Path
    pulse: Pulse
    duration: float = 0.3
    output_interval: float = 1e-4
    settle_time: float = 0.4
    integrator: IntegratorSettings = IntegratorSettings()
    seat: SeatSpec = SeatSpec()
    posture: Posture = Posture()
    contacts: dict[str, ContactSpec] = field(default_factory=dict)
    elements: dict[str, tuple] = field(default_factory=dict)
    """The specs of each element type's table (:data:`~rearimpact.forces.registry.ELEMENT_TYPES`),
    every registered table present (empty when the file has none)."""
    contact_law_per: str = "segment"
    """``[contact] law_per``: Huang's law per ``"sphere"`` or per ``"segment"``-plane pair
    (:data:`~rearimpact.forces.plane_contact.LAW_PER`)."""
    joint_values: LawValues = ()
    """Values of the ``[joints]`` table replacing those of the joint set ``joints``."""
    rig: RigSpec | None = None
    """``[rig]``: the body held on the sled (:mod:`rearimpact.model.rig`); ``None`` for an
    occupant seated free."""

    def __getattr__(self, name: str) -> tuple:
        """Return the specs of the element table ``name`` (``scenario.belts``)."""
        if name in ELEMENT_TYPES and "elements" in self.__dict__:
            return self.elements[name]
        raise AttributeError(f"'Scenario' object has no attribute {name!r}")

    def __post_init__(self) -> None:
        if not is_name(self.name):
            raise FieldError(
                "scenario",
                "name",
                self.name,
                f"a name of {NAME_RULE}, as it names the output folder",
            )
        for key, span in RUN_SPANS.items():
            value = check_number("scenario", f"simulation.{key}", getattr(self, key), span)
            object.__setattr__(self, key, value)
        for key, span in STEP_CAPS.items():
            check_number("scenario", f"integrator.{key}", getattr(self.integrator, key), span)
        steps = round(self.duration / self.output_interval)
        if steps < 1 or abs(steps * self.output_interval - self.duration) > 1e-9 * self.duration:
            raise FieldError(
                "scenario",
                "simulation.output_interval",
                self.output_interval,
                f"a value that divides simulation.duration = {self.duration} into a whole "
                "number of samples",
            )
        if self.contact_law_per not in LAW_PER:
            raise FieldError(
                "scenario", "contact.law_per", self.contact_law_per, f"one of {', '.join(LAW_PER)}"
            )
        defaults = {name: ContactSpec(*spec) for name, spec in CONTACT_DEFAULTS.items()}
        object.__setattr__(self, "contacts", defaults | dict(self.contacts))
        unknown = sorted(set(self.elements) - set(ELEMENT_TYPES))
        if unknown:
            raise ScenarioError(
                f"{self.path}: elements of table {unknown[0]!r}; allowed: the "
                f"element tables {', '.join(ELEMENT_TYPES)}"
            )
        object.__setattr__(
            self,
            "elements",
            {table: tuple(self.elements.get(table, ())) for table in ELEMENT_TYPES},
        )

    @property
    def samples(self) -> int:
        """Output intervals in ``duration`` (a whole number, checked at construction)."""
        return round(self.duration / self.output_interval)

    def replace(self, **changes) -> Scenario:
        """Return a copy with some fields changed (e.g. ``occupant=Path(...)``).

        An element table's name replaces that table's specs (``belts=(...)``).
        """
        tables = {k: tuple(changes.pop(k)) for k in list(changes) if k in ELEMENT_TYPES}
        elements = changes.pop("elements", self.elements)
        return dataclasses.replace(self, **changes, elements={**elements, **tables})


def _pulse(table: Table) -> Pulse:
    shape = table.string("shape", choices=PULSE_SHAPES)
    if shape in STANDARD_PULSES:
        table.done()
        return STANDARD_PULSES[shape]().nominal
    if shape == "table":
        path = table.file("file")
        columns = table.raw("columns", None)
        units = table.raw("units", None)
        table.done()
        if columns is None and units is None:
            return Tabulated.from_csv(path)
        if not (
            isinstance(columns, list)
            and len(columns) == 2
            and all(isinstance(c, str) for c in columns)
        ):
            raise table.fail(
                "columns",
                columns,
                "allowed: the names of the time and the "
                'acceleration column, ["TIME", "ACCEL"], with units',
            )
        allowed = (TIME_UNITS, ACCEL_UNITS)
        if not (
            isinstance(units, list)
            and len(units) == 2
            and all(isinstance(u, str) and u in a for u, a in zip(units, allowed, strict=True))
        ):
            raise table.fail(
                "units",
                units,
                "allowed: [TIME, ACCEL], the units the file "
                f"states: time one of {', '.join(TIME_UNITS)}, acceleration "
                f"one of {', '.join(ACCEL_UNITS)}",
            )
        return Tabulated.from_csv(path, tuple(columns), tuple(units))
    spec = {k: table.raw(k, None) for k in (*PULSE_LIMITS, *SHAPE_PARAMETERS)}
    table.done()
    with table.fields():
        return make_pulse(shape, **{k: v for k, v in spec.items() if v is not None})


def _record(table: Table, record: type, defaults: object, **given: object) -> object:
    """Build ``record`` from the table's keys, one per field not ``given``.

    An absent key takes the value of the ``defaults`` record; the record checks the values,
    and its error is named with the file and the dotted key.
    """
    values = {
        f.name: table.raw(f.name, getattr(defaults, f.name))
        for f in dataclasses.fields(record)
        if f.name not in given
    }
    table.done()
    with table.fields():
        return record(**values, **given)


def _rig(table: Table, seated: bool) -> RigSpec:
    held = table.string("held")
    pitch = table.raw("pitch_deg", None if seated else 0.0)
    table.done()
    with table.fields():
        return RigSpec(held, pitch, seated)


def _posture(table: Table) -> Posture:
    rotations = {joint: table.raw(joint) for joint in list(table.data) if joint != "head_level"}
    return _record(table, Posture, Posture(), rotations=rotations)


def _contacts(table: Table) -> dict[str, ContactSpec]:
    out = {}
    for name, (default_law, default_links) in CONTACT_DEFAULTS.items():
        sub = table.table(name, {})
        links = sub.raw("links", default_links)
        law = _record(sub, ContactLaw, default_law)
        with sub.fields():
            out[name] = ContactSpec(law, links)
    table.done()
    return out


def _joint_values(top: Table, laws: dict) -> LawValues:
    """Read ``[joints]`` (:func:`read_law_values`) and check the joint set ``laws`` takes them."""
    values = read_law_values(top.table("joints", {}))
    with_law_values(laws, values, top.path)
    return values


def _elements(top: Table, parents: dict[str, Table]) -> dict[str, tuple]:
    """Read every element table (``[belts.NAME]``...) with its registered type.

    A type with a ``parent`` (``[seat.recliner]``) is read from that scenario table, one of
    ``parents``, whose own keys the caller reads (letting the type's sub-table through).
    """
    out = {}
    taken = {name: f"[contact.{name}]" for name in CONTACT_DEFAULTS} | {"joints": "the joints"}
    for table_name, element_type in ELEMENT_TYPES.items():
        if element_type.parent is not None:
            parent = parents[element_type.parent]
            present = table_name in parent.data
            out[table_name] = (
                (element_type.read(table_name, parent.table(table_name)),) if present else ()
            )
            continue
        table = top.table(table_name, {})
        specs = []
        for name in list(table.data):
            sub = table.table(name)
            if name in taken:
                raise ScenarioError(
                    f"{table.path}: {sub.prefix}: allowed: an element name "
                    f"not that of {taken[name]} (it names the element's "
                    "channels)"
                )
            taken[name] = f"[{sub.prefix}]"
            specs.append(element_type.read(name, sub))
        table.done()
        out[table_name] = tuple(specs)
    return out


PATH_KEYS = (("occupant", "urdf"), ("occupant", "joints"), ("pulse", "file"))
"""The (table, key) pairs holding a path relative to the file that writes them."""


def merged(base: dict, child: dict) -> dict:
    """Return ``base`` overridden by ``child``: tables key by key, anything else whole.

    A child ``[pulse]`` that names its ``shape`` is a pulse of its own and replaces the
    base's whole (its keys would not fit another shape); one without ``shape`` adds to or
    overrides the base's keys (``duration`` beside an inherited ``delta_v``).
    """
    out = dict(base)
    for key, value in child.items():
        if key == "pulse" and isinstance(value, dict) and "shape" in value:
            out[key] = value
        elif isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = merged(out[key], value)
        else:
            out[key] = value
    return out


def _anchored(data: dict, folder: Path) -> dict:
    """Return ``data`` with its relative :data:`PATH_KEYS` made absolute against ``folder``."""
    out = dict(data)
    for table, key in PATH_KEYS:
        section = out.get(table)
        if not isinstance(section, dict) or not isinstance(section.get(key), str):
            continue
        if (table, key) == ("occupant", "joints") and section[key] in JOINT_SETS:
            continue
        out[table] = {**section, key: os.path.abspath(folder / section[key])}
    return out


MAX_BASE_DEPTH = 100
"""Longest chain of ``base`` files a scenario may have (each is read recursively)."""


def read_scenario_data(path: str | Path, chain: tuple[Path, ...] = ()) -> dict:
    """Parse a scenario file into its tables, merged over the chain of its ``base`` files.

    Args:
        path: the scenario file.
        chain: the files that named ``path`` as their base, outermost first (internal).

    Returns:
        The tables as :func:`scenario_from_data` takes them for ``path``: inherited
        relative paths made absolute against the base that wrote them, ``base`` removed.

    Raises:
        ScenarioError: a file unreadable or not TOML, ``base`` not a string or no file
            (naming the child and the key), a cycle of bases (naming the chain), or more
            than :data:`MAX_BASE_DEPTH` of them.
    """
    path = Path(path).resolve()
    if len(chain) >= MAX_BASE_DEPTH:
        raise ScenarioError(
            f"{chain[0]}: its base files nest more than {MAX_BASE_DEPTH} deep "
            f"(at {printable(path)}); allowed: a chain of at most "
            f"{MAX_BASE_DEPTH} base files"
        )
    if path in chain:
        cycle = " -> ".join(printable(p) for p in (*chain[chain.index(path) :], path))
        raise ScenarioError(
            f"{chain[0]}: base files form a cycle ({cycle}); allowed: a "
            "chain of base files that ends in a file without 'base'"
        )
    data = read_toml(path)
    if "base" not in data:
        return data
    name = data.pop("base")
    if not isinstance(name, str):
        raise ScenarioError(
            f"{path}: base = {show(name)}; allowed: the path of a scenario "
            "file, relative to this one"
        )
    base = Path(os.path.abspath(path.parent / name))
    if not is_file(base):
        raise ScenarioError(
            f"{path}: base = {show(name)}; allowed: an existing scenario "
            f"file (looked for {printable(base)})"
        )
    inherited = read_scenario_data(base, (*chain, path))
    return merged(_anchored(inherited, base.parent), data)


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file (and the ``base`` files it names).

    Args:
        path: a scenario file, or the name of a shipped one (``"viano_22deg"``,
            :func:`~rearimpact.shipped.scenario_file`).

    Raises:
        ScenarioError: naming the file, key, bad value and what is allowed.
    """
    path = scenario_file(path).resolve()
    return scenario_from_data(read_scenario_data(path), path)


def scenario_from_data(data: dict, path: Path) -> Scenario:
    """Validate a parsed scenario file (e.g. a file's tables with some keys changed).

    Args:
        data: the tables as :func:`read_scenario_data` returns them (bases merged).
        path: the file the data stands for: named in messages, and the folder relative
            paths are resolved against.

    Raises:
        ScenarioError: naming the file, key, bad value and what is allowed.
    """
    path = Path(path).resolve()
    top = Table(path, "", data)
    if "base" in data:
        raise top.fail(
            "base",
            data["base"],
            "allowed: base only in a file read by "
            "read_scenario_data, which merges it (this data was not)",
        )
    name = top.raw("name", path.stem)
    if "name" not in data and not is_name(name):
        raise top.fail(
            "name",
            name,
            f"allowed: a name of {NAME_RULE}, as it names the output "
            'folder (not given: the file stem); set name = "..."',
        )
    description = top.string("description", "")
    occ = top.table("occupant", {})
    urdf = occ.file("urdf", None) or default_occupant()
    joints_key = occ.string("joints", "calibrated")
    joints = JOINT_SETS.get(joints_key)
    if joints is None and not is_file(occ.path.parent / joints_key):
        raise occ.fail(
            "joints",
            joints_key,
            f"allowed: {', '.join(sorted(JOINT_SETS))} or "
            f"an existing joints TOML file (looked for "
            f"{printable(occ.path.parent / joints_key)})",
        )
    if joints is None:
        joints = occ.file("joints")
    laws = load_joint_laws(joints)
    if not laws:
        raise occ.fail(
            "joints",
            joints_key,
            f"allowed: a joints file with a table per joint "
            f"(see {JOINT_SETS['literature']}); {joints} has none",
        )
    occ.done()
    sim = top.table("simulation", {})
    run = {key: sim.raw(key, getattr(Scenario, key)) for key in RUN_SPANS}
    sim.done()
    settings = _record(top.table("integrator", {}), IntegratorSettings, IntegratorSettings())
    pulse = _pulse(top.table("pulse"))
    rig = _rig(top.table("rig"), "seat" in data) if "rig" in data else None
    seat_table = top.table("seat", {})
    seat_table.allowed.extend(t for t, e in ELEMENT_TYPES.items() if e.parent == "seat")
    seat = _record(seat_table, SeatSpec, SeatSpec())
    posture = _posture(top.table("posture", {}))
    contact = top.table("contact", {})
    law_per = contact.string("law_per", "segment", choices=LAW_PER)
    contacts = _contacts(contact)
    elements = _elements(top, {"seat": seat_table})
    joint_values = _joint_values(top, laws)
    top.done()
    with top.fields():
        return Scenario(
            path,
            name,
            description,
            urdf,
            joints,
            pulse,
            run["duration"],
            run["output_interval"],
            run["settle_time"],
            settings,
            seat,
            posture,
            contacts,
            elements,
            contact_law_per=law_per,
            joint_values=joint_values,
            rig=rig,
        )
