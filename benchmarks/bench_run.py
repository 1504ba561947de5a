"""Wall time of one shipped run, phase by phase, and the convergence of what it reports.

For scenarios/viano_22deg.toml as shipped (settling, 300 ms event, every channel recorded
at 10 kHz) prints the best of several in-process runs (numba warm) of each phase: build,
settle (computed, then reused from memory: :mod:`rearimpact.engine.settled_states`; the disk
cache is off here), integrate, record (with the energy check), record with
``kinematics_only``, criteria and write; then ``rearimpact.simulate``
as a whole, with settling computed and reused.
Last it runs the scenario at a quarter of its step and prints the worst deviation of every
figure the run summary prints (:mod:`rearimpact.report.convergence`).

Run from the repository root: ``python benchmarks/bench_run.py [SCENARIO]``.
"""

import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import rearimpact
from rearimpact.analysis.injury import injury_criteria
from rearimpact.engine import settled_states
from rearimpact.engine.recording import record
from rearimpact.engine.simulation import _settle, check_energy
from rearimpact.report.convergence import compare, refined, reported_figures, worst

ROOT = Path(__file__).resolve().parent.parent
REPEATS = 5


def phases(scenario) -> dict[str, float]:
    """Return the wall time [s] of each phase of one run, settling computed and reused."""
    times = {}
    t = time.perf_counter()
    sim = rearimpact.build(scenario)
    times["build"] = time.perf_counter() - t
    settled_states._memory.clear()
    t = time.perf_counter()
    _settle(sim)
    times["settle"] = time.perf_counter() - t
    t = time.perf_counter()
    q0, v0, memory, state = _settle(sim)
    times["settle reused"] = time.perf_counter() - t
    t = time.perf_counter()
    dyn = sim.dynamics(scenario.pulse)
    n = int(round(scenario.duration / scenario.output_interval))
    traj = rearimpact.engine.integrators.integrate(
        dyn, scenario.integrator, q0, v0, np.linspace(0.0, scenario.duration, n + 1), memory, state
    )
    times["integrate"] = time.perf_counter() - t
    t = time.perf_counter()
    metadata = {"elements": [e.name for e in sim.elements]}
    result = record(dyn, traj, sim.link_of_joint, metadata, scenario.seat)
    check_energy(result)
    times["record"] = time.perf_counter() - t
    t = time.perf_counter()
    kinematic = record(dyn, traj, sim.link_of_joint, metadata, scenario.seat, kinematics_only=True)
    check_energy(kinematic)
    times["record kinematics only"] = time.perf_counter() - t
    t = time.perf_counter()
    injury_criteria(result)
    times["criteria"] = time.perf_counter() - t
    with tempfile.TemporaryDirectory() as out:
        t = time.perf_counter()
        result.save(out)
        times["write"] = time.perf_counter() - t
    return times


def main() -> None:
    os.environ[settled_states.CACHE_ENV] = "off"  # reuse in memory only, measured apart
    path = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "scenarios/viano_22deg.toml"
    scenario = rearimpact.load_scenario(path)
    rearimpact.simulate(scenario)  # compile / load the numba cache
    runs = [phases(scenario) for _ in range(REPEATS)]
    print(
        f"{scenario.name}: {scenario.integrator.method} step {scenario.integrator.step:g} s, "
        f"{scenario.duration * 1e3:.0f} ms event, output every {scenario.output_interval:g} s; "
        f"best of {REPEATS} in-process runs"
    )
    for phase in runs[0]:
        print(f"  {phase:<23} {min(r[phase] for r in runs):7.3f} s")
    for phase in ("record", "record kinematics only"):
        share = [r[phase] / r["integrate"] for r in runs]
        print(f"  {phase} / integrate, run by run: median {np.median(share):.2f} (goal 0.15)")
    best = min(sum(r[p] for p in ("settle", "integrate", "record")) for r in runs)
    print(f"  settle + integrate + record: {best:.3f} s")
    for reuse in (False, True):
        walls = []
        for _ in range(REPEATS):
            if not reuse:
                settled_states._memory.clear()
            t = time.perf_counter()
            coarse = rearimpact.simulate(scenario)
            walls.append(time.perf_counter() - t)
        print(
            f"rearimpact.simulate(), settling {'reused' if reuse else 'computed'}: best "
            f"{min(walls):.3f} s, median {np.median(walls):.3f} s "
            f"({coarse.metadata['rhs_evaluations']} RHS in the event)"
        )
    fine_scenario = refined(scenario)
    fine = rearimpact.simulate(fine_scenario)
    deviations = compare(reported_figures(coarse), reported_figures(fine))
    failed = [d for d in deviations if not d.ok]
    w = worst(deviations)
    print(
        f"convergence against step {fine_scenario.integrator.step:g} s: "
        f"{len(deviations) - len(failed)} of {len(deviations)} figures within 1 % "
        f"(rotations 0.1°); worst {w.name}: {w.coarse:.4g} vs {w.fine:.4g} "
        f"({100 * w.ratio:.0f} % of its allowance)"
    )


if __name__ == "__main__":
    main()
