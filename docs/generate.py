"""Write the reference pages of the documentation from the code they describe.

    python docs/generate.py          # rewrite docs/reference/*.md
    python docs/generate.py --check  # exit 1 naming each page that differs (CI)

- ``scenario-format.md``: the keys of every table of a scenario file as the reader itself
  lists them (a probe key put into each table makes the reader refuse it and name the
  keys it allows), with the defaults, ranges [units] and meanings of the records it fills;
- ``channels.md``: the channels a run of a shipped scenario records (``rearimpact
  channels``, from the built simulation's catalogue);
- ``cli.md``: the ``--help`` of the command and of every subcommand.

``tests/test_docs.py`` checks that the committed pages are what this script writes, so a
key, channel or option added to the code without regenerating them fails the tests.
"""

from __future__ import annotations

import argparse
import contextlib
import copy
import dataclasses
import inspect
import io
import os
import re
import sys
from pathlib import Path

from rearimpact.cli import build_parser
from rearimpact.config.integrator_settings import POSITIVE_SPANS, IntegratorSettings
from rearimpact.config.scenario import (
    CONTACT_DEFAULTS,
    JOINT_SETS,
    PULSE_SHAPES,
    RUN_SPANS,
    SHAPE_PARAMETERS,
    STEP_CAPS,
    Scenario,
    load_scenario,
    scenario_from_data,
)
from rearimpact.exceptions import ScenarioError
from rearimpact.forces import belt, contact_law, plane_contact, recliner, spring
from rearimpact.forces.registry import ELEMENT_TYPES
from rearimpact.model import rig, seat
from rearimpact.model.joint_laws import (
    AXIS_KEYS,
    AXIS_SPANS,
    JOINT_AXES,
    JOINT_GROUPS,
    SIDES,
    AxisLaw,
)
from rearimpact.pulses.limits import PULSE_LIMITS
from rearimpact.pulses.standard_pulses import DATA_DIR, STANDARD_PULSES
from rearimpact.results.result import Result

REFERENCE = Path(__file__).resolve().parent / "reference"
PROBE = "zz_probe"
"""A key no table allows: the reader's refusal of it lists the keys the table allows."""
PULSE = {"shape": "half_sine", "delta_v": 4.2, "duration": 0.1}
"""A pulse the reader accepts, for the probes of the other tables."""
ELEMENTS = {
    "belts.lap": {
        "k_strain": 140000.0,
        "path": [{"anchor": [-0.1, 0.25, -0.12]}, {"link": "pelvis", "point": [0.1, 0.14, 0.02]}],
    },
    "springs.tether": {
        "from": {"link": "head", "point": [-0.1, 0.0, 0.05]},
        "to": {"anchor": [-0.35, 0.0, 0.85]},
        "stiffness": 2.0e4,
    },
    "seat.recliner": {},
}
"""An element of each type the reader accepts (required keys found by the probe)."""
DESCRIBED = {
    "occupant",
    "simulation",
    "integrator",
    "pulse",
    "seat",
    "posture",
    "contact",
    "joints",
    "rig",
}
"""The tables with a section of their own; any other table the reader allows gets its keys."""
CHANNEL_SCENARIOS = ("viano_22deg", "euroncap_medium_yielding")
"""Shipped scenarios whose channels are listed: the paper's lap-belted seat, and a
yielding seatback with a headrest (the recliner and headrest channels)."""


def _refusal(data: dict) -> str:
    """Return the reader's message refusing the scenario ``data``, "" if it accepts it."""
    try:
        scenario_from_data(copy.deepcopy(data), Path("/probe/probe.toml"))
    except ScenarioError as exc:
        return str(exc)
    return ""


def _at(data: dict, table: str) -> dict:
    """Return the (new) sub-table ``table`` ("a.b") of ``data``; ``""`` is the top level."""
    for part in filter(None, table.split(".")):
        data = data.setdefault(part, {})
    return data


