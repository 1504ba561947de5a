"""``rearimpact plot``: the standard channels of a saved result, one figure.

Six panels against time [ms], unfiltered as recorded: the sagittal rotations (chest, neck,
head relative to chest), the head and chest accelerations, the force of every contact and
belt the run had, the upper-neck section forces and moment (SAE J211 axes), and the
energy balance (without the potential energy, whose zero is arbitrary). A channel the
result lacks is left out of its panel (a run without a headrest has no headrest force); a
panel with none says so.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rearimpact.outputs import write_file
from rearimpact.results.result import Result

PANELS = (
    (
        "Sagittal rotation",
        "deg",
        ("chest_rotation_deg", "neck_rotation_deg", "head_chest_rotation_deg"),
    ),
    ("Acceleration", "g", ("head_accel_g", "chest_accel_g")),
    ("Contact and belt force", "N", None),
    ("Upper neck force (SAE J211)", "N", ("upper_neck_fx_N", "upper_neck_fz_N")),
    ("Upper neck moment (SAE J211)", "N·m", ("upper_neck_my_Nm",)),
    ("Energy balance", "J", ("kinetic", "elastic", "dissipated", "pulse_work", "residual")),
)
"""Each panel: title, unit, and its channels (``None``: each element's ``<name>_force_N``;
the last panel's are terms of ``result.energy``)."""
PLOT_FILE = "channels.png"
"""The figure's default name, in the result directory."""


def panel_curves(result: Result, index: int) -> dict[str, np.ndarray]:
    """Return the curves of panel ``index`` of :data:`PANELS` that ``result`` holds."""
    names = PANELS[index][2]
    if index == len(PANELS) - 1:
        return {term: result.energy[term] for term in names if term in result.energy}
    if names is None:
        names = tuple(f"{element}_force_N" for element in result.metadata.get("elements", ()))
    return {name: result.channels[name] for name in names if name in result.channels}


def plot_result(result: Result, path: str | Path) -> Path:
    """Draw :data:`PANELS` of ``result`` into the PNG ``path`` (written whole); return it.

    Raises:
        OutputError: ``path`` cannot be written (:func:`rearimpact.outputs.write_file`).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    time_ms = np.asarray(result.time) * 1e3
    figure, axes = plt.subplots(3, 2, figsize=(12, 10), sharex=True, layout="constrained")
    for index, ax in enumerate(axes.flat):
        title, unit, _ = PANELS[index]
        curves = panel_curves(result, index)
        for name, values in curves.items():
            ax.plot(time_ms, values, label=name, linewidth=1.2)
        if curves:
            ax.legend(fontsize=7, loc="best")
        else:
            ax.text(0.5, 0.5, "no such channel in this result", ha="center", transform=ax.transAxes)
        ax.set_title(title, fontsize=10)
        ax.set_ylabel(f"[{unit}]")
        ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("time [ms]")
    name = result.metadata.get("name", "result")
    figure.suptitle(f"{name}: {result.metadata.get('pulse', '')}", fontsize=11)
    try:
        return write_file(
            path, lambda staged: figure.savefig(staged, dpi=110, format="png"), "--out"
        )
    finally:
        plt.close(figure)
