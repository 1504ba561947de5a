"""Write docs/plausibility.md: the model's whiplash figures beside published ones.

Runs the Euro NCAP low, medium and high pulses and dv_9.6, each as shipped but on a
rigid seatback (any ``[seat.recliner]`` removed) and on a yielding one (the scenario's
own ``[seat.recliner]``, or else that of ``scenarios/euroncap_medium_yielding.toml``, at
a step of at most its 0.2 ms), and tabulates the head resultant
acceleration peak, HIC15, T1 x-acceleration, NIC, Nkm and the upper-neck Fx and Fz. The
published figures beside them, with their sources, are those of
``/work/shared/reference/seat-neck-data.md`` §5 and §2. A model figure is marked when it is
beyond the published range it is compared with. Rerun after a change to the model:

    PYTHONPATH=$PWD python docs/plausibility.py [--workers N]
"""

from __future__ import annotations

import argparse
import subprocess
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import rearimpact
from rearimpact.analysis.injury import injury_criteria
from rearimpact.config.scenario import read_scenario_data, scenario_from_data

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"
PULSES = ("euroncap_low", "euroncap_medium", "euroncap_high", "dv_9.6")
YIELDING = SCENARIOS / "euroncap_medium_yielding.toml"
COLUMNS = ("head [g]", "HIC15", "T1 [g]", "NIC [m²/s²]", "Nkm", "Fx+ [N]", "Fx− [N]", "Fz+ [N]")


@dataclass(frozen=True)
class Reference:
    """A published figure or range a model figure is compared with.

    Attributes:
        text: how it reads in the table, with its source key.
        high: the largest value it allows or spans (``None``: none given).
    """

    text: str
    high: float | None = None


REFERENCES: dict[str, dict[str, Reference]] = {
    "euroncap_low": {
        "NIC [m²/s²]": Reference("volunteers at a milder 6.8 km/h: 3.9–7.4 [R34]"),
    },
    "euroncap_medium": {
        "T1 [g]": Reference(
            "9.9 (IIHS 16 km/h example [R17]); capping 15.55 with late contact [R6]", 15.55
        ),
        "NIC [m²/s²]": Reference("Euro NCAP 11 → 24, capping 27 [R6]", 27.0),
        "Fx+ [N]": Reference(
            "137 (IIHS example [R17]); Euro NCAP 30 → 190, capping 290 [R6]", 290.0
        ),
        "Fx− [N]": Reference("capping −360 [R6]", 360.0),
        "Fz+ [N]": Reference(
            "678 (IIHS example [R17]); Euro NCAP 360 → 750, capping 900 [R6]", 900.0
        ),
        "HIC15": Reference("FMVSS 202a dynamic limit 500 at 17.3 km/h [R14]", 500.0),
    },
    "euroncap_high": {
        "T1 [g]": Reference("capping 17.80 with late contact [R6]", 17.80),
        "NIC [m²/s²]": Reference("Euro NCAP 13 → 23, capping 25.5 [R6]", 25.5),
        "Nkm": Reference("capping 0.78 [R6]", 0.78),
        "Fx+ [N]": Reference("Euro NCAP 30 → 210, capping 364 [R6]", 364.0),
        "Fx− [N]": Reference("capping −360 [R6]", 360.0),
        "Fz+ [N]": Reference("Euro NCAP 470 → 770, capping 1024 [R6]", 1024.0),
    },
    "dv_9.6": {},
}
"""Published figures per pulse and column; the same for the rigid and the yielding seat."""