def allowed_keys(table: str, given: dict | None = None) -> tuple[list[str], set[str]]:
    """Return the keys the reader allows in ``table``, and those it requires.

    The table holds ``given`` (``[pulse]``: replaces the default pulse) and a probe key no
    table allows: the reader refuses the probe, listing the allowed keys. A key it
    reports missing first is added with the value 1.0 (required); a given key whose
    removal the reader reports missing is required too.
    """
    data = {"pulse": dict(PULSE)}
    if table == "pulse":
        data["pulse"] = {}
    _at(data, table).update(copy.deepcopy(given or {}))
    required: set[str] = set()
    prefix = f"{table}." if table else ""
    while True:
        probed = copy.deepcopy(data)
        _at(probed, table)[PROBE] = 1
        message = _refusal(probed)
        missing = re.search(rf"missing key '{re.escape(prefix)}(\w+)'", message)
        if not missing:
            break
        required.add(missing[1])
        _at(data, table)[missing[1]] = 1.0
    found = re.search(r"unknown key '?([\w.]+)'?; allowed here: (.*)$", message)
    if not (found and found[1] == prefix + PROBE):
        raise RuntimeError(f"[{table}]: the probe was not refused as unknown: {message}")
    for key in list(_at(data, table)):
        without = copy.deepcopy(data)
        del _at(without, table)[key]
        if f"missing key '{prefix}{key}'" in _refusal(without):
            required.add(key)
    return [k for k in found[2].split(", ") if k != "(none)"], required


def attribute_docs(cls: type) -> dict[str, str]:
    """Return the ``Attributes:`` entries of a class docstring (Google style), one line each."""
    doc = inspect.getdoc(cls) or ""
    if "Attributes:" not in doc:
        return {}
    out: dict[str, str] = {}
    name = None
    for line in doc.split("Attributes:", 1)[1].splitlines():
        entry = re.match(r"    (\w+)(?: \(.*?\))?: (.*)", line)
        if entry:
            name = entry[1]
            out[name] = entry[2]
        elif line.startswith("        ") and name:
            out[name] += " " + line.strip()
        elif line.strip() and not line.startswith(" "):
            break
    return out


def cell(text: object) -> str:
    """Return ``text`` fit for a Markdown table cell."""
    return str(text).replace("|", "\\|").replace("\n", " ")


class Text(str):
    """A default described in words (shown as is, not as a TOML value)."""


def first_sentence(text: str) -> str:
    """Return the first sentence of ``text`` (up to the first ". ")."""
    return text.split(". ", 1)[0].rstrip(".") + "." if text else ""


def default_text(value: object) -> str:
    """Return ``value`` as a TOML value, a :class:`Text` as it is, a missing one empty."""
    if isinstance(value, Text) or value == "" and isinstance(value, str):
        return str(value)
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f'"{value}"'
    if value is None:
        return "not given"
    return f"{value:g}" if isinstance(value, float) else str(value)


def key_table(
    keys: tuple[list[str], set[str]],
    defaults: dict[str, object],
    spans: dict[str, object],
    docs: dict[str, str],
) -> list[str]:
    """Return a Markdown table of the allowed keys: default, allowed values, meaning."""
    allowed, required = keys
    rows = ["| key | default | allowed | meaning |", "|---|---|---|---|"]
    for key in allowed:
        default = "*required*" if key in required else default_text(defaults.get(key, ""))
        rows.append(
            f"| `{key}` | {cell(default)} | {cell(spans.get(key, ''))} | "
            f"{cell(first_sentence(docs.get(key, '')))} |"
        )
    return rows


def record_defaults(record: object) -> dict[str, object]:
    """Return the field values of the record ``record`` by field name."""
    return {f.name: getattr(record, f.name) for f in dataclasses.fields(record)}


def spec_fields(cls: type) -> dict[str, object]:
    """Return the defaults of a spec dataclass's fields (``MISSING`` where required)."""
    return {f.name: f.default for f in dataclasses.fields(cls)}


