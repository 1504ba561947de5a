"""The PNG plots of a sweep: each metric against each varied key, a heat map for a grid.

``<metric>_vs_<key>.png`` for each metric and varied key, and ``<metric>_heatmap.png``
for a two-key grid, drawn from the sweep's results table (:func:`plot_sweep`).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from rearimpact.config.study import Case, Metric, Study, Value
from rearimpact.outputs import write_file
from rearimpact.studies.results_table import TABLE, cell_text, read_table

FIGSIZE = (6.4, 4.8)  # [in]
DPI = 150


def _numeric(values: list[Value]) -> bool:
    return all(isinstance(v, int | float) and not isinstance(v, bool) for v in values)


def _metric_values(
    study: Study, table: Path
) -> tuple[list[Case], np.ndarray, dict[str, np.ndarray]]:
    """Return the table's cases, which failed, and each metric's values (NaN if none)."""
    columns, rows = read_table(table)
    ids = {case.id: case for case in study.cases}
    cases = [ids[row[0]] for row in rows]
    failed = np.array([row[columns.index("status")] != "ok" for row in rows], dtype=bool)
    values = {
        m.name: np.array([float(row[columns.index(m.name)] or "nan") for row in rows])
        for m in study.metrics
    }
    return cases, failed, values


def _heatmap(
    study: Study, cases: list[Case], failed: np.ndarray, metric: Metric, y: np.ndarray, path: Path
) -> None:
    from matplotlib import colormaps
    from matplotlib.figure import Figure

    kx, ky = study.parameters
    xs = list(dict.fromkeys(case.values[kx] for case in study.cases))
    ys = list(dict.fromkeys(case.values[ky] for case in study.cases))
    grid = np.full((len(ys), len(xs)), np.nan)
    labels = np.full(grid.shape, "not run", dtype=object)
    for case, value, bad in zip(cases, y, failed, strict=True):
        cell = ys.index(case.values[ky]), xs.index(case.values[kx])
        grid[cell] = value
        labels[cell] = "failed" if bad else ("n/a" if math.isnan(value) else f"{value:.3g}")
    fig = Figure(figsize=FIGSIZE, dpi=DPI, layout="constrained")
    ax = fig.add_subplot()
    cmap = colormaps["viridis"].with_extremes(bad="lightgrey")
    image = ax.imshow(np.ma.masked_invalid(grid), origin="lower", aspect="auto", cmap=cmap)
    finite = grid[np.isfinite(grid)]
    middle = (finite.min() + finite.max()) / 2 if finite.size else 0.0
    for (i, j), value in np.ndenumerate(grid):
        ax.text(
            j,
            i,
            labels[i, j],
            ha="center",
            va="center",
            fontsize=8,
            color="white" if math.isnan(value) or value < middle else "black",
        )
    ax.set_xticks(range(len(xs)), [cell_text(v) for v in xs])
    ax.set_yticks(range(len(ys)), [cell_text(v) for v in ys])
    ax.set_xlabel(kx)
    ax.set_ylabel(ky)
    ax.set_title(f"{study.name}: {metric.name}", fontsize=10)
    fig.colorbar(image, ax=ax, label=metric.name)
    write_file(path, fig.savefig, "--out")


def _against(
    study: Study,
    cases: list[Case],
    failed: np.ndarray,
    metric: Metric,
    y: np.ndarray,
    key: str,
    path: Path,
) -> None:
    from matplotlib.figure import Figure

    fig = Figure(figsize=FIGSIZE, dpi=DPI, layout="constrained")
    ax = fig.add_subplot()
    others = [k for k in study.parameters if k != key]
    groups: dict[tuple, list[int]] = {}
    for i, case in enumerate(cases):
        groups.setdefault(tuple(case.values[k] for k in others), []).append(i)
    lines = study.design == "grid" and len(groups) <= 10
    numeric = _numeric([case.values[key] for case in study.cases])
    for label, members in groups.items():
        if numeric:
            members.sort(key=lambda i: cases[i].values[key])
        x = [cases[i].values[key] if numeric else cell_text(cases[i].values[key]) for i in members]
        text = ", ".join(f"{k} = {cell_text(v)}" for k, v in zip(others, label, strict=True))
        ax.plot(
            x,
            y[members],
            "o-" if lines else "o",
            label=text if lines and others else None,
            color=None if lines else "tab:blue",
            markersize=4,
        )
    missing = [
        f"{n} {what}"
        for n, what in (
            (int(failed.sum()), "failed"),
            (int((np.isnan(y) & ~failed).sum()), "without a value"),
        )
        if n
    ]
    ax.set_xlabel(key)
    ax.set_ylabel(metric.name)
    ax.set_title(
        f"{study.name}: {metric.name}"
        + (f"\n(not shown: {', '.join(missing)})" if missing else ""),
        fontsize=10,
    )
    ax.grid(alpha=0.3)
    if lines and others:
        ax.legend(fontsize=7)
    write_file(path, fig.savefig, "--out")


def plot_sweep(study: Study, out: Path) -> list[Path]:
    """Draw each metric against each varied key, and a heat map for a two-key grid.

    Args:
        study: the study.
        out: the sweep's output directory (its table is read; the PNGs go there).

    Returns:
        The PNG files written.
    """
    out = Path(out)
    cases, failed, values = _metric_values(study, out / TABLE)
    written = []
    for metric in study.metrics:
        y = values[metric.name]
        for key in study.parameters:
            path = out / _plot_name(metric, key)
            _against(study, cases, failed, metric, y, key, path)
            written.append(path)
        if _has_heatmap(study):
            path = out / _plot_name(metric)
            _heatmap(study, cases, failed, metric, y, path)
            written.append(path)
    return written


def _plot_name(metric: Metric, key: str | None = None) -> str:
    """The PNG of a metric against a key, or its heatmap (``key`` None)."""
    return (
        f"{metric.name}_heatmap.png"
        if key is None
        else f"{metric.name}_vs_{key.replace('.', '-')}.png"
    )


def _has_heatmap(study: Study) -> bool:
    return study.design == "grid" and len(study.parameters) == 2


def plot_names(study: Study) -> list[str]:
    """The files :func:`plot_sweep` writes for ``study``."""
    keys = [*study.parameters, *([None] if _has_heatmap(study) else [])]
    return [_plot_name(metric, key) for metric in study.metrics for key in keys]
