"""Scenario files: TOML describing one complete run, parsed once into frozen records.

Layout (every key optional unless marked; paths relative to the scenario file)::

    name = "viano_22deg"            # default: the file stem; letters, digits, _ - .
    description = "..."

    [occupant]
    urdf = "../urdf/occupant_50m.urdf"     # required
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
    peak_g = 10.0         # exactly two of peak_g (0, 100] [g], duration [0.001, 1] [s],
    delta_v = 4.2         # delta_v (0, 30] [m/s]; the derived third must be in range too

    [seat]                                  # see SeatSpec
    back_angle_deg = 22.0

    [posture]
    head_level = true                       # or false, or a fraction of the recline in [0, 1]
    knee_left = 10.0                        # [deg]; spherical: [x, y, z] rotation vector

    [contact.seat_pan]                      # seat_pan, seatback, headrest, floor
    K0 = 48570.0                            # law keys: K0 K1 S E mu c v_switch
                                            # slip_distance damping_depth
    links = ["pelvis", "thigh_left", "thigh_right"]

    [belts.lap]
    k_strain = 140000.0                     # [N per unit strain]
    slack = 0.05                            # [m]
    path = [{ anchor = [-0.1, 0.25, -0.1] }, { link = "pelvis", point = [0.1, 0.14, 0.0] },
            { link = "pelvis", point = [0.1, -0.14, 0.0] }, { anchor = [-0.1, -0.25, -0.1] }]

    [springs.tether]                        # see rearimpact/forces/spring.py
    from = { link = "head", point = [-0.1, 0.0, 0.05] }
    to = { anchor = [-0.35, 0.0, 0.85] }
    stiffness = 2.0e4                       # [N/m]

    Every table of :data:`~rearimpact.forces.registry.ELEMENT_TYPES` (``belts``,
    ``springs``) is read by its element type; element names are unique in a scenario.

Any unknown key, wrong type or out-of-range value raises ScenarioError naming the file,
the key, the value and what is allowed. ``name`` (it names the output folder), element
names, link names and posture joint keys are plain names
(:data:`~rearimpact.toml_reader.NAME_RULE`); the pulse ranges and the directions the model
supports are in :mod:`rearimpact.pulses.shapes` and ``scenarios/README.md``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

from rearimpact.config.integrator_settings import METHODS, IntegratorSettings
from rearimpact.exceptions import ScenarioError
from rearimpact.forces.joint_resistance import load_joint_laws
from rearimpact.forces.plane_contact import SEAT_PAN, SEATBACK, ContactLaw
from rearimpact.forces.registry import ELEMENT_TYPES
from rearimpact.model.seat import Posture, SeatSpec
from rearimpact.pulses.shapes import PULSE_LIMITS, STANDARD_PULSES, Pulse, Tabulated, make_pulse
from rearimpact.toml_reader import NAME_RULE, Table, is_name, located, read_toml

DATA = Path(__file__).resolve().parents[1] / "data"
JOINT_SETS = {
    "calibrated": DATA / "joints_calibrated.toml",
    "literature": DATA / "joints.toml",
}
ANALYTIC_SHAPES = ("half_sine", "triangle", "trapezoid")
PULSE_SHAPES = (*ANALYTIC_SHAPES, "table", *STANDARD_PULSES)

HEADREST = ContactLaw(K0=48_570.0, K1=32_246_220.0, S=0.02, E=0.56, mu=0.3)
"""Headrest law: not in Huang (1998); the seat foam of Table 2 with a thinner linear
range (S = 0.02 m, as the seat pan) and lower friction (vinyl-covered headrest)."""

FLOOR = ContactLaw(K0=48_570.0, K1=32_246_220.0, S=0.02, E=0.56, mu=0.6)
"""Floor and toe board: not in Huang (1998); the seat-pan law of Table 2 (a carpeted,
padded floor) with the friction of rubber soles on carpet, so the feet rest."""

CONTACT_DEFAULTS: dict[str, tuple[ContactLaw, tuple[str, ...]]] = {
    "seat_pan": (SEAT_PAN, ("pelvis", "thigh_left", "thigh_right")),
    "seatback": (SEATBACK, ("pelvis", "mid_torso", "chest", "upper_arm_left",
                            "upper_arm_right")),
    "headrest": (HEADREST, ("head",)),
    "floor": (FLOOR, ("foot_left", "foot_right")),
}
LAW_RANGES: dict[str, dict] = {
    "K0": {"lo_open": True, "unit": "N/m"},
    "K1": {"unit": "N/m^2"},
    "S": {"lo_open": True, "unit": "m"},
    "E": {"hi": 1.0, "hi_open": True},
    "mu": {},
    "c": {"unit": "N s/m"},
    "v_switch": {"lo_open": True, "unit": "m/s"},
    "slip_distance": {"lo_open": True, "unit": "m"},
    "damping_depth": {"lo_open": True, "unit": "m"},
}
"""Allowed values of each contact-law key (lower bound 0), as :class:`ContactLaw` checks."""


@dataclass(frozen=True)
class ContactSpec:
    """One seat plane's contact law and the links whose spheres touch it."""

    law: ContactLaw
    links: tuple[str, ...]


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

    def __post_init__(self) -> None:
        unknown = sorted(set(self.elements) - set(ELEMENT_TYPES))
        if unknown:
            raise ScenarioError(f"{self.path}: elements of table {unknown[0]!r}; allowed: the "
                                f"element tables {', '.join(ELEMENT_TYPES)}")
        object.__setattr__(self, "elements", {
            table: tuple(self.elements.get(table, ())) for table in ELEMENT_TYPES})

    def __getattr__(self, name: str) -> tuple:
        """Return the specs of the element table ``name`` (``scenario.belts``)."""
        if name in ELEMENT_TYPES and "elements" in self.__dict__:
            return self.elements[name]
        raise AttributeError(f"'Scenario' object has no attribute {name!r}")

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
        table.done()
        return Tabulated.from_csv(path)
    spec = {k: table.number(k, None, lim.lo, lim.hi, lo_open=lim.lo_open, unit=lim.unit)
            for k, lim in PULSE_LIMITS.items()}
    params = {k: table.number(k, None, lo=0.0, hi=1.0)
              for k in ("peak_fraction", "rise_fraction", "fall_fraction")}
    table.done()
    with located(table.path, "[pulse]"):
        return make_pulse(
            shape, **{k: v for k, v in spec.items() if v is not None},
            **{k: v for k, v in params.items() if v is not None},
        )


