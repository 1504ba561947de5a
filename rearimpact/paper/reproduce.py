"""Reproduce Huang (1998) Figs 6-15: run the twelve paper scenarios, plot and tabulate them.

Writes into the output directory:

- ``fig06_chest_rotation_09deg.png`` ... ``fig15_head_chest_rotation_no_headrest.png``: the
  paper's ten result figures (time in ms). Figs 14-15 also draw the maxima the paper
  publishes as dashed lines in the colour of the matching curve.
- ``summary.csv``: one row per run, the peak (maximum) of each of :data:`CHANNELS` and the
  time of that peak.
- ``summary.md``: the same peaks, the six published maxima beside this model's values,
  the leave-one-out calibration table (:mod:`rearimpact.paper.leave_one_out_table`), the
  injury criteria of each run (:mod:`rearimpact.analysis.injury`) and its neck loads
  beside published ranges (:mod:`rearimpact.paper.neck_loads`).
- with ``bands_dir`` (``--bands DIR``, a finished study run, :mod:`rearimpact.paper.bands`):
  Figs 14-15 draw each banded curve's 5-95 % band and median behind it, ``summary.md``
  gets the metrics' percentiles beside the nominal values, also in ``bands.csv``.

The paper shows no curves for the maxima it does not print, so only Figs 14-15 are compared
in numbers; Figs 6-13 are for visual comparison with the paper's plots.
"""

from __future__ import annotations

import csv
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from concurrent.futures import as_completed
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from rearimpact.exceptions import ChannelError, RearImpactError, ScenarioError
from rearimpact.outputs import check_files, write_file, write_text
from rearimpact.paper.bands import CSV_FILE as BANDS_CSV
from rearimpact.paper.bands import Band, check_duration, load_bands, write_bands
from rearimpact.paper.huang1998 import PAPER_MAXIMA
from rearimpact.paper.leave_one_out_table import SHIPPED_TABLE, Table, read_table, summary_lines
from rearimpact.paper.neck_loads import neck_load_lines
from rearimpact.paper.validation import ValidationCurve, compare, read_curves
from rearimpact.studies.pool import process_pool

CHANNELS = (
    "chest_rotation_deg",
    "neck_rotation_deg",
    "head_accel_g",
    "chest_accel_g",
    "head_chest_rotation_deg",
    "pelvis_ramp_mm",
    "lap_force_N",
)
"""Channels every run returns and the summary tabulates."""

AXIS_LABELS = {
    "chest_rotation_deg": "chest rotation [deg]",
    "neck_rotation_deg": "neck rotation [deg]",
    "head_accel_g": "head resultant acceleration [g]",
    "chest_accel_g": "chest resultant acceleration [g]",
    "head_chest_rotation_deg": "head rotation relative to chest [deg]",
    "pelvis_ramp_mm": "pelvis ramp up the seatback [mm]",
    "lap_force_N": "lap belt force [N]",
}

COLOURS = ("tab:blue", "tab:orange", "tab:green")
FIGSIZE = (6.4, 4.4)  # [in]
DPI = 150


@dataclass(frozen=True)
class FigureSpec:
    """One of the paper's result figures.

    Attributes:
        number: the paper's figure number.
        stem: output file name without ``.png``.
        title: plot title naming the paper's figure.
        channel: the plotted channel.
        runs: (scenario name, legend label) of each curve, colours in this order.
    """

    number: int
    stem: str
    title: str
    channel: str
    runs: tuple[tuple[str, str], ...]

    def __post_init__(self) -> None:
        if self.channel not in CHANNELS:
            raise ValueError(f"FigureSpec.channel {self.channel!r}; allowed: {CHANNELS}")
        if not 1 <= len(self.runs) <= len(COLOURS):
            raise ValueError(
                f"FigureSpec.runs holds {len(self.runs)} curves; allowed 1 to {len(COLOURS)}"
            )


def _seatback_figures(first: int, part: str, channel: str) -> tuple[FigureSpec, ...]:
    return tuple(
        FigureSpec(
            first + k,
            f"fig{first + k:02d}_{channel.removesuffix('_deg')}_{deg:02d}deg",
            f"Huang (1998) Fig. {first + k}: {part} rotation, seatback {deg}°, 10 g",
            channel,
            ((f"viano_{deg:02d}deg", f"model, seatback {deg}°"),),
        )
        for k, deg in enumerate((9, 22, 35))
    )


