"""Neck loads of the paper runs beside published volunteer, dummy and test ranges.

The model's values are the injury criteria of each run
(:func:`rearimpact.analysis.injury.injury_criteria`): the upper and lower neck section
loads Fx, Fz, My, filtered CFC 600, extremes within the whiplash window W, in SAE J211
axes on the distal part (``Fx > 0`` head pushed forward, ``Fz > 0`` tension, ``My > 0``
flexion, so extension moments are negative), and Nkm. The published values
(:data:`PUBLISHED`) are quoted from ``seat-neck-data.md`` (the project's reference
collection, copied into ``docs/``), each with its section, row, source and
confidence mark (H read in the primary text, M credible secondary, U unconfirmed); they
are ranges and limits for other loadings (dummy certification, sled tests at 16-24 km/h,
volunteers' isometric strength), so they place the model's loads, they do not validate them.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

SECTIONS = ("upper_neck", "lower_neck")
COMPONENTS = (("fx", "N"), ("fz", "N"), ("my", "N·m"))
REFERENCE = "seat-neck-data.md"


@dataclass(frozen=True)
class PublishedRange:
    """One published value: what it bounds, the value, and where it is quoted from.

    Attributes:
        quantity: the load it bounds.
        value: the published value or range, with its unit.
        context: the population, dummy or test it belongs to.
        citation: section and row of :data:`REFERENCE`, source tag and confidence mark.
    """

    quantity: str
    value: str
    context: str
    citation: str


PUBLISHED = (
    PublishedRange(
        "upper neck Fx",
        "30 → 190 N (medium pulse), 30 → 210 N (high)",
        "Euro NCAP 2026 sliding scale, higher → lower performance limit",
        "§5 'Euro NCAP 2026 sliding scales' [R6], M",
    ),
    PublishedRange(
        "upper neck Fz",
        "360 → 750 N (medium), 470 → 770 N (high)",
        "Euro NCAP 2026 sliding scale, higher → lower performance limit",
        "§5 'Euro NCAP 2026 sliding scales' [R6], M",
    ),
    PublishedRange(
        "upper neck Fx, Fz, My",
        "Fx 290 / −360 N, Fz 900 N, My 30 N·m (medium); Nkm 0.78, Fz 1024 N (high)",
        "Euro NCAP capping limits",
        "§5 'Capping limits' [R6], M",
    ),
    PublishedRange(
        "upper neck Fx, My",
        "BASt: Fx 360 N, My 30 N·m; Japan: Fx 640 N, My 34 N·m",
        "UN GTR 7 proposals",
        "§5 'GTR7 proposals' [R33], H",
    ),
    PublishedRange(
        "upper neck Fx, Fz",
        "Fx 137 N, Fz 678 N",
        "IIHS 16 km/h test example (2005 Impreza)",
        "§5 'IIHS 16 km/h example' [R17], H",
    ),
    PublishedRange(
        "Nkm",
        "1 at flexion 88.1 N·m, extension 47.5 N·m, shear ±845 N",
        "Nkm intercepts (Euro NCAP CP 005 §3.2.7)",
        "§3 'Nkm intercepts' [R6], M",
    ),
    PublishedRange(
        "neck My (extension)",
        "57 N·m",
        "UN R94 Hybrid III 50th neck extension limit",
        "§3 'Extension limit 57 N·m' [R6], M",
    ),
    PublishedRange(
        "neck M_OC (extension)",
        "−53 to −80 N·m at 81–106° rotation",
        "Hybrid III 50th neck extension certification corridor (49 CFR 572.33)",
        "§3 'HIII-50 extension' [R20], H",
    ),
    PublishedRange(
        "neck My",
        "extension 51 ± 11 N·m, flexion 30 ± 6 N·m",
        "volunteer isometric maxima (9 men)",
        "§3 'Volunteer isometric maxima (9 M)' [R21], H",
    ),
    PublishedRange(
        "neck My, Fz (Nij)",
        "extension 135, flexion 310 N·m; tension 6806, compression 6160 N",
        "Nij intercepts, Hybrid III 50th (FMVSS 208)",
        "§3 'Nij intercepts HIII-50' [R6], M",
    ),
)
"""The published ranges the summary quotes, from :data:`REFERENCE` (nothing added)."""
SOURCES = {
    "R6": "vsk1729/crashmetrics, docs/guides/whiplash.md and src/crashmetrics (citing the "
    "Euro NCAP/ANCAP Rear Impact Protocol v1.2 and CP 005 v1.4.1; not checked against "
    "the PDFs)",
    "R17": "IIHS rating of the 2005 Subaru Impreza WRX 4-door sedan (iihs.org)",
    "R20": "49 CFR 572.33 (Hybrid III 50th neck certification)",
    "R21": "Prediction of three-dimensional maximum isometric neck strength (ABME 2014; "
    "litmetric.com/detail/24893597)",
    "R33": "UN GTR 7 head-restraint meeting documents (globalautoregs.com/documents/10411)",
}
"""The sources the :data:`PUBLISHED` rows cite, as :data:`REFERENCE` lists them."""


def criterion_names() -> list[str]:
    """Return the injury-criteria names the table shows, in column order."""
    return [
        f"{section} {comp} {end}"
        for section in SECTIONS
        for comp, _ in COMPONENTS
        for end in ("min", "max")
    ] + ["Nkm"]


def _header() -> list[str]:
    cells = [
        f"{section.replace('_', ' ')} {comp.capitalize()} [{unit}] min / max"
        for section in SECTIONS
        for comp, unit in COMPONENTS
    ]
    return ["| run | " + " | ".join(cells) + " | Nkm |", "|---|" + "---:|" * (len(cells) + 1)]


def neck_load_lines(criteria: Mapping[str, Mapping[str, float]]) -> list[str]:
    """Return the summary.md section: the model's neck loads per run, then :data:`PUBLISHED`.

    Args:
        criteria: each run's injury criteria by name, by run name.
    """

    def cell(values: Mapping[str, float], name: str) -> str:
        return f"{values[name]:.4g}" if name in values else "n/a"

    lines = [
        "Model: CFC 600, extremes within the whiplash window W (rearimpact.analysis.injury), "
        "SAE J211 axes on the distal part: Fx > 0 head pushed forward, Fz > 0 tension, "
        "My > 0 flexion (extension negative).",
        "",
        *_header(),
    ]
    names = criterion_names()
    for run, values in criteria.items():
        pairs = [
            f"{cell(values, lo)} / {cell(values, hi)}"
            for lo, hi in zip(names[:-1:2], names[1:-1:2], strict=True)
        ]
        lines.append(f"| {run} | " + " | ".join(pairs) + f" | {cell(values, 'Nkm')} |")
    lines += [
        "",
        f"Published ranges, quoted from `{REFERENCE}` (section, row, source, confidence: "
        "H primary text, M credible secondary); other loadings than these runs' (dummy "
        "certification, 16-24 km/h sled tests, volunteers' strength), so they place the "
        "model's loads rather than validate them. The reference gives no lower-neck load in "
        "newtons or N·m (only percentages of a reference value in 40 km/h sled tests, §1):",
        "",
        "| quantity | published | context | cited from |",
        "|---|---|---|---|",
    ]
    lines += [
        f"| {r.quantity} | {r.value} | {r.context} | {REFERENCE} {r.citation} |" for r in PUBLISHED
    ]
    lines += ["", "Sources: " + "; ".join(f"[{tag}] {text}" for tag, text in SOURCES.items()) + "."]
    return lines