SOURCES = """\
- [R6] Euro NCAP / ANCAP Rear Impact protocol v1.2 and CP 005 v1.4.1 as read by the
  open `crashmetrics` package (repository vsk1729/crashmetrics; confidence M in
  seat-neck-data.md): the sliding scales (higher → lower performance limit) and the
  capping limits.
- [R11] Occupant responses in conventional and ABTS seats in high-speed rear sled tests
  (40.2 km/h, 15 g double peak, Hybrid III; tandf.figshare.com 5176939).
- [R14] 49 CFR 571.202a S4.3 / S5.3 (FMVSS 202a dynamic option: ΔV 17.3 km/h, HIC15 ≤ 500).
- [R17] IIHS rating of the 2005 Subaru Impreza, 16 km/h sled test with BioRID: T1 9.9 g,
  head contact at 101 ms, upper-neck Fx 137 N, Fz 678 N.
- [R34] Front. Bioeng. Biotechnol. 2021: 8 female volunteers at 2.1 g, 6.8 km/h; NIC 3.9 /
  5.0 / 7.4 m²/s².
"""


def scenario(pulse: str, yielding: bool):
    """The shipped scenario of ``pulse`` on a rigid or on a yielding seatback."""
    path = SCENARIOS / f"{pulse}.toml"
    data = read_scenario_data(path)
    seat = data.setdefault("seat", {})
    if not yielding:
        seat.pop("recliner", None)
        data["name"] = f"{pulse}_rigid"
        return scenario_from_data(data, path)
    reference = read_scenario_data(YIELDING)
    seat.setdefault("recliner", reference["seat"]["recliner"])
    step = data.get("integrator", {}).get("step", 4e-4)
    data.setdefault("integrator", {})["step"] = min(step, reference["integrator"]["step"])
    data["name"] = f"{pulse}_yielding"
    return scenario_from_data(data, path)


def figures(case: tuple[str, bool]) -> dict[str, float]:
    """Run one case; return its figures by column."""
    result = rearimpact.simulate(scenario(*case))
    c = injury_criteria(result).as_dict()
    return {
        "head [g]": float(np.max(result.channel("head_accel_g"))),
        "HIC15": c["HIC15"],
        "T1 [g]": c["T1 x-acceleration"],
        "NIC [m²/s²]": c["NIC"],
        "Nkm": c["Nkm"],
        "Fx+ [N]": c["upper_neck fx max"],
        "Fx− [N]": c["upper_neck fx min"],
        "Fz+ [N]": c["upper_neck fz max"],
    }


def _cell(value: float, reference: Reference | None) -> str:
    text = f"{value:.3g}" if abs(value) < 1000 else f"{value:.0f}"
    beyond = reference is not None and reference.high is not None and (abs(value) > reference.high)
    return f"**{text}**" if beyond else text


