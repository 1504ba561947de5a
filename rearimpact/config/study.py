"""Study files: a base scenario, the scenario keys to vary, the design and the metrics.

Layout (paths relative to the study file)::

    name = "seatback_backset"                # default: the file stem
    description = "..."
    base = "../headrest_22deg.toml"          # required: the scenario every case starts from

    [fixed]                                  # scenario keys set in every case
    "simulation.duration" = 0.3

    [design]
    type = "grid"                            # grid, list or lhs

    [design.parameters]                      # grid: the values of each key (full factorial)
    "seat.back_angle_deg" = [9.0, 22.0, 35.0]
    "seat.backset" = [0.0, 0.05, 0.1]

    [[metrics]]
    channel = "head_chest_rotation_deg"
    stat = "max"                             # max, min or absmax
    name = "head_chest_peak_deg"             # default: <channel>_<stat>

    [[metrics]]
    criterion = "NIC"                        # a name of rearimpact.analysis.injury.injury_criteria

A ``list`` design gives explicit cases, each setting the same keys::

    [[design.cases]]
    "seat.back_angle_deg" = 9.0
    "seat.backset" = 0.0

An ``lhs`` design draws ``samples`` cases by Latin hypercube (``scipy.stats.qmc``, seeded)
between ``[low, high]`` of each key::

    [design]
    type = "lhs"
    samples = 20
    seed = 1
    [design.parameters]
    "seat.back_angle_deg" = [9.0, 35.0]

A ``sensitivity`` design draws the cases of a global sensitivity analysis (``rearimpact
sensitivity``; :mod:`rearimpact.config.sampling`); ``method``, ``samples`` and ``seed`` are
its defaults, which the command's options override::

    [design]
    type = "sensitivity"
    method = "morris"                        # morris (default) or sobol
    samples = 10                             # Morris trajectories / Sobol base points
    seed = 1                                 # default 1
    [design.parameters]
    "seat.backset" = [0.10, 0.18]
    "posture.head_level" = { distribution = "normal", mean = 0.77, sd = 0.08, bounds = [0.5, 1] }

The parameters of an ``lhs`` or ``sensitivity`` design are ``[low, high]`` (uniform) or a
distribution table (:mod:`rearimpact.config.distributions`: uniform, normal, triangular).

Keys are dotted scenario keys (``seat.backset``, ``pulse.delta_v``, ``belts.lap.slack``,
``occupant.urdf``), quoted or written as TOML dotted keys. A value of a joint law is the
scenario key ``joints.<joint>.<axis>.<key>`` (``joints.<joint>.<key>`` for a revolute
joint): it replaces that value of the joint set the base scenario names
(:func:`rearimpact.model.joint_laws.read_law_values`), e.g.
``"joints.neck.y.k1_neg" = [10.0, 75.0]`` the extension stiffness [N·m/rad] of both neck
joints (the group ``neck``), ``"joints.neck.y.lower"`` their extension stop [rad]; the
varied laws are part of each case's settled-state key. A key must be one the scenario
parser reads for the base scenario (a posture joint or a belt must already be in it), and
name a value, not a table (``seat.backset``, not ``seat``); file paths among the values are
relative to the base scenario file, as they are inside it. Every number must be finite
(within the range of a float). The values of each case are checked when the case runs: a
bad value fails that case only. A design has at most :data:`MAX_CASES` cases.

The metrics are checked by :func:`rearimpact.studies.study_check.check_metrics` against a short
run of the first valid case before a sweep runs any case.

Several base scenarios: ``bases = ["../headrest_35deg.toml", "../no_headrest_35deg.toml"]``
instead of ``base`` runs every point of the design on every base (point by point: case
``k`` is point ``k // len(bases)`` on base ``k % len(bases)``); every key must then be one
each base reads. The results table gets a ``base`` column (the scenario file's stem). A
``sensitivity`` design takes one base (its indices belong to one scenario).

The ranges of an ``lhs`` or ``sensitivity`` design may be those of another study file,
``parameters_from = "paper_unknowns.toml"`` in ``[design]`` instead of
``[design.parameters]``: that file's ``[design.parameters]`` table, read as if written here.

Time histories (``rearimpact reproduce --bands``, :mod:`rearimpact.studies.curves`)::

    [curves]
    channels = ["head_chest_rotation_deg"]   # stored per case in <out>/curves/
    interval = 0.001                         # [s] between stored samples (default 1 ms)

Each curve channel also gets a ``max`` metric (``<channel>_max``, taken at the full output
rate) unless the study already has one.

The channels each saved case result keeps (``sweep --save-results``;
:mod:`rearimpact.studies.saved_channels`)::

    [output]
    channels = ["head_chest_rotation_deg", "headrest_force_N"]

A saved result then holds these channels, those of the metrics and curves, and those the
injury criteria read when the study has a criterion metric, besides the state and
kinematics; without ``[output]`` it holds every channel.
"""

