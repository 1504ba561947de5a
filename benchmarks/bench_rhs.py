"""Cost of one right-hand-side evaluation for the 50th-percentile male occupant.

Prints µs per call of ``OccupantDynamics.evaluate`` with no force elements and with the
viano_22deg element set, of each element group's ``apply``, the first call (numba compile or
cache load) and the peak memory. Each figure is the best of several repeats, since other
load on the machine only ever adds time. The state is the scenario's initial posture
lowered by 2 cm and moved back by 1 cm, so that the seat pan, seatback and floor
contacts are loaded, with a seeded random velocity, during the pulse.

Run from the repository root: ``python benchmarks/bench_rhs.py``.
"""

import resource
import time
import timeit
import tracemalloc
from pathlib import Path

import numpy as np

import rearimpact
from rearimpact.engine.dynamics import OccupantDynamics
from rearimpact.forces.plane_contact import PlaneContactGroup

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "viano_22deg.toml"
URDF = ROOT / "urdf" / "occupant_50m.urdf"
CALLS = 2000
REPEATS = 15
T = 0.02  # [s], during the pulse


def best_us(func) -> float:
    """Return the best per-call time of ``func`` over the repeats [µs]."""
    return min(timeit.repeat(func, number=CALLS, repeat=REPEATS)) / CALLS * 1e6


def main() -> None:
    scenario = rearimpact.load_scenario(SCENARIO)
    sim = rearimpact.build(scenario, URDF)
    model = sim.occupant.model
    q = sim.q_initial.copy()
    q[[0, 2]] += (-0.01, -0.02)
    v = np.random.default_rng(0).standard_normal(model.nv)

    bare = OccupantDynamics(model, [], scenario.pulse)
    dyn = sim.dynamics(scenario.pulse)
    memory = dyn.initial_memory()

    start = time.perf_counter()
    dyn.evaluate(T, q, v, memory)
    first = (time.perf_counter() - start) * 1e3
    bare.evaluate(T, q, v, bare.initial_memory())

    dyn.evaluate(T, q, v, memory)
    loaded = sum(
        int(np.any(g.out[:, 2] > 0.0)) for g in dyn.groups if isinstance(g, PlaneContactGroup)
    )
    print(f"model {URDF.name}: nq = {model.nq}, nv = {model.nv}, {model.njoints - 1} joints")
    print(
        f"scenario {SCENARIO.name}: {len(dyn.elements)} elements in {len(dyn.groups)} "
        f"groups, {loaded} contact group(s) loaded in the test state"
    )
    print(f"first evaluate (compile or cache load): {first:9.1f} ms")
    bare_us = best_us(lambda: bare.evaluate(T, q, v, np.zeros(0)))
    print(f"RHS, no force elements:  {bare_us:9.2f} µs")
    print(f"RHS, viano_22deg:        {best_us(lambda: dyn.evaluate(T, q, v, memory)):9.2f} µs")
    print(f"  kinematics gather:     {best_us(lambda: dyn.kinematics(T, q, v)):9.2f} µs")
    kin = dyn.kinematics(T, q, v)
    state = dyn.initial_state()
    wrench, tau = np.zeros((model.njoints, 6)), np.zeros(model.nv)
    rates = np.zeros(dyn.n_states + dyn.n_power)
    for group, at, power_at, _, state_at in dyn._plan:

        def call(g=group, m=memory[at], s=state[state_at], p=rates[power_at], r=rates[state_at]):
            g.apply(kin, m, s, wrench, tau, p, r)

        names = "+".join(e.name for e in group.elements)
        print(f"  {names + ':':23s}{best_us(call):9.2f} µs")

    tracemalloc.start()
    for _ in range(CALLS):
        dyn.evaluate(T, q, v, memory)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"peak traced Python memory over {CALLS} RHS: {peak / 1024:9.1f} KiB")
    print(f"peak resident set size of the process:   {rss:9.1f} MiB")


if __name__ == "__main__":
    main()