def _revision() -> str:
    try:
        return subprocess.run(
            ["git", "-C", str(ROOT), "describe", "--always", "--dirty"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def page(results: dict[tuple[str, bool], dict[str, float]]) -> str:
    """The Markdown page of the results."""
    lines = [
        "# Plausibility: the model's whiplash figures beside published ones",
        "",
        f"Written by `docs/plausibility.py` (rearimpact {rearimpact.__version__}, git "
        f"{_revision()}); rerun it after a change to the model. The pulses are the shipped "
        "scenarios on a rigid seatback (any recliner removed) and on a yielding one (the "
        "scenario's recliner, or that of `scenarios/euroncap_medium_yielding.toml`). "
        "Upper-neck loads in SAE J211 axes "
        "(Fx+ / Fx− the largest positive and negative shear, Fz+ tension), CFC 600; T1 and "
        "NIC CFC 60; head resultant unfiltered. A figure in **bold** is beyond the "
        "published limit "
        "or range in the row below it. The occupant is the model's 50th-percentile male: "
        "the Euro NCAP pulses run the typical modern seat with the human neck "
        '(`joints = "human"`), dv_9.6 the paper seat with the calibrated Hybrid III '
        "law; NIC here is in the vehicle frame (the rating's is in the sensor frames, "
        "docs/rating.md). The published figures are BioRID "
        "sled tests, volunteers and regulatory limits, so agreement is only expected "
        "in order of magnitude (see the reading below).",
        "",
        "| pulse | seat | " + " | ".join(COLUMNS) + " |",
        "|---|---|" + "---:|" * len(COLUMNS),
    ]
    for pulse in PULSES:
        refs = REFERENCES[pulse]
        for yielding in (False, True):
            row = results[(pulse, yielding)]
            cells = [_cell(row[c], refs.get(c)) for c in COLUMNS]
            lines.append(
                f"| {pulse} | {'yielding' if yielding else 'rigid'} | " + " | ".join(cells) + " |"
            )
        if refs:
            lines.append(
                f"| {pulse} | published | "
                + " | ".join(refs[c].text if c in refs else "–" for c in COLUMNS)
                + " |"
            )
    lines += [
        "",
        "Sources (from `/work/shared/reference/seat-neck-data.md`):",
        "",
        SOURCES,
        READING,
    ]
    return "\n".join(lines)


READING = """\
## Reading

What the table says, and why the figures far outside the published ones are so. The
reading was written for the model of 2026-12-24 (contacts that conserve, the head restraint
as foam on a frame, joint laws from the URDF zero with muscle tone holding the upper body,
the human neck on the Euro NCAP seats); check it against the table after a rerun.

- **Head acceleration and HIC15** are moderate at the Euro NCAP pulses (20–30 g, HIC15
  below 61) with the head restraint of 50 mm foam on a frame sized by the FMVSS 202a
  headform test; with the old seat-foam law (unlimited hardening) the rigid medium pulse
  gave 61 g. dv_9.6 still gives 71 g and HIC15 404 on the rigid seat: the head closes
  Huang's calibrated 165 mm backset at about 5 m/s and reaches the frame.
- **T1 on the rigid seat** (19.5–20.3 g at the medium and high pulses) is about twice the
  9.9 g of a production seat in the IIHS 16 km/h test [R17] and beyond the Euro NCAP
  capping values (which cap only with a late head contact, not met here): the seatback is
  rigid and the torso's contact is Huang's seat foam, so the thorax is stopped within a
  few centimetres. On the yielding recliner T1 is 10.7–12.8 g, within 30 % of the IIHS
  figure.
- **NIC** (vehicle frame) lies within the Euro NCAP sliding scales: on the rigid seat
  (10–13) the head, 60 mm from its restraint, is caught early; on the yielding seat
  (19–23) the seatback turns the restraint away first and the head meets it later. The
  low pulse has no Euro NCAP scale any more; the volunteers' 3.9–7.4 [R34] are at a much
  milder 6.8 km/h, a lower bound only.
- **Upper-neck loads** lie inside the Euro NCAP scales and below the capping values with
  the human neck (Fx− −79 … −210 N against −360 N; Nkm 0.15–0.25 against 0.78; Fz 290–690
  N); with the Hybrid III law on the same pulses Fx− reached −535 … −628 N and Nkm
  0.98–1.14, beyond capping: the dummy-corridor neck is far stiffer than a human's.
- **dv_9.6** (34.6 km/h, a 15.4 g half-sine) is far more severe than any Euro NCAP pulse
  (24 km/h at most). No reference figure is for such a pulse. The nearest is the
  40.2 km/h sled series of [R11], lower-neck extension at 32.5 % of the IARV in seats of
  model year 2000 and later, which the model does not compute. Its T1 (53 g rigid,
  19 g yielding), NIC and neck loads show the trend with severity and seat yielding,
  not values to judge against the Euro NCAP limits.
"""


def main(argv: list[str] | None = None) -> None:
    """Run the cases and write the page."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=2, help="parallel runs (default 2)")
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "plausibility.md")
    args = parser.parse_args(argv)
    cases = [(pulse, yielding) for pulse in PULSES for yielding in (False, True)]
    with ProcessPoolExecutor(args.workers) as pool:
        results = dict(zip(cases, pool.map(figures, cases), strict=True))
    args.out.write_text(page(results), encoding="utf-8")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