from __future__ import annotations

import copy
import itertools
import math
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from rearimpact.config.distributions import Distribution, is_distribution_table, read_distribution
from rearimpact.config.sampling import METHODS, Sampling, case_count, draw, samples_allowed
from rearimpact.config.scenario import Scenario, read_scenario_data, scenario_from_data
from rearimpact.exceptions import RearImpactError, ScenarioError
from rearimpact.toml_reader import Table, is_number, read_toml

DESIGNS = ("grid", "list", "lhs", "sensitivity")
STATS = ("max", "min", "absmax")
CURVE_INTERVAL = 1e-3
"""Default time between the stored samples of a case's curves [s]."""
MAX_CASES = 100_000
"""Most cases a design may have."""

Value = bool | int | float | str


@dataclass(frozen=True)
class Metric:
    """One number collected from each case, and the time it occurs at.

    Either a statistic of a result channel, or an injury criterion of
    :func:`rearimpact.analysis.injury.injury_criteria` (by its name there, e.g. ``NIC``, ``Nkm``).

    Attributes:
        channel: result channel name (e.g. ``head_chest_rotation_deg``), or ``""``.
        stat: for a channel: ``max``, ``min`` or ``absmax`` (the signed sample of largest
            magnitude).
        criterion: injury criterion name, or ``""``.
        name: table column of the value; its time [s] goes in ``<name>_time_s``. Default
            ``<channel>_<stat>``, or the criterion name with spaces as underscores.
    """

    channel: str = ""
    stat: str = "max"
    criterion: str = ""
    name: str = ""

    def __post_init__(self) -> None:
        if bool(self.channel) == bool(self.criterion):
            raise ScenarioError(
                f"Metric(channel={self.channel!r}, criterion="
                f"{self.criterion!r}); allowed: exactly one of the two"
            )
        if self.stat not in STATS:
            raise ScenarioError(f"Metric.stat = {self.stat!r}; allowed: one of {', '.join(STATS)}")
        if not self.name:
            default = (
                f"{self.channel}_{self.stat}"
                if self.channel
                else re.sub(r"\W+", "_", self.criterion)
            )
            object.__setattr__(self, "name", default)

    @property
    def columns(self) -> tuple[str, str]:
        """The value's and the time's table columns."""
        return self.name, f"{self.name}_time_s"

    def evaluate(self, time: np.ndarray, x: np.ndarray) -> tuple[float, float]:
        """Return the channel statistic of ``x`` (channel unit) and its time [s]."""
        y = np.abs(x) if self.stat == "absmax" else (-x if self.stat == "min" else x)
        k = int(np.argmax(y))
        return float(x[k]), float(time[k])


@dataclass(frozen=True)
class Case:
    """One run of a study.

    Attributes:
        index: position in the design, from 0.
        values: the varied scenario keys and their values, in the study's parameter order.
        base: index of its base scenario in :attr:`Study.bases`.
    """

    index: int
    values: dict[str, Value]
    base: int = 0

    @property
    def id(self) -> str:
        """Stable name, e.g. ``case_0007``."""
        return f"case_{self.index:04d}"


@dataclass(frozen=True)
class Curves:
    """The channels whose time history each case stores, and their sampling.

    Attributes:
        channels: result channel names.
        interval: time between stored samples [s].
    """

    channels: tuple[str, ...]
    interval: float = CURVE_INTERVAL


def _channel_list(table: Table, key: str) -> tuple[str, ...]:
    """Read ``key`` of ``table``: a non-empty list of distinct channel names."""
    channels = table.raw(key)
    ok = isinstance(channels, list) and channels and all(isinstance(c, str) and c for c in channels)
    if not ok or len(set(channels)) != len(channels):
        raise table.fail(
            key,
            channels,
            "allowed: a non-empty list of distinct channel names (rearimpact channels lists them)",
        )
    return tuple(channels)