def scenario_format() -> str:
    """Return the scenario-format reference page."""
    lines = [
        "# Scenario file format",
        "",
        "<!-- generated by docs/generate.py from the scenario reader; do not edit -->",
        "",
        "A scenario is one TOML file. Every key is optional unless marked *required*; an",
        "unknown key, a wrong type or a value out of range is refused with one line naming",
        "the file, the key, the value and what is allowed. Paths are relative to the file",
        "that writes them. The keys below are the ones the reader accepts, listed by the",
        "reader itself. The shipped scenarios (`rearimpact scenarios`) are examples of",
        "every table; `rearimpact scenarios --copy DIR` copies them out.",
        "",
        "## Top level",
        "",
    ]
    top, _ = allowed_keys("")
    lines += key_table(
        (["base", *[k for k in top if k in ("name", "description")]], set()),
        {"name": Text("the file stem"), "description": ""},
        {
            "name": "letters, digits, _ - . (it names the output folder)",
            "base": "a scenario file, relative to this one",
        },
        {
            "base": "start from that file: its tables, overridden key by key "
            "(sub-tables recursively, arrays and values whole)",
            "description": "one line, shown by `rearimpact scenarios`",
        },
    )
    tables = [k for k in top if k not in ("name", "description")]
    lines += ["", f"Tables: {', '.join(f'`[{t}]`' for t in tables)}.", ""]

    lines += [
        "## [occupant]",
        "",
        "Without it, the occupant is the shipped 50th-percentile male "
        "(`urdf/occupant_50m.urdf`) with the calibrated joint set.",
        "",
    ]
    lines += key_table(
        allowed_keys("occupant"),
        {"urdf": Text("the shipped urdf/occupant_50m.urdf"), "joints": "calibrated"},
        {
            "urdf": "a URDF file (conventions: `urdf/README.md`)",
            "joints": f"{', '.join(JOINT_SETS)} or a joints TOML file",
        },
        {
            "urdf": "the occupant model",
            "joints": "joint laws: "
            + ", ".join(f"`{k}` (rearimpact/data/{p.name})" for k, p in JOINT_SETS.items()),
        },
    )

    lines += ["", "## [simulation]", ""]
    lines += key_table(
        allowed_keys("simulation"),
        {k: getattr(Scenario, k) for k in RUN_SPANS},
        RUN_SPANS,
        {
            "duration": "simulated time after the pulse starts",
            "output_interval": "sampling interval of the recorded channels",
            "settle_time": "settling into the seat before t = 0",
        },
    )

    caps = {k: f"{POSITIVE_SPANS[k]}, at most {STEP_CAPS[k].hi:g}" for k in STEP_CAPS}
    lines += ["", "## [integrator]", "", inspect.getdoc(IntegratorSettings).splitlines()[0], ""]
    lines += key_table(
        allowed_keys("integrator"),
        record_defaults(IntegratorSettings()),
        {"method": "rk4, dopri5", **caps},
        attribute_docs(IntegratorSettings),
    )

    lines += [
        "",
        "## [pulse] (required)",
        "",
        f"`shape` is one of {', '.join(f'`{s}`' for s in PULSE_SHAPES)}; the other "
        "keys depend on it.",
        "",
    ]
    lines += key_table(
        allowed_keys("pulse", PULSE),
        {},
        {
            "shape": ", ".join(PULSE_SHAPES),
            **{k: v.span() for k, v in PULSE_LIMITS.items()},
            **{k: "a number in [0, 1]" for k in SHAPE_PARAMETERS},
        },
        {
            "delta_v": "velocity change; exactly two of peak_g, duration, "
            "delta_v (the third is derived and must be in range too)",
            "peak_g": "peak acceleration",
            "duration": "pulse length",
            "peak_fraction": "triangle: time of the peak, as a fraction of the duration",
            "rise_fraction": "trapezoid: rise time, as a fraction of the duration",
            "fall_fraction": "trapezoid: fall time, as a fraction of the duration",
        },
    )
    csv = next(DATA_DIR.glob("*.csv")).as_posix()  # any existing file: read after the keys
    table_keys, _ = allowed_keys("pulse", {"shape": "table", "file": csv})
    standard, _ = allowed_keys("pulse", {"shape": next(iter(STANDARD_PULSES))})
    lines += [
        "",
        f'- `shape = "table"`: keys {", ".join(f"`{k}`" for k in table_keys)}; '
        "`file` is a CSV of time [s] and acceleration [g] "
        "(`rearimpact.pulses.tabulated.Tabulated`).",
        f"- `shape` one of {', '.join(f'`{k}`' for k in STANDARD_PULSES)}: keys "
        f"{', '.join(f'`{k}`' for k in standard)} only (the nominal pulse of the "
        "standard, `rearimpact/pulses/standard_pulses.py`).",
    ]

    lines += ["", "## [seat]", "", *seat_doc(), ""]
    lines += key_table(
        allowed_keys("seat"),
        record_defaults(seat.SeatSpec()),
        {
            **{k: str(v) for k, v in seat.SEAT_SPANS.items()},
            "headrest": "true, false",
            "floor_height": str(seat.FLOOR_SPAN),
            "recliner": "a table, [seat.recliner] below",
        },
        {
            "recliner": "a yielding seatback instead of the rigid one",
            "floor_height": "z of the floor in B1; not given: at the lowest foot sphere",
        },
    )
    lines += element_section("seat.recliner", recliner)

    lines += ["", "## [posture]", "", inspect.getdoc(seat.Posture).splitlines()[0], ""]
    posture_doc = attribute_docs(seat.Posture)
    lines += key_table(
        (["head_level", "JOINT"], set()),
        {"head_level": 1.0, "JOINT": 0.0},
        {
            "head_level": f"true (1), false (0) or {seat.HEAD_LEVEL}",
            "JOINT": f"{seat.ROTATION}, or 3 such numbers (spherical joint)",
        },
        {
            "head_level": posture_doc.get("head_level", ""),
            "JOINT": "a joint name or role: " + posture_doc.get("rotations", ""),
        },
    )

    lines += ["", "## [contact]", ""]
    contact, _ = allowed_keys("contact")
    lines += key_table(
        ([k for k in contact if k not in CONTACT_DEFAULTS], set()),
        {"law_per": "segment"},
        {"law_per": ", ".join(plane_contact.LAW_PER)},
        {"law_per": "Huang's law per `segment`-plane pair or per `sphere`"},
    )
    law_docs = attribute_docs(contact_law.ContactLaw)
    spans = {k: str(v) for k, v in contact_law.LAW_SPANS.items()}
    planes = list(CONTACT_DEFAULTS)
    keys = [allowed_keys(f"contact.{plane}")[0] for plane in planes]
    if any(k != keys[0] for k in keys):
        raise RuntimeError(f"the contact planes allow different keys: {keys}")
    lines += [
        "",
        f"### [contact.PLANE], PLANE one of {', '.join(planes)}",
        "",
        "The contact law of each seat plane (Huang 1998 Eqs 1-7, Table 2; "
        "`rearimpact/forces/contact_law.py`) and the links touching it; the "
        "defaults differ by plane.",
        "",
        f"| key | {' | '.join(planes)} | allowed | meaning |",
        f"|---|{'---|' * len(planes)}---|---|",
    ]
    for key in keys[0]:
        if key == "links":
            values = [", ".join(links) for _, links in CONTACT_DEFAULTS.values()]
            allowed, meaning = "link names or roles", "the links whose spheres touch it"
        else:
            values = [default_text(getattr(law, key)) for law, _ in CONTACT_DEFAULTS.values()]
            allowed, meaning = spans.get(key, ""), first_sentence(law_docs.get(key, ""))
        lines.append(
            f"| `{key}` | {' | '.join(map(cell, values))} | {cell(allowed)} | {cell(meaning)} |"
        )

    groups = ", ".join(f"`{g}` ({', '.join(m)})" for g, m in JOINT_GROUPS.items())
    lines += [
        "",
        "## [joints]",
        "",
        "Values replacing those of the joint set: `[joints.JOINT.AXIS]` for a "
        "spherical joint (axis `x` lateral bending, `y` flexion, `z` axial rotation), "
        "`[joints.JOINT]` for a revolute one. Joints: "
        f"{', '.join(f'`{j}`' for j in JOINT_AXES)}; groups: "
        f"{groups}.",
        "",
    ]
    axis_docs = attribute_docs(AxisLaw)
    axis_spans = {k: str(AXIS_SPANS.get(k) or AXIS_SPANS[SIDES[k][0]]) for k in AXIS_KEYS}
    axis_docs.update({k: f"both sides: sets {' and '.join(sides)}" for k, sides in SIDES.items()})
    lines += key_table(allowed_keys("joints.neck.y"), {}, axis_spans, axis_docs)
    lines += [
        "",
        "## [rig]",
        "",
        first_sentence(" ".join((inspect.getdoc(rig) or "").split("\n\n")[0].split())),
        "",
    ]
    lines += key_table(
        allowed_keys("rig", {"held": "chest"}),
        {"pitch_deg": rig.RigSpec.pitch_deg},
        {"held": "a link role or link name", "pitch_deg": str(rig.PITCH)},
        attribute_docs(rig.RigSpec),
    )
    lines += element_section("belts.lap", belt)
    lines += element_section("springs.tether", spring)
    listed = {"belts", "springs", "recliner"}
    missing = set(ELEMENT_TYPES) - listed
    if missing:
        raise RuntimeError(f"element types without a section here: {sorted(missing)}")
    for table in sorted(set(tables) - DESCRIBED - listed):
        lines += [
            "",
            f"## [{table}]",
            "",
            "(A table this page has no notes for yet: its keys as the reader lists them.)",
            "",
        ]
        try:
            lines += key_table(allowed_keys(table), {}, {}, {})
        except RuntimeError as exc:
            lines.append(f"Its keys could not be probed ({exc}).")
    return "\n".join(lines) + "\n"