def _seat(table: Table) -> SeatSpec:
    d = SeatSpec()
    seat = SeatSpec(
        back_angle_deg=table.number("back_angle_deg", d.back_angle_deg, 0.0, 60.0, unit="deg"),
        pan_angle_deg=table.number("pan_angle_deg", d.pan_angle_deg, -10.0, 30.0, unit="deg"),
        pan_length=table.number("pan_length", d.pan_length, 0.2, 1.0, unit="m"),
        back_height=table.number("back_height", d.back_height, 0.3, 1.2, unit="m"),
        width=table.number("width", d.width, 0.3, 1.0, unit="m"),
        headrest=table.boolean("headrest", d.headrest),
        headrest_top=table.number("headrest_top", d.headrest_top, 0.4, 1.3, unit="m"),
        headrest_length=table.number("headrest_length", d.headrest_length, 0.05, 0.5, unit="m"),
        headrest_width=table.number("headrest_width", d.headrest_width, 0.1, 0.6, unit="m"),
        backset=table.number("backset", d.backset, -0.05, 0.3, unit="m"),
        floor_height=table.number("floor_height", None, -1.0, 0.0, unit="m"),
    )
    table.done()
    return seat


def _posture(table: Table) -> Posture:
    raw = table.raw("head_level", True)
    if isinstance(raw, bool):
        head_level = 1.0 if raw else 0.0
    elif isinstance(raw, int | float) and 0.0 <= raw <= 1.0:
        head_level = float(raw)
    else:
        raise table.fail("head_level", raw, "allowed: true, false or a number in [0, 1]")
    rotations = {}
    for joint in [k for k in table.data if k != "head_level"]:
        value = table.raw(joint)
        if not is_name(joint):
            raise table.fail(joint, value, f"allowed: keys that are joint names ({NAME_RULE})")
        if isinstance(value, int | float) and not isinstance(value, bool):
            rotations[joint] = (table.number(joint, lo=-180.0, hi=180.0, unit="deg"),)
        else:
            rotations[joint] = table.vector(joint)
    table.done()
    return Posture(head_level, rotations)


