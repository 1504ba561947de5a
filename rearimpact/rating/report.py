"""The rating as text: the console table with seats side by side, and ``rating.md``."""

from __future__ import annotations


def _value(value: float | None, unit: str) -> str:
    if value is None:
        return "no contact"
    return f"{value:.3g} {unit}".rstrip()


def _limits(c: dict) -> str:
    parts = []
    if c["higher_limit"] is not None:
        parts.append(f"{c['higher_limit']:g}-{c['lower_limit']:g}")
    if c["capping_limit"] is not None:
        group = f" with {c['capping_group']}" if c["capping_group"] else ""
        parts.append(f"cap {c['capping_limit']:g}{group}")
    return "; ".join(parts)


def _geometry_cell(geometry: dict) -> str:
    """The geometry points with the measured backset and effective height [mm]."""
    measured = geometry["measured_mm"]
    return (
        f"{geometry['points']:.2f} (backset {measured['backset']:.0f}"
        f", height {measured['effective_height']:.0f} mm)"
    )


def table_lines(rating: dict, short: bool = False) -> list[str]:
    """Return the table: one row per criterion and pulse, one column per seat.

    With ``short``, the capping-only rows are left out unless a seat reaches the limit.
    """
    seats = rating["seats"]
    rows = [("criterion", "limits", *[s["seat"] for s in seats])]
    for k, c in enumerate(seats[0]["criteria"]):
        if (
            short
            and c["points"] is None
            and rating["kind"] == "points"
            and not any(s["criteria"][k]["reaches_capping"] for s in seats)
        ):
            continue
        cells = []
        for seat in seats:
            own = seat["criteria"][k]
            text = _value(own["value"], own["unit"])
            if own["points"] is not None:
                text += f" ({own['points']:.2f})"
            if own["caps_pulse"]:
                text += " CAP"
            elif own["reaches_capping"]:
                text += " (reached; its group not)"
            if own["flag"]:
                text += " FLAG"
            cells.append(text)
        rows.append((f"{c['pulse']}: {c['name']}", _limits(c), *cells))
    if rating["kind"] == "points":
        for key, label in (("dynamic", "dynamic points"),):
            rows.append((label, "", *[f"{s[key]:.2f}" for s in seats]))
        rows.append(
            (
                "geometry points",
                "",
                *[_geometry_cell(s["geometry"]) for s in seats],
            )
        )
        rows.append(("total", "", *[f"{s['total']:.2f} / {s['max']:g}" for s in seats]))
        rows.append(("capped by", "", *[", ".join(s["capped_by"]) or "-" for s in seats]))
    else:
        for key in ("seat_design", "neck_force", "dynamic_rating", "geometry_rating", "rating"):
            rows.append((key.replace("_", " "), "", *[str(s[key]) for s in seats]))
    widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]))]
    return [f"{rating['protocol']}: {rating['title']}"] + [
        "  ".join(cell.ljust(w) for cell, w in zip(row, widths, strict=True)).rstrip()
        for row in rows
    ]


def markdown(rating: dict) -> str:
    """Return ``rating.md``: the table, then each criterion's filter, window and source."""
    lines = [
        f"# {rating['title']} ({rating['protocol']})",
        "",
        f"Protocol document: {rating['document']}. Limits and rules: {rating['source']}"
        + ("" if rating["checked"] else " (not checked against the protocol document)")
        + ".",
        "",
        "```",
        *table_lines(rating),
        "```",
        "",
        "Values in the criterion's unit; points in brackets; CAP: the value reaches its "
        "capping limit and caps the pulse (a group member: with every other member). "
        "FLAG: the value may not be the true extreme (listed below the table).",
        "",
        "| pulse | criterion | filter | window | frame | source | checked |",
        "|---|---|---|---|---|---|---|",
    ]
    for c in rating["seats"][0]["criteria"]:
        lines.append(
            f"| {c['pulse']} | {c['name']} | {c['filter']} | {c['window']} | "
            f"{c['frame'] or '-'} | {c['source']} | {'yes' if c['checked'] else 'no'} |"
        )
    lines.append("")
    flags = [
        f"- FLAG {seat['seat']}, {c['pulse']}: {c['name']}: {c['flag']}"
        for seat in rating["seats"]
        for c in seat["criteria"]
        if c["flag"]
    ]
    lines.extend([*flags, ""] if flags else [])
    for seat in rating["seats"]:
        lines.append(
            f"- {seat['seat']}: "
            + ", ".join(f"{p}: {path}" for p, path in seat["scenarios"].items())
        )
    return "\n".join(lines) + "\n"
