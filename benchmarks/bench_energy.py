"""How closely every shipped scenario's energy account closes at its shipped step.

For each ``scenarios/*.toml``: the largest of the residual, the booking elements' energy
defects and the falls of every element's dissipated energy (total and per booked term),
as a fraction of the largest pulse work, and which it is; compare with
``rearimpact.engine.simulation.ENERGY_TOLERANCE``. Results are in docs/energy.md.

Run: ``PYTHONPATH=$PWD python benchmarks/bench_energy.py [workers]``.
"""

from __future__ import annotations

import re
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from rearimpact.config.scenario import load_scenario
from rearimpact.engine.simulation import (
    ENERGY_TOLERANCE,
    _event,
    _settle,
    build,
    energy_measure,
)

ROOT = Path(__file__).resolve().parents[1]


def worst(path: Path) -> str:
    """One line: the scenario, its pulse work and its worst energy-account figure."""
    scenario = load_scenario(path)
    sim = build(scenario)
    result = _event(sim, scenario.integrator, _settle(sim))
    scale = max(float(np.max(np.abs(result.energy["pulse_work"]))), 1.0)
    measured = {"residual": energy_measure(result, "")}
    for channel in result.channels:
        if re.fullmatch(r".+_(energy_defect|dissipated(_[a-z]+)?)_J", channel):
            measured[channel] = energy_measure(result, channel)
    key = max(measured, key=measured.get)
    return (
        f"{path.stem:26s} pulse work {scale:7.1f} J  worst {measured[key] / scale:.2e} "
        f"({key}, {measured[key]:.3g} J)"
    )


def main() -> None:
    workers = int(sys.argv[1]) if len(sys.argv) > 1 else 2
    print(f"allowed: {ENERGY_TOLERANCE:g} of the pulse work")
    with ProcessPoolExecutor(workers) as pool:
        for line in pool.map(worst, sorted((ROOT / "scenarios").glob("*.toml"))):
            print(line, flush=True)


if __name__ == "__main__":
    main()
