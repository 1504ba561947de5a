"""The catalogue of validation experiments: one folder each, described by ``experiment.toml``.

The shipped catalogue is ``rearimpact/data/validation/`` (:data:`CATALOGUE`); every folder
in it holding an ``experiment.toml`` is an experiment. Adding one is adding a folder::

    id = "stemper2004_1.8"            # the folder's name
    title = "Stemper 2004 PMHS head-neck, rear impact, 1.8 m/s"
    role = "calibration"              # or "prediction": held out, never fitted
    scenario = "scenario.toml"        # the run (a rig, a seat...), relative to the folder
    conditions = "..."                # set-up, posture, subjects

    [source]
    citation = "..."                  # the full reference
    data = "..."                      # where the files come from (repository, commit)
    licence = "Apache-2.0"
    licence_file = "LICENSE"          # the licence text, in the folder

    [[curves]]                        # one per compared response
    name = "head_t1_angle"
    channel = "head_t1_extension_deg" # the model channel it is compared with
    file = "1.8ms.csv"                # kept as published
    format = "outline"                # a closed outline (rearimpact.validation.corridor)
    columns = ["Stemper", "HT1", "angle"]   # the header cells naming its columns
    time_unit = "ms"                  # the file's units: it does not state them
    unit = "deg"                      # the values' unit; the channel's, or one of UNITS

:func:`load_experiment` checks every key (one line naming the file and the key), reads
every corridor (a missing file or column, a time going back, see
:mod:`rearimpact.validation.corridor`) and the scenario; :func:`check_channels` that the
run records every compared channel. All of it before anything runs.

A catalogue scenario names no occupant file: its ``[occupant]`` (``joints`` only) runs the
shipped 50th-percentile male (:func:`shipped_occupant`), so the catalogue works when it
is copied elsewhere (``rearimpact validate --catalogue DIR``) or installed. A scenario
that gives ``[occupant] urdf`` runs that file (relative to the scenario).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from rearimpact.config.scenario import Scenario, read_scenario_data, scenario_from_data
from rearimpact.constants import G
from rearimpact.exceptions import ChannelError, ScenarioError
from rearimpact.toml_reader import NAME_RULE, Table, is_name, read_toml
from rearimpact.validation.corridor import Corridor, read_outline

CATALOGUE = Path(__file__).resolve().parents[1] / "data" / "validation"
"""The shipped experiments, one folder each."""
EXPERIMENT_FILE = "experiment.toml"
ROLES = ("calibration", "prediction")
FORMATS = ("outline",)
TIME_UNITS = {"s": 1.0, "ms": 1e-3}
"""Time units a curve may state, and their size [s]."""
UNITS = {
    ("deg", "deg"): 1.0,
    ("rad", "deg"): 57.29577951308232,
    ("mm", "mm"): 1.0,
    ("m", "mm"): 1e3,
    ("m/s²", "m/s²"): 1.0,
    ("g", "m/s²"): G,
}
"""Factor from a curve's unit to its channel's, by (curve unit, channel unit)."""


@dataclass(frozen=True)
class Curve:
    """One experimental response and the model channel it is compared with.

    Attributes:
        name: the curve's name (unique in its experiment).
        channel: the model channel.
        unit: the curve's unit as its file gives it.
        corridor: the corridor, time [s] and values in the channel's unit.
    """

    name: str
    channel: str
    unit: str
    corridor: Corridor


@dataclass(frozen=True)
class Experiment:
    """A validated ``experiment.toml`` (module docstring), its corridors read.

    Attributes:
        folder: the experiment's folder.
        id: its name, the folder's.
        title: one line.
        role: ``"calibration"`` or ``"prediction"``.
        scenario: the run.
        conditions: the set-up, in words.
        source: ``citation``, ``data``, ``licence`` and ``licence_file``.
        curves: the compared responses.
    """

    folder: Path
    id: str
    title: str
    role: str
    scenario: Scenario
    conditions: str
    source: dict[str, str]
    curves: tuple[Curve, ...]


def _curve(table: Table) -> tuple[str, str, str, Corridor]:
    name = table.string("name")
    channel = table.string("channel")
    path = table.file("file")
    table.string("format", choices=FORMATS)
    columns = table.raw("columns")
    if not (isinstance(columns, list) and columns and all(isinstance(c, str) for c in columns)):
        raise table.fail(
            "columns",
            columns,
            "allowed: the header cells naming the curve's columns, a list of strings",
        )
    time_unit = table.string("time_unit", choices=tuple(TIME_UNITS))
    unit = table.string("unit", choices=tuple(sorted({u for u, _ in UNITS})))
    table.done()
    return name, channel, unit, read_outline(path, tuple(columns), TIME_UNITS[time_unit])


SHIPPED_OCCUPANT = "occupant_50m.urdf"
"""The occupant of a catalogue scenario that names none: the 50th-percentile male."""


def shipped_occupant() -> Path:
    """Return the shipped :data:`SHIPPED_OCCUPANT` URDF.

    An installed wheel carries it in ``rearimpact/_shipped/urdf/``, a checkout in
    ``urdf/`` beside the package (the layout of the packaging work, rearimpact.shipped).

    Raises:
        ScenarioError: neither place holds it (a broken install); names both.
    """
    package = Path(__file__).resolve().parents[1]
    places = (
        package / "_shipped" / "urdf" / SHIPPED_OCCUPANT,
        package.parent / "urdf" / SHIPPED_OCCUPANT,
    )
    found = next((p for p in places if p.is_file()), None)
    if found is None:
        raise ScenarioError(
            f"the shipped occupant {SHIPPED_OCCUPANT} is missing (looked in "
            f"{places[0]} and {places[1]}); allowed: an installed rearimpact "
            "or a checkout of the repository"
        )
    return found


def _catalogue_scenario(path: Path) -> Scenario:
    """Load a catalogue scenario, its occupant the shipped one unless it names a URDF."""
    data = read_scenario_data(path)
    occupant = data.get("occupant", {})
    if isinstance(occupant, dict) and "urdf" not in occupant:
        data = {**data, "occupant": {**occupant, "urdf": str(shipped_occupant())}}
    return scenario_from_data(data, path)


def load_experiment(folder: str | Path) -> Experiment:
    """Read and check an experiment folder (module docstring).

    Raises:
        ScenarioError: a bad key of ``experiment.toml`` or of its scenario.
        ChannelError: a corridor that is missing or malformed.
    """
    folder = Path(folder).resolve()
    path = folder / EXPERIMENT_FILE
    top = Table(path, "", read_toml(path))
    ident = top.string("id")
    if ident != folder.name or not is_name(ident):
        raise top.fail("id", ident, f"allowed: the folder's name {folder.name!r} ({NAME_RULE})")
    title = top.string("title")
    role = top.string("role", choices=ROLES)
    scenario = _catalogue_scenario(top.file("scenario"))
    conditions = top.string("conditions")
    src = top.table("source")
    source = {key: src.string(key) for key in ("citation", "data", "licence")}
    source["licence_file"] = str(src.file("licence_file"))
    src.done()
    raw = top.raw("curves")
    if not (isinstance(raw, list) and raw and all(isinstance(c, dict) for c in raw)):
        raise top.fail("curves", raw, "allowed: one or more [[curves]] tables")
    curves, names = [], set()
    for k, data in enumerate(raw):
        table = Table(path, f"curves[{k}]", data)
        name, channel, unit, corridor = _curve(table)
        if name in names:
            raise table.fail("name", name, "allowed: a name no other curve has")
        names.add(name)
        curves.append((name, channel, unit, corridor))
    top.done()
    return Experiment(
        folder, ident, title, role, scenario, conditions, source, tuple(Curve(*c) for c in curves)
    )


def check_channels(experiment: Experiment, recorded: dict[str, str]) -> tuple[Curve, ...]:
    """Return the curves in their channels' units, each channel one the run records.

    Args:
        experiment: the experiment.
        recorded: unit by channel name of what its scenario's run records
            (:func:`~rearimpact.engine.channel_catalogue.channel_catalogue`).

    Raises:
        ChannelError: a channel the run does not record, or a unit that does not convert
            to the channel's.
    """
    out = []
    for curve in experiment.curves:
        where = f"{experiment.folder / EXPERIMENT_FILE}: curve {curve.name!r}"
        if curve.channel not in recorded:
            raise ChannelError(
                f"{where}: channel {curve.channel!r} is not recorded by the run "
                f"of {experiment.scenario.path.name}; see rearimpact channels "
                f"{experiment.scenario.path}"
            )
        factor = UNITS.get((curve.unit, recorded[curve.channel]))
        if factor is None:
            raise ChannelError(
                f"{where}: unit {curve.unit!r} does not convert to the unit "
                f"{recorded[curve.channel]!r} of channel {curve.channel!r}"
            )
        bounds = tuple((t, v * factor) for t, v in curve.corridor.bounds)
        out.append(
            Curve(
                curve.name,
                curve.channel,
                recorded[curve.channel],
                Corridor(curve.corridor.name, bounds),
            )
        )
    return tuple(out)


def catalogue(root: str | Path | None = None, only: str | None = None) -> tuple[Path, ...]:
    """Return the experiment folders under ``root`` (those with an ``experiment.toml``).

    Args:
        root: the catalogue folder; ``None`` for the shipped one, :data:`CATALOGUE`.
        only: the one experiment to return.

    Raises:
        ScenarioError: ``root`` holds no experiment, or ``only`` names none of them.
    """
    root = CATALOGUE if root is None else Path(root)
    folders = tuple(sorted(p.parent for p in Path(root).glob(f"*/{EXPERIMENT_FILE}")))
    if not folders:
        raise ScenarioError(f"--catalogue {root}: holds no folder with an {EXPERIMENT_FILE}")
    if only is None:
        return folders
    chosen = tuple(f for f in folders if f.name == only)
    if not chosen:
        raise ScenarioError(
            f"--only {only}: no such experiment in {root}; allowed: "
            f"{', '.join(f.name for f in folders)}"
        )
    return chosen