def seat_doc() -> list[str]:
    """Return the seat geometry paragraph list of :mod:`rearimpact.model.seat`."""
    doc = inspect.getdoc(seat) or ""
    bullets = doc.split("\n\n")[2] if doc.count("\n\n") >= 2 else ""
    return bullets.splitlines()


def element_section(table: str, module: object) -> list[str]:
    """Return the section of an element table, its keys as the reader lists them."""
    group, name = table.split(".")
    header = f"[{group}.NAME]" if group != "seat" else f"[{table}]"
    spans = {k: str(v) for k, v in getattr(module, "LAW_SPANS", {}).items()}
    summary = (inspect.getdoc(module) or "").split("\n\n")[0].replace("\n", " ")
    source = f"rearimpact/forces/{module.__name__.rsplit('.', 1)[-1]}.py"
    lines = ["", f"## {header}", "", f"{summary} (`{source}`)", ""]
    specs = [
        obj
        for obj in vars(module).values()
        if dataclasses.is_dataclass(obj)
        and isinstance(obj, type)
        and obj.__module__ == module.__name__
    ]
    defaults: dict[str, object] = {}
    point = (
        "a point: {anchor = [x, y, z]} fixed in the vehicle (B1 [m]) or {link = NAME, "
        "point = [x, y, z]} fixed in a link (its frame [m])"
    )
    docs: dict[str, str] = {
        "path": f"the webbing's path, a list of points, each {point}",
        "from": f"one end, {point}",
        "to": f"the other end, {point}",
    }
    for spec in specs:
        defaults.update(
            {k: v for k, v in spec_fields(spec).items() if v is not dataclasses.MISSING}
        )
        docs.update(attribute_docs(spec))
    return lines + key_table(allowed_keys(table, ELEMENTS[table]), defaults, spans, docs)


