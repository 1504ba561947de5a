"""Pictures of the time histories that decide a rating, with the protocol's limits drawn.

One PNG per pulse, every seat's curves in it: NIC(t), T1 x-acceleration, upper-neck +Fx
(or |Fx|, as the protocol scores it) and Fz (each as the protocol filters it; a panel only
where the protocol has the criterion), and the head-restraint contact force with each
seat's contact shaded. Drawn
limits (:func:`limit_lines`): a points protocol's higher (dashed) and lower (dotted)
performance limits and capping limit (solid red; the rearward-shear capping limit below
zero on the Fx panel); a rating protocol's seat-design limits (solid red) and neck-force
class bounds (dashed). A contact-time limit is a vertical red line on the contact panel; a
thin vertical line in each seat's colour marks the end of its window T-HRC(end).
"""

from __future__ import annotations

from pathlib import Path

from rearimpact.rating.protocol import Protocol

PANELS = (
    ("nic", "NIC [m²/s²]"),
    ("t1_x_acceleration", "T1 x-acceleration [g]"),
    ("upper_neck_fx_forward", "upper neck Fx [N]"),
    ("upper_neck_fx_magnitude", "upper neck |Fx| [N]"),
    ("upper_neck_fz_tension", "upper neck Fz [N]"),
    ("headrest_force", "head-restraint force [N]"),
)
MIRRORED = {"upper_neck_fx_forward": "upper_neck_fx_rearward"}
"""A panel's measure and the measure of its negative side, whose capping line is drawn below 0."""
COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:purple", "tab:brown")
Line = tuple[float, str, str, str]
"""A drawn limit: value, line style, colour, label."""


def limit_lines(protocol: Protocol, pulse: str) -> dict[str, list[Line]]:
    """Return the limits drawn on each panel (module docstring), by panel measure.

    The contact-time limits are under ``"headrest_force"``, as times [ms].
    """
    lines: dict[str, list[Line]] = {}
    criteria = protocol.criteria_of(pulse)
    by_name = {c.name: c for c in criteria}
    for c in criteria:
        panel = (
            "headrest_force"
            if c.measure == "t_hrc_start"
            else next((k for k, v in MIRRORED.items() if v == c.measure), c.measure)
        )
        sign = -1.0 if c.measure in MIRRORED.values() else 1.0
        for value, style, colour, kind in (
            (c.higher_limit, "--", "tab:green", "higher"),
            (c.lower_limit, ":", "tab:olive", "lower"),
            (c.capping_limit, "-", "tab:red", "capping"),
        ):
            if value is not None:
                lines.setdefault(panel, []).append(
                    (sign * value, style, colour, f"{c.name} {kind} limit {sign * value:g}")
                )
    rules = protocol.rules
    if rules is not None:
        for name, at_most in rules.seat_design:
            c = by_name[name]
            panel = "headrest_force" if c.measure == "t_hrc_start" else c.measure
            lines.setdefault(panel, []).append(
                (at_most, "-", "tab:red", f"seat design: {name} <= {at_most:g}")
            )
        for label, fx, fz in rules.neck_classes:
            for criterion, value in ((rules.shear, fx), (rules.tension, fz)):
                lines.setdefault(by_name[criterion].measure, []).append(
                    (value, "--", "tab:gray", f"{label} neck force <= {value:g}")
                )
    return lines


def plot_pulse(protocol: Protocol, pulse: str, runs: dict, path: Path) -> None:
    """Draw the pulse's panels for every seat's run (``{seat: PulseRun}``) into ``path``."""
    from matplotlib.figure import Figure

    panels = [(m, label) for m, label in PANELS if any(m in run.series for run in runs.values())]
    fig = Figure(figsize=(8.0, 2.2 * len(panels) + 0.6), dpi=110, layout="constrained")
    axes = fig.subplots(len(panels), 1, sharex=True, squeeze=False)[:, 0]
    titles = {c.measure: c for c in protocol.criteria_of(pulse)}
    limits = limit_lines(protocol, pulse)
    for ax, (measure, label) in zip(axes, panels, strict=True):
        for colour, (seat, run) in zip(COLOURS, runs.items(), strict=False):
            series = run.series.get(measure)
            if series is None:
                continue
            ax.plot(run.time * 1e3, series, color=colour, label=seat, linewidth=1.2)
            ax.axvline(run.hrc_window_end * 1e3, color=colour, linewidth=0.8, alpha=0.6)
            if run.contact is not None and measure == "headrest_force":
                ax.axvspan(run.contact[0] * 1e3, run.contact[1] * 1e3, color=colour, alpha=0.08)
        for value, style, colour, text in limits.get(measure, ()):
            draw = ax.axvline if measure == "headrest_force" else ax.axhline
            draw(value, linestyle=style, color=colour, linewidth=1.0, label=text)
        c = titles.get(measure)
        if c is not None:
            ax.set_title(
                f"{c.name} ({'CFC ' + str(c.cfc) if c.cfc else 'unfiltered'}, window {c.window})",
                fontsize=9,
            )
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper right")
    axes[-1].set_xlabel("time [ms]")
    fig.suptitle(f"{protocol.title}: {pulse} pulse")
    fig.savefig(path)