@dataclass(frozen=True)
class Study:
    """A validated study (see the module docstring for the file).

    Attributes:
        path: the study file.
        name: study name.
        description: free text.
        base: the (first) base scenario file.
        base_data: its parsed tables.
        fixed: scenario keys set in every case.
        design: ``grid``, ``list``, ``lhs`` or ``sensitivity``.
        parameters: the varied keys, in order.
        cases: every case of the design.
        metrics: what each case reports.
        distributions: each varied key's distribution (``lhs`` and ``sensitivity``).
        sampling: the drawn points of a ``sensitivity`` design, else None.
        bases: every base scenario file (``(base,)`` for a study with one).
        bases_data: their parsed tables.
        curves: the time histories each case stores, or None.
        output_channels: the channels ``[output]`` asks a saved case result to keep, or
            None for every channel.
    """

    path: Path
    name: str
    description: str
    base: Path
    base_data: dict
    fixed: dict[str, Value]
    design: str
    parameters: tuple[str, ...]
    cases: tuple[Case, ...]
    metrics: tuple[Metric, ...]
    distributions: dict[str, Distribution] = field(default_factory=dict)
    sampling: Sampling | None = None
    bases: tuple[Path, ...] = ()
    bases_data: tuple[dict, ...] = ()
    curves: Curves | None = None
    output_channels: tuple[str, ...] | None = None

    def base_of(self, case: Case) -> Path:
        """Return the base scenario file of ``case``."""
        return self.bases[case.base] if self.bases else self.base

    def case_data(self, case: Case) -> dict:
        """Return the case's base scenario tables with the fixed and the case's keys set."""
        base_data = self.bases_data[case.base] if self.bases_data else self.base_data
        data = with_overrides(base_data, {**self.fixed, **case.values})
        data["name"] = f"{self.name}_{case.id}"
        return data

    def scenario(self, case: Case) -> Scenario:
        """Validate and return one case's scenario.

        Raises:
            ScenarioError: a value of the case is not allowed.
        """
        return scenario_from_data(self.case_data(case), self.base_of(case))


def with_overrides(data: dict, overrides: dict[str, Any]) -> dict:
    """Return a deep copy of ``data`` with each dotted key set (tables created as needed)."""
    out = copy.deepcopy(data)
    for key, value in overrides.items():
        *tables, leaf = key.split(".")
        node = out
        for name in tables:
            node = node.setdefault(name, {})
        node[leaf] = copy.deepcopy(value)
    return out


def flatten(
    data: dict, prefix: str = "", leaf: Callable[[Any], bool] = lambda v: False
) -> dict[str, Any]:
    """Flatten nested tables into dotted keys: ``{"seat": {"backset": 0}}`` -> ``seat.backset``.

    A table for which ``leaf`` is true is kept as a value (e.g. a distribution table).
    """
    out: dict[str, Any] = {}
    for key, value in data.items():
        dotted = f"{prefix}.{key}" if prefix else key
        nested = isinstance(value, dict) and not leaf(value)
        out.update(flatten(value, dotted, leaf) if nested else {dotted: value})
    return out


class _Asked(dict):
    """Parsed tables recording, per table, which keys the scenario parser asked for."""

    def __init__(self, data: dict) -> None:
        super().__init__({k: _Asked(v) if isinstance(v, dict) else v for k, v in data.items()})
        self.asked: dict[str, None] = {}

    def __contains__(self, key: object) -> bool:
        self.asked[key] = None
        return super().__contains__(key)


def _walk(root: _Asked, key: str) -> tuple[_Asked, int]:
    """Follow ``key`` through existing tables; return the last table and parts consumed."""
    parts = key.split(".")
    node = root
    for i, part in enumerate(parts[:-1]):
        child = dict.get(node, part)
        if not isinstance(child, _Asked):
            return node, i
        node = child
    return node, len(parts) - 1


def _table_at(root: _Asked, key: str, base: Path) -> _Asked | None:
    """Return the table ``key`` names (an existing one, or one the parser accepts), or None."""
    node, _ = _walk(root, key)
    leaf = key.split(".")[-1]
    value = dict.get(node, leaf)
    if value is not None:
        return value if isinstance(value, _Asked) else None
    probe = _Asked({})
    dict.__setitem__(node, leaf, probe)
    try:
        scenario_from_data(root, base)
    except RearImpactError:
        return None
    finally:
        dict.__delitem__(node, leaf)
    return probe