def channels() -> str:
    """Return the channel list page (``rearimpact channels`` of :data:`CHANNEL_SCENARIOS`)."""
    from rearimpact.engine.channel_catalogue import channel_catalogue
    from rearimpact.engine.simulation import build

    lines = [
        "# Channels",
        "",
        "<!-- generated by docs/generate.py from the channel catalogue; do not edit -->",
        "",
        "What a run records, as `rearimpact channels SCENARIO` lists it: every channel's "
        "name, unit, frame and description, from the built simulation (so the belts, "
        "springs and contacts a scenario names add theirs). Frames: `B1` the vehicle, "
        "`R` the ground; signs in `docs/design.md`.",
        "",
    ]
    seen: set[str] = set()
    for name in CHANNEL_SCENARIOS:
        catalogue = channel_catalogue(build(load_scenario(name)))
        new = [c for c in catalogue if c.name not in seen]
        seen |= {c.name for c in catalogue}
        lines += [
            f"## {name}"
            + (" (only the channels not listed above)" if len(seen) > len(catalogue) else ""),
            "",
            f"{len(catalogue)} channels (`rearimpact channels {name}`)"
            + ("." if len(new) == len(catalogue) else f"; {len(new)} not listed above."),
            "",
            "| name | unit | frame | description |",
            "|---|---|---|---|",
        ]
        lines += [
            f"| `{c.name}` | {cell(c.unit)} | {cell(c.frame)} | {cell(c.description)} |"
            for c in new
        ]
        lines.append("")
    terms = attribute_docs(Result)["energy"].removesuffix(" [J].").split(", ")
    lines += [
        "## Energy balance",
        "",
        "`channels.csv` also holds the terms of the energy balance (`result.energy`), "
        "each a column `energy_<term>_J` [J]: "
        + ", ".join(f"`energy_{t}_J`" for t in terms)
        + ". The residual (kinetic + potential + elastic + dissipated − pulse work "
        "− active work, from its value at t = 0) is what a run checks.",
        "",
    ]
    return "\n".join(lines)


