"""Draw docs/seatback_yield.png from the results of scenarios/studies/seatback_yield.toml.

    rearimpact sweep scenarios/studies/seatback_yield.toml --out out/seatback_yield
    python docs/plot_seatback_yield.py out/seatback_yield/results.csv docs/seatback_yield.png

The case that never yields (yield moment 1e8 N·m) is the rigid seat's stand-in, drawn as a
dashed line.
"""

import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

PANELS = (
    ("NIC", "NIC [m²/s²]"),
    ("head_chest_rotation_peak_deg", "peak head-chest rotation [deg]\n(- flexion)"),
    ("seatback_rotation_peak_deg", "peak seatback rotation [deg]"),
)
RIGID = 1e7  # [N·m]: yield moments above this stand for the rigid seat


def main(source: str, target: str) -> None:
    """Read the sweep's results.csv at ``source``; write the three panels to ``target``."""
    rows = [r for r in csv.DictReader(open(source, encoding="utf-8")) if r["status"] == "ok"]
    key = "seat.recliner.yield_moment"
    rows.sort(key=lambda r: float(r[key]))
    yielding = [r for r in rows if float(r[key]) < RIGID]
    rigid = [r for r in rows if float(r[key]) >= RIGID]
    fig, axes = plt.subplots(1, len(PANELS), figsize=(12, 3.6), constrained_layout=True)
    for ax, (metric, label) in zip(axes, PANELS, strict=True):
        ax.plot(
            [float(r[key]) for r in yielding],
            [float(r[metric]) for r in yielding],
            "o-",
            label="yielding recliner",
        )
        for r in rigid:
            ax.axhline(float(r[metric]), ls="--", color="k", label="rigid seat")
        ax.set_xscale("log")
        ax.set_xticks([float(r[key]) for r in yielding], [f"{float(r[key]):g}" for r in yielding])
        ax.minorticks_off()
        ax.set_xlabel("recliner yield moment [N·m]")
        ax.set_ylabel(label)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend()
    fig.suptitle("Euro NCAP medium pulse (16 km/h): rigid seat vs yielding recliners")
    fig.savefig(target, dpi=110)


if __name__ == "__main__":
    main(*sys.argv[1:3])