def _delta_v_figure(number: int, part: str, channel: str) -> FigureSpec:
    return FigureSpec(
        number,
        f"fig{number}_{channel.removesuffix('_g')}",
        f"Huang (1998) Fig. {number}: {part} acceleration, seatback 22°",
        channel,
        tuple((f"dv_{dv}", f"ΔV = {dv} m/s") for dv in ("4.2", "6.4", "9.6")),
    )


def _seatback_sweep(number: int, prefix: str, case: str) -> FigureSpec:
    return FigureSpec(
        number,
        f"fig{number}_head_chest_rotation_{prefix}",
        f"Huang (1998) Fig. {number}: head rotation relative to chest,\nΔV = 4.2 m/s, {case}",
        "head_chest_rotation_deg",
        tuple((f"{prefix}_{deg:02d}deg", f"seatback {deg}°") for deg in (35, 22, 9)),
    )


FIGURES: tuple[FigureSpec, ...] = (
    *_seatback_figures(6, "chest", "chest_rotation_deg"),
    *_seatback_figures(9, "neck", "neck_rotation_deg"),
    _delta_v_figure(12, "head", "head_accel_g"),
    _delta_v_figure(13, "chest", "chest_accel_g"),
    _seatback_sweep(14, "headrest", "with headrest"),
    _seatback_sweep(15, "no_headrest", "without headrest"),
)
"""The paper's Figs 6-15 in order."""

RUNS: tuple[str, ...] = tuple(dict.fromkeys(name for f in FIGURES for name, _ in f.runs))
"""The twelve scenario names (files ``<name>.toml`` in the scenario directory)."""


@dataclass(frozen=True)
class Run:
    """The channels of one finished run.

    Attributes:
        name: scenario name.
        time: (n,) sample times [s].
        channels: each of :data:`CHANNELS`, shape (n,), in the channel's unit.
        wall: wall-clock time of the run [s].
        criteria: injury criteria by name (:func:`rearimpact.analysis.injury.injury_criteria`).
    """

    name: str
    time: np.ndarray
    channels: dict[str, np.ndarray]
    wall: float
    criteria: dict[str, float] = field(default_factory=dict)

    def peak(self, channel: str) -> tuple[float, float]:
        """Return the maximum of ``channel`` and its time [s]."""
        x = self.channels[channel]
        k = int(np.argmax(x))
        return float(x[k]), float(self.time[k])


def _simulate_one(path: Path, overrides: dict | None) -> Run:
    from rearimpact.analysis.injury import injury_criteria
    from rearimpact.config.scenario import load_scenario
    from rearimpact.engine.simulation import simulate

    start = time.perf_counter()
    scenario = load_scenario(path)
    if overrides:
        scenario = scenario.replace(**overrides)
    result = simulate(scenario)
    channels = {name: np.asarray(result.channel(name), dtype=float) for name in CHANNELS}
    criteria = injury_criteria(result).as_dict()
    return Run(
        path.stem,
        np.asarray(result.time, dtype=float),
        channels,
        time.perf_counter() - start,
        criteria,
    )


def _durations(
    scenario_dir: Path, names: Iterable[str], overrides: dict | None
) -> dict[str, float]:
    """Return the duration [s] each scenario ``names`` runs for with ``overrides``."""
    from rearimpact.config.scenario import load_scenario

    if overrides and "duration" in overrides:
        return dict.fromkeys(names, float(overrides["duration"]))
    return {name: load_scenario(Path(scenario_dir) / f"{name}.toml").duration for name in names}