def _contacts(table: Table) -> dict[str, ContactSpec]:
    out = {}
    for name, (default_law, default_links) in CONTACT_DEFAULTS.items():
        sub = table.table(name, {})
        values = {key: sub.number(key, getattr(default_law, key), 0.0, **limits)
                  for key, limits in LAW_RANGES.items()}
        links = sub.raw("links", list(default_links))
        if not (isinstance(links, list) and links and all(map(is_name, links))):
            raise sub.fail("links", links, f"allowed: a non-empty list of link names ({NAME_RULE})")
        sub.done()
        with located(table.path, f"[contact.{name}]"):
            out[name] = ContactSpec(ContactLaw(**values), tuple(links))
    table.done()
    return out


def _elements(top: Table) -> dict[str, tuple]:
    """Read every element table (``[belts.NAME]``...) with its registered type."""
    out = {}
    taken = {name: f"[contact.{name}]" for name in CONTACT_DEFAULTS} | {"joints": "the joints"}
    for table_name, element_type in ELEMENT_TYPES.items():
        table = top.table(table_name, {})
        specs = []
        for name in list(table.data):
            sub = table.table(name)
            if not is_name(name) or name in taken:
                used = f", not that of {taken[name]}" if name in taken else ""
                raise ScenarioError(f"{table.path}: {sub.prefix}: allowed: an element name of "
                                    f"{NAME_RULE}{used} (it names the element's channels)")
            taken[name] = f"[{sub.prefix}]"
            specs.append(element_type.read(name, sub))
        table.done()
        out[table_name] = tuple(specs)
    return out


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file.

    Raises:
        ScenarioError: naming the file, key, bad value and what is allowed.
    """
    path = Path(path).resolve()
    return scenario_from_data(read_toml(path), path)


def scenario_from_data(data: dict, path: Path) -> Scenario:
    """Validate a parsed scenario file (e.g. a file's tables with some keys changed).

    Args:
        data: the parsed TOML tables, as :func:`~rearimpact.toml_reader.read_toml` returns.
        path: the file the data stands for: named in messages, and the folder relative
            paths are resolved against.

    Raises:
        ScenarioError: naming the file, key, bad value and what is allowed.
    """
    path = Path(path).resolve()
    top = Table(path, "", data)
    name = top.raw("name", path.stem)
    if not is_name(name):
        stem = "" if "name" in data else " (not given: the file stem); set name = \"...\""
        raise top.fail("name", name, f"allowed: a name of {NAME_RULE}, as it names the output "
                       f"folder{stem}")
    description = top.string("description", "")
    occ = top.table("occupant")
    urdf = occ.file("urdf")
    joints_key = occ.string("joints", "calibrated")
    joints = JOINT_SETS.get(joints_key)
    if joints is None:
        joints = occ.file("joints")
    if not load_joint_laws(joints):
        raise occ.fail("joints", joints_key, f"allowed: a joints file with a table per joint "
                       f"(see {JOINT_SETS['literature']}); {joints} has none")
    occ.done()
    sim = top.table("simulation", {})
    duration = sim.number("duration", 0.3, 0.0, 5.0, lo_open=True, unit="s")
    output_interval = sim.number("output_interval", 1e-4, 1e-6, 0.01, unit="s")
    settle_time = sim.number("settle_time", 0.4, 0.0, 5.0, unit="s")
    sim.done()
    integ = top.table("integrator", {})
    d = IntegratorSettings()
    values = {
        "method": integ.string("method", d.method, METHODS),
        "step": integ.number("step", d.step, 0.0, 0.01, lo_open=True, unit="s"),
        "rtol": integ.number("rtol", d.rtol, 0.0, 0.1, lo_open=True),
        "atol": integ.number("atol", d.atol, 0.0, 0.1, lo_open=True),
        "max_step": integ.number("max_step", d.max_step, 0.0, 0.05, lo_open=True, unit="s"),
        "min_step": integ.number("min_step", d.min_step, 0.0, 1e-3, lo_open=True, unit="s"),
    }
    with located(path):
        settings = IntegratorSettings(**values)
    integ.done()
    pulse = _pulse(top.table("pulse"))
    seat = _seat(top.table("seat", {}))
    posture = _posture(top.table("posture", {}))
    contacts = _contacts(top.table("contact", {}))
    elements = _elements(top)
    top.done()
    steps = round(duration / output_interval)
    if steps < 1 or abs(steps * output_interval - duration) > 1e-9 * duration:
        raise ScenarioError(
            f"{path}: simulation.output_interval = {output_interval}; allowed: a value that "
            f"divides simulation.duration = {duration} into a whole number of samples"
        )
    return Scenario(path, name, description, urdf, joints, pulse, duration, output_interval,
                    settle_time, settings, seat, posture, contacts, elements)