def check_keys(study_path: Path, base_data: dict, base: Path, keys: list[str]) -> None:
    """Raise unless every dotted key is a value the scenario parser reads for ``base_data``.

    Raises:
        ScenarioError: one message naming every unknown key and the keys allowed in its table,
            or a key that names a table rather than a value in it.
    """
    root = _Asked(base_data)
    scenario_from_data(root, base)
    for key in keys:
        parts = key.split(".")
        while True:
            node, depth = _walk(root, key)
            part = parts[depth]
            if depth == len(parts) - 1 or part not in node.asked or dict.__contains__(node, part):
                break
            dict.__setitem__(node, part, _Asked({}))
            try:
                scenario_from_data(root, base)
            except ScenarioError:
                dict.__delitem__(node, part)
                break
    unknown = []
    for key in keys:
        node, depth = _walk(root, key)
        parts = key.split(".")
        if depth < len(parts) - 1 or parts[-1] not in node.asked:
            table = ".".join(parts[:depth]) or "(top level)"
            unknown.append(
                f"scenario key = {key!r}; allowed: a key of [{table}]: {', '.join(node.asked)}"
            )
    if unknown:
        raise ScenarioError(f"{study_path}: {'; '.join(unknown)} (base scenario {base})")
    for key in keys:
        table = _table_at(root, key, base)
        if table is not None:
            inside = ", ".join(f"{key}.{k}" for k in table.asked) or "(none)"
            raise ScenarioError(
                f"{study_path}: scenario key {key} names the table [{key}] of "
                f"base scenario {base}, not a value; allowed: a key inside it: "
                f"{inside}"
            )


def _finite(value: Any) -> bool:
    """False for a number that is not finite or lies beyond the floats; True otherwise."""
    return isinstance(value, bool) or not isinstance(value, int | float) or is_number(value)


def _bad_number(value: Any) -> Any:
    """Return the first non-finite number in ``value`` (nested lists and tables), or None."""
    items = value.values() if isinstance(value, dict) else value
    if isinstance(value, dict | list):
        return next((bad for bad in map(_bad_number, items) if bad is not None), None)
    return None if _finite(value) else value


def _scalar(value: Any) -> bool:
    return isinstance(value, bool | str) or is_number(value)


def _identity(value: Value) -> tuple[str, Value]:
    """What makes two grid values the same run: numbers by value (-0.0 is 0.0), others as is."""
    if isinstance(value, bool | str):
        return type(value).__name__, value
    return "number", float(value) + 0.0


def _grid(table: Table) -> tuple[tuple[str, ...], list[dict[str, Value]]]:
    params = flatten(table.raw("parameters"))
    if not params:
        raise table.fail("parameters", {}, "allowed: a table of scenario keys")
    for key, values in params.items():
        ok = isinstance(values, list) and values and all(map(_scalar, values))
        if not ok or len(set(map(_identity, values))) != len(values):
            raise table.fail(
                f"parameters.{key}",
                values,
                "allowed: a non-empty list of distinct finite numbers, strings or "
                "booleans (22 and 22.0, or 0.0 and -0.0, are the same number)",
            )
    keys = tuple(params)
    if math.prod(map(len, params.values())) > MAX_CASES:
        raise table.fail(
            "parameters",
            {k: len(v) for k, v in params.items()},
            f"(values per key) allowed: at most {MAX_CASES} cases in all",
        )
    return keys, [
        dict(zip(keys, combo, strict=True)) for combo in itertools.product(*params.values())
    ]


def _list(table: Table) -> tuple[tuple[str, ...], list[dict[str, Value]]]:
    raw = table.raw("cases")
    if not isinstance(raw, list) or not raw or not all(isinstance(c, dict) for c in raw):
        raise table.fail("cases", raw, "allowed: a non-empty array of tables ([[design.cases]])")
    cases = [flatten(c) for c in raw]
    keys = tuple(cases[0])
    for i, case in enumerate(cases):
        if set(case) != set(keys):
            raise table.fail(
                f"cases[{i}]",
                raw[i],
                f"allowed: a table setting the same keys as cases[0]: {', '.join(keys)}",
            )
        bad = [k for k, v in case.items() if not _scalar(v)]
        if bad:
            raise table.fail(
                f"cases[{i}].{bad[0]}", case[bad[0]], "allowed: a finite number, string or boolean"
            )
    return keys, [{k: c[k] for k in keys} for c in cases]