def cli() -> str:
    """Return the command-line reference page: every subcommand's ``--help``."""
    width, os.environ["COLUMNS"] = os.environ.get("COLUMNS"), "100"  # argparse wraps at it
    try:
        return _cli_page(build_parser())
    finally:
        if width is None:
            del os.environ["COLUMNS"]
        else:
            os.environ["COLUMNS"] = width


def _cli_page(parser: argparse.ArgumentParser) -> str:
    """Return the command-line page of ``parser`` (help wrapped at ``COLUMNS``)."""
    python = ".".join(map(str, sys.version_info[:2]))
    lines = [
        "# Command line",
        "",
        f"<!-- generated by docs/generate.py from the argument parser with Python {python} "
        "(argparse's layout depends on the version); do not edit -->",
        "",
        "```",
        parser.format_help().rstrip(),
        "```",
        "",
    ]
    subparsers = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    for name, sub in subparsers.choices.items():
        lines += [f"## rearimpact {name}", "", "```", sub.format_help().rstrip(), "```", ""]
    return "\n".join(lines)


PAGES = {"scenario-format.md": scenario_format, "channels.md": channels, "cli.md": cli}


def main(argv: list[str] | None = None) -> int:
    """Write (or with ``--check`` compare) every page of :data:`PAGES`; return the status."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="compare, write nothing")
    args = parser.parse_args(argv)
    stale = []
    for name, make in PAGES.items():
        with contextlib.redirect_stdout(io.StringIO()):
            text = make()
        path = REFERENCE / name
        if args.check:
            if not path.is_file() or path.read_text(encoding="utf-8") != text:
                stale.append(name)
        else:
            REFERENCE.mkdir(exist_ok=True)
            path.write_text(text, encoding="utf-8")
    for name in stale:
        print(
            f"docs/reference/{name} differs from what docs/generate.py writes; run "
            "python docs/generate.py",
            file=sys.stderr,
        )
    return 1 if stale else 0


if __name__ == "__main__":
    sys.exit(main())