def run_all(
    scenario_dir: Path,
    workers: int | None = None,
    overrides: dict | None = None,
    log: Callable[[str], None] | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> dict[str, Run]:
    """Run every scenario of :data:`RUNS` in parallel processes.

    Args:
        scenario_dir: directory holding ``<name>.toml`` for every name in :data:`RUNS`.
        workers: number of processes (default: ``os.cpu_count()``).
        overrides: Scenario fields replaced in every run (e.g. a shorter ``duration``).
        log: called with one line as each run finishes.
        progress: called with (runs done, runs in all) as each run finishes.

    Returns:
        The runs by scenario name, in :data:`RUNS` order.

    Raises:
        ScenarioError: a scenario file is missing.
        RearImpactError: a run failed (e.g. a SimulationError: divergence, or an energy
            balance off by more than 1 %); the one-line message names its scenario, the
            first in :data:`RUNS` order of those that failed.
    """
    paths = {name: Path(scenario_dir) / f"{name}.toml" for name in RUNS}
    missing = [str(p) for p in paths.values() if not p.is_file()]
    if missing:
        raise ScenarioError(
            f"reproduce needs scenario files missing from {scenario_dir}: {', '.join(missing)}"
        )
    runs: dict[str, Run] = {}
    with process_pool(workers) as pool:
        futures = {
            pool.submit(_simulate_one, path, overrides): name for name, path in paths.items()
        }
        for future in as_completed(futures):
            if future.exception() is not None:
                pool.shutdown(wait=True, cancel_futures=True)
                name, exc = next(
                    (futures[f], f.exception())
                    for f in futures
                    if not f.cancelled() and f.exception() is not None
                )
                message = " ".join(f"{type(exc).__name__}: {exc}".split())
                raise RearImpactError(
                    f"reproduce: scenario {name} ({paths[name]}) failed: {message}"
                ) from exc
            name = futures[future]
            runs[name] = future.result()
            if log is not None:
                log(f"{name}: done in {runs[name].wall:.1f} s")
            if progress is not None:
                progress(len(runs), len(paths))
    return {name: runs[name] for name in RUNS}


def plot_figure(
    spec: FigureSpec,
    runs: dict[str, Run],
    path: Path,
    curves: Sequence[ValidationCurve] = (),
    bands: Mapping[str, Band] | None = None,
) -> None:
    """Draw one of the paper's figures from finished runs into a PNG file.

    Digitised experimental ``curves`` of this figure's runs and channel are overlaid; the
    ``bands`` of its runs and channel (by scenario name) are drawn behind their curves.
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=FIGSIZE, dpi=DPI, layout="constrained")
    ax = fig.add_subplot()
    for colour, (name, label) in zip(COLOURS, spec.runs, strict=False):
        run = runs[name]
        band = (bands or {}).get(name)
        if band is not None and band.channel == spec.channel:
            ax.fill_between(
                band.time * 1e3,
                band.low,
                band.high,
                color=colour,
                alpha=0.2,
                linewidth=0,
                label=band.label,
            )
            ax.plot(
                band.time * 1e3,
                band.median,
                color=colour,
                linestyle=(0, (1, 1)),
                linewidth=1.0,
                label="median of the band",
            )
        ax.plot(run.time * 1e3, run.channels[spec.channel], color=colour, label=label)
        if name in PAPER_MAXIMA:
            ax.axhline(
                PAPER_MAXIMA[name],
                color=colour,
                linestyle="--",
                linewidth=1.0,
                label=f"paper max {PAPER_MAXIMA[name]:.1f}°",
            )
        for curve in curves:
            if curve.scenario == name and curve.channel == spec.channel:
                ax.plot(
                    curve.time * 1e3,
                    curve.value,
                    color=colour,
                    linestyle=":",
                    linewidth=2.0,
                    label=f"experiment ({curve.header['source']})",
                )
    ax.set_xlabel("time [ms]")
    ax.set_ylabel(AXIS_LABELS[spec.channel])
    ax.set_title(spec.title, fontsize=10)
    ax.grid(alpha=0.3)
    fig.legend(loc="outside lower center", fontsize=8, ncols=3, frameon=False)
    write_file(path, fig.savefig)


def _peak_header() -> list[str]:
    return ["scenario"] + [f"{c}_{part}" for c in CHANNELS for part in ("peak", "time_ms")]


MAXIMA_HEADING = "## Published maxima of head rotation relative to chest (Figs 14-15)"
"""The heading of ``summary.md``'s first table, the paper's maxima beside the model's."""

SUMMARY_CRITERIA = (
    "NIC",
    "Nkm",
    "Nij",
    "HIC15",
    "T1 x-acceleration",
    "head-to-torso rotation",
    "upper_neck fx max",
    "upper_neck fz max",
    "upper_neck my min",
)


def _criteria_table(runs: dict[str, Run]) -> list[str]:
    rows = [
        "| scenario | " + " | ".join(SUMMARY_CRITERIA) + " |",
        "|---|" + "---:|" * len(SUMMARY_CRITERIA),
    ]
    for run in runs.values():
        cells = [f"{run.criteria[c]:.3g}" if c in run.criteria else "n/a" for c in SUMMARY_CRITERIA]
        rows.append(f"| {run.name} | " + " | ".join(cells) + " |")
    return rows


def _validation_table(runs: dict[str, Run], curves: Sequence[ValidationCurve]) -> list[str]:
    rows = [
        "| curve | scenario | channel | ISO/TS 18571 rating | peak error | "
        "time-of-peak error [ms] |",
        "|---|---|---|---:|---:|---:|",
    ]
    for curve in curves:
        run = runs[curve.scenario]
        score = compare(curve, run.time, run.channels[curve.channel])
        rating = (
            "n/a (pip install 'rearimpact[validation]')"
            if score.rating is None
            else f"{score.rating:.3f}"
        )
        rows.append(
            f"| {curve.path.name} | {curve.scenario} | {curve.channel} | {rating} | "
            f"{score.peak_error:+.2f} {curve.header['units']} | "
            f"{score.peak_time_error * 1e3:+.1f} |"
        )
    return rows if curves else ["No digitised curves in the validation folder."]


def check_curves(curves: Sequence[ValidationCurve]) -> None:
    """Raise if a curve names a scenario or channel that the reproduction does not have."""
    for curve in curves:
        if curve.scenario not in RUNS or curve.channel not in CHANNELS:
            raise ChannelError(
                f"{curve.path}: scenario '{curve.scenario}' / channel '{curve.channel}' is not "
                f"reproduced; scenarios: {', '.join(RUNS)}; channels: {', '.join(CHANNELS)}"
            )


def write_summary(
    runs: dict[str, Run],
    out_dir: Path,
    curves: Sequence[ValidationCurve] = (),
    leave_one_out: tuple[Table, Path] | None = None,
) -> list[str]:
    """Write ``summary.csv`` and ``summary.md``; return the comparison table's lines.

    ``leave_one_out`` is a table and the file it was read from, shown after the maxima.
    """

    def write_csv(path: Path) -> None:
        with path.open("w", newline="") as handle:
            writer = csv.writer(handle)
            writer.writerow([*_peak_header(), "wall_s"])
            for run in runs.values():
                cells = [
                    f"{v:.6g}" for c in CHANNELS for v in (run.peak(c)[0], run.peak(c)[1] * 1e3)
                ]
                writer.writerow([run.name, *cells, f"{run.wall:.2f}"])

    write_file(out_dir / "summary.csv", write_csv)
    comparison = [
        "| figure | scenario | paper max [deg] | model max [deg] | at [ms] | model − paper [deg] |",
        "|---|---|---:|---:|---:|---:|",
    ]
    for spec in FIGURES:
        for name, _ in spec.runs:
            if name in PAPER_MAXIMA:
                value, at = runs[name].peak(spec.channel)
                paper = PAPER_MAXIMA[name]
                comparison.append(
                    f"| {spec.number} | {name} | {paper:.1f} | {value:.1f} "
                    f"| {at * 1e3:.1f} | {value - paper:+.1f} |"
                )
    peaks = [
        "| scenario | " + " | ".join(AXIS_LABELS[c] for c in CHANNELS) + " |",
        "|---|" + "---:|" * len(CHANNELS),
    ]
    for run in runs.values():
        cells = [f"{v:.2f} at {t * 1e3:.1f} ms" for v, t in map(run.peak, CHANNELS)]
        peaks.append(f"| {run.name} | " + " | ".join(cells) + " |")
    text = [
        "# Huang (1998) reproduction",
        "",
        MAXIMA_HEADING,
        "",
        *comparison,
        "",
        "## Leave-one-out calibration: how well the model predicts each maximum",
        "",
        *(summary_lines(*leave_one_out) if leave_one_out else ["No leave-one-out table."]),
        "",
        "## Peak (maximum) of each channel and its time",
        "",
        *peaks,
        "",
        "## Injury criteria (rearimpact.analysis.injury: filters and windows there)",
        "",
        *_criteria_table(runs),
        "",
        "## Neck loads beside published ranges (rearimpact.paper.neck_loads)",
        "",
        *neck_load_lines({run.name: run.criteria for run in runs.values()}),
        "",
        "## Validation against digitised experimental curves (rearimpact.paper.validation)",
        "",
        *_validation_table(runs, curves),
        "",
    ]
    write_text(out_dir / "summary.md", "\n".join(text))
    return comparison


def overview_lines(out_dir: Path) -> list[str]:
    """Return the short overview ``rearimpact reproduce`` prints.

    The published maxima beside the model's (the first table of ``summary.md`` in
    ``out_dir``) and where the full summary is.
    """
    path = Path(out_dir) / "summary.md"
    text = path.read_text(encoding="utf-8").split("\n")
    start = text.index(MAXIMA_HEADING)
    end = next(k for k in range(start + 1, len(text)) if text[k].startswith("## "))
    table = [line for line in text[start + 1 : end] if line]
    return [MAXIMA_HEADING.removeprefix("## ") + ":", *table, f"full summary: {path}"]


def reproduce(
    out_dir: Path,
    scenario_dir: Path,
    workers: int | None = None,
    overrides: dict | None = None,
    log: Callable[[str], None] | None = None,
    validation_dir: Path | None = None,
    progress: Callable[[int, int], None] | None = None,
    bands_dir: Path | None = None,
    leave_one_out: Path | None = SHIPPED_TABLE,
) -> Path:
    """Run the paper's twelve scenarios and write Figs 6-15 and the summary.

    Args:
        out_dir: output directory (created if needed).
        scenario_dir: directory holding the scenario files named in :data:`RUNS`.
        workers: number of processes (default: ``os.cpu_count()``).
        overrides: Scenario fields replaced in every run, e.g.
            ``dict(duration=0.02, settle_time=0.02, output_interval=1e-3)`` for a quick check.
        log: called with one line as each run finishes.
        validation_dir: folder of digitised curves (see :mod:`rearimpact.paper.validation`),
            overlaid on their figures and rated in the summary.
        progress: called with (runs done, runs in all) as each run finishes.
        bands_dir: a finished study run whose Fig 14-15 bands to draw and tabulate
            (:func:`rearimpact.paper.bands.load_bands`), read before any run starts; its
            curves must last as long as the runs (:func:`~rearimpact.paper.bands.check_duration`).
        leave_one_out: the leave-one-out table to show (default: the shipped one;
            ``None``: none).

    Returns:
        ``out_dir``.

    Raises:
        ScenarioError: a scenario file is missing.
        ResultError: ``bands_dir`` is not a usable study run.
        CalibrationError: the leave-one-out table is malformed (before any run).
        RearImpactError: a run failed; the one-line message names its scenario.
    """
    curves = read_curves(validation_dir) if validation_dir else []
    check_curves(curves)
    bands = load_bands(bands_dir, scenario_dir) if bands_dir is not None else None
    if bands is not None:
        check_duration(bands, _durations(scenario_dir, bands.bands, overrides))
    table = None if leave_one_out is None else (read_table(leave_one_out), Path(leave_one_out))
    inputs = [p for p in (scenario_dir, validation_dir, bands_dir, leave_one_out) if p]
    names = [f"{spec.stem}.png" for spec in FIGURES] + ["summary.csv", "summary.md"]
    out_dir = check_files(out_dir, names + ([BANDS_CSV] if bands else []), "--out", inputs)
    runs = run_all(scenario_dir, workers, overrides, log, progress)
    out_dir.mkdir(parents=True, exist_ok=True)
    for spec in FIGURES:
        plot_figure(
            spec, runs, out_dir / f"{spec.stem}.png", curves, bands.bands if bands else None
        )
    write_summary(runs, out_dir, curves, table)
    if bands is not None:
        write_bands(bands, runs, out_dir)
    return out_dir