def _integer(table: Table, name: str, lo: int, hi: int, default: Any = None) -> int:
    allowed = f"allowed: an integer >= {lo} and <= {hi}"
    value = table.raw(name, allowed=allowed) if default is None else table.raw(name, default)
    if not isinstance(value, int) or isinstance(value, bool) or not lo <= value <= hi:
        raise table.fail(name, value, allowed)
    return value


def _parameters_table(table: Table) -> Table:
    """Return the ``[design]`` table holding the parameters: this one, or parameters_from's."""
    source = table.file("parameters_from", None)
    if source is None:
        return table
    if "parameters" in table.data:
        raise table.fail(
            "parameters_from",
            table.data["parameters_from"],
            "allowed: either parameters_from or [design.parameters], not both",
        )
    return Table(source, "", read_toml(source)).table("design")


def _distributions(table: Table) -> dict[str, Distribution]:
    table = _parameters_table(table)
    specs = flatten(table.raw("parameters"), leaf=is_distribution_table)
    if not specs:
        raise table.fail("parameters", {}, "allowed: a table of scenario keys")
    return {key: read_distribution(table, f"parameters.{key}", spec) for key, spec in specs.items()}


def _points(dists: dict[str, Distribution], unit: np.ndarray) -> list[dict[str, Value]]:
    columns = [dist.ppf(unit[:, j]) for j, dist in enumerate(dists.values())]
    return [dict(zip(dists, map(float, row), strict=True)) for row in zip(*columns, strict=True)]


def _lhs(table: Table) -> tuple[dict[str, Distribution], list[dict[str, Value]], None]:
    samples = _integer(table, "samples", 1, MAX_CASES)
    seed = _integer(table, "seed", 0, 2**32 - 1)
    dists = _distributions(table)
    from scipy.stats import qmc  # here: scipy.stats takes about 0.3 s to import

    unit = qmc.LatinHypercube(d=len(dists), seed=seed).random(samples)
    return dists, _points(dists, unit), None


def _sensitivity(table: Table) -> tuple[dict[str, Distribution], list[dict[str, Value]], Sampling]:
    method = table.string("method", "morris", METHODS)
    samples = _integer(table, "samples", 1, MAX_CASES)
    seed = _integer(table, "seed", 0, 2**32 - 1, default=1)
    dists = _distributions(table)
    allowed = samples_allowed(method, samples)
    if allowed:
        raise table.fail("samples", samples, f"{allowed} (method = {method!r})")
    if case_count(method, samples, len(dists)) > MAX_CASES:
        raise table.fail(
            "samples",
            samples,
            f"allowed: at most {MAX_CASES} cases in all ({method} with {len(dists)} parameters)",
        )
    sampling = draw(method, samples, seed, tuple(dists))
    return dists, _points(dists, sampling.unit), sampling


def _curves(top: Table) -> Curves | None:
    """Read the optional ``[curves]`` table."""
    raw = top.raw("curves", None)
    if raw is None:
        return None
    table = Table(top.path, "curves", raw)
    channels = _channel_list(table, "channels")
    interval = table.raw("interval", CURVE_INTERVAL)
    if not (is_number(interval) and not isinstance(interval, bool) and 1e-5 <= interval <= 0.05):
        raise table.fail("interval", interval, "allowed: a number of seconds in [1e-05, 0.05]")
    table.done()
    return Curves(channels, float(interval))


def _output(top: Table) -> tuple[str, ...] | None:
    """Read the optional ``[output]`` table: the channels a saved case result keeps."""
    raw = top.raw("output", None)
    if raw is None:
        return None
    table = Table(top.path, "output", raw)
    channels = _channel_list(table, "channels")
    table.done()
    return channels


def _bases(top: Table) -> tuple[Path, ...]:
    """Read ``base``, or ``bases`` (a list of scenario files)."""
    listed = top.raw("bases", None)
    if listed is None:
        return (top.file("base"),)
    if "base" in top.data:
        raise top.fail("bases", listed, "allowed: either base or bases, not both")
    if (
        not isinstance(listed, list)
        or not listed
        or not all(isinstance(x, str) for x in listed)
        or len(set(listed)) != len(listed)
    ):
        raise top.fail("bases", listed, "allowed: a non-empty list of distinct scenario files")
    files: list[Path] = []
    for i, value in enumerate(listed):
        entry = Table(top.path, "", {f"bases[{i}]": value})
        file = entry.file(f"bases[{i}]")
        if file in files:
            raise entry.fail(
                f"bases[{i}]",
                value,
                f"allowed: a scenario file not already in bases (it is bases[{files.index(file)}])",
            )
        files.append(file)
    return tuple(files)


def _metrics(path: Path, raw: Any, curves: Curves | None = None) -> tuple[Metric, ...]:
    if not isinstance(raw, list) or not raw:
        raise ScenarioError(
            f"{path}: metrics = {raw!r}; allowed: a non-empty array of tables "
            "([[metrics]] with channel and stat)"
        )
    metrics = []
    for i, entry in enumerate(raw):
        table = Table(path, f"metrics[{i}]", entry)
        channel, criterion = table.string("channel", ""), table.string("criterion", "")
        if bool(channel) == bool(criterion):
            raise ScenarioError(
                f"{path}: metrics[{i}] = {entry!r}; allowed: a table with "
                "exactly one of channel or criterion"
            )
        metrics.append(
            Metric(channel, table.string("stat", "max", STATS), criterion, table.string("name", ""))
        )
        table.done()
    for channel in curves.channels if curves else ():
        if not any(m.channel == channel and m.stat == "max" for m in metrics):
            metrics.append(Metric(channel, "max"))
    names = [c for m in metrics for c in m.columns]
    duplicates = sorted({n for n in names if names.count(n) > 1})
    if duplicates:
        raise ScenarioError(
            f"{path}: metrics give the column {duplicates[0]!r} twice; "
            "allowed: distinct names (set name = ...)"
        )
    return tuple(metrics)


def load_study(path: str | Path, design_keys: dict[str, Any] | None = None) -> Study:
    """Read and validate a study file and its base scenario; generate the cases.

    Args:
        path: the study file.
        design_keys: keys of a ``sensitivity`` design replacing the file's (e.g.
            ``{"samples": 8}`` from a command-line option), checked as if the file gave them.

    Raises:
        ScenarioError: naming the file, key, bad value and what is allowed; unknown
            scenario keys are all named in one message with the keys allowed in their table.
    """
    path = Path(path).resolve()
    top = Table(path, "", read_toml(path))
    name = top.string("name", path.stem)
    description = top.string("description", "")
    bases = _bases(top)
    fixed = flatten(top.table("fixed", {}).data)
    for key, value in fixed.items():
        if _bad_number(value) is not None:
            raise top.fail(f"fixed.{key}", value, "allowed: finite numbers (within the floats)")
    design = top.table("design")
    design.data = {**design.data, **(design_keys or {})}
    design.options = {key: f"--{key}" for key in design_keys or {}}
    kind = design.string("type", choices=DESIGNS)
    if design_keys and kind != "sensitivity":
        raise design.fail(
            "type",
            kind,
            f"allowed: 'sensitivity' (a design whose {', '.join(design_keys)} the command sets)",
        )
    dists: dict[str, Distribution] = {}
    sampling = None
    if kind in ("lhs", "sensitivity"):
        dists, values, sampling = {"lhs": _lhs, "sensitivity": _sensitivity}[kind](design)
        keys = tuple(dists)
    else:
        keys, values = {"grid": _grid, "list": _list}[kind](design)
    design.done()
    curves = _curves(top)
    output_channels = _output(top)
    metrics = _metrics(path, top.raw("metrics"), curves)
    top.done()
    if len(bases) > 1 and kind == "sensitivity":
        raise top.fail(
            "bases",
            [str(b) for b in bases],
            "allowed: one base scenario with a "
            "sensitivity design (its indices belong to one scenario); a grid, "
            "list or lhs design runs on several",
        )
    if len(values) * len(bases) > MAX_CASES:
        raise top.fail(
            "bases",
            len(bases),
            f"(bases) allowed: at most {MAX_CASES} cases in "
            f"all ({len(values)} points on each base)",
        )
    clash = sorted(set(keys) & set(fixed))
    if clash:
        raise top.fail(
            f"fixed.{clash[0]}", fixed[clash[0]], "allowed: a key the design does not vary"
        )
    bases_data = tuple(read_scenario_data(base) for base in bases)
    for base, base_data in zip(bases, bases_data, strict=True):
        check_keys(path, base_data, base, [*fixed, *keys])
    points = ((v, b) for v in values for b in range(len(bases)))
    cases = tuple(Case(i, v, b) for i, (v, b) in enumerate(points))
    return Study(
        path,
        name,
        description,
        bases[0],
        bases_data[0],
        fixed,
        kind,
        keys,
        cases,
        metrics,
        dists,
        sampling,
        bases,
        bases_data,
        curves,
        output_channels,
    )
