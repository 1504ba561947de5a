"""Are the figures ``rearimpact run`` prints converged? Shipped settings against a finer run.

For every scenario in scenarios/*.toml (or the files named on the command line) it runs
the shipped integrator settings and :func:`rearimpact.report.convergence.refined` (RK4 step / 4,
or dopri5 tolerances / 100), prints each figure of the run summary (coarse, fine,
difference, allowed, share of the allowance used, ok), one verdict line per scenario, the
wall times, and at the end the worst deviation of each scenario and overall. The rule
(:func:`rearimpact.report.convergence.compare`): rotations within 0.1 deg, every other figure
within 1 % of the magnitude of its quantity. Run:
``python benchmarks/bench_convergence.py [--failures-only] [scenarios/x.toml ...]``.
Exit status 1 if any figure fails.
"""

import argparse
import math
import sys
import time
from pathlib import Path

import rearimpact
from rearimpact.report.convergence import compare, format_table, refined, reported_figures, worst

ROOT = Path(__file__).resolve().parent.parent


def _settings(scenario) -> str:
    s = scenario.integrator
    if s.method == "rk4":
        return f"rk4 step {s.step:g} s"
    return f"dopri5 rtol {s.rtol:g} atol {s.atol:g}"


def _timed_run(scenario):
    start = time.perf_counter()
    result = rearimpact.simulate(scenario)
    return result, time.perf_counter() - start


def _describe(d) -> str:
    if d is None:
        return "no figures"
    if not (math.isfinite(d.coarse) and math.isfinite(d.fine)):
        return f"{d.name}: available in one run only (coarse {d.coarse:g}, fine {d.fine:g})"
    unit = " deg" if d.kind == "rotation" else ""
    return (
        f"{d.name}: {d.coarse:.5g} -> {d.fine:.5g}{unit} (diff {d.difference:+.3g}, "
        f"allowed {d.allowed:.3g}, {100 * d.ratio:.0f} % of the allowance)"
    )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "scenarios", nargs="*", type=Path, help="scenario files (default: scenarios/*.toml)"
    )
    parser.add_argument("--factor", type=float, default=4.0, help="RK4 step division")
    parser.add_argument(
        "--failures-only",
        action="store_true",
        help="list only the failing figures of each scenario",
    )
    args = parser.parse_args()
    paths = args.scenarios or sorted((ROOT / "scenarios").glob("*.toml"))
    summary = []
    start = time.perf_counter()
    for path in paths:
        scenario = rearimpact.load_scenario(path)
        fine_scenario = refined(scenario, args.factor)
        print(
            f"== {scenario.name}: {_settings(scenario)} against {_settings(fine_scenario)}",
            flush=True,
        )
        try:
            coarse, t_coarse = _timed_run(scenario)
            fine, t_fine = _timed_run(fine_scenario)
        except Exception as exc:  # report and go on: a diverged run, or an engine mid-edit
            print(f"{scenario.name}: run failed: {exc}")
            summary.append((scenario.name, None, None, f"run failed: {exc}"))
            continue
        deviations = compare(reported_figures(coarse), reported_figures(fine))
        for line in format_table(deviations, args.failures_only):
            print(line)
        failed = [d for d in deviations if not d.ok]
        w = worst(deviations)
        verdict = (
            "CONVERGED"
            if not failed
            else f"NOT CONVERGED ({len(failed)} of {len(deviations)} figures fail)"
        )
        print(f"{scenario.name}: {verdict}; worst {_describe(w)}")
        print(
            f"{scenario.name}: wall time {t_coarse:.1f} s shipped "
            f"({coarse.metadata['rhs_evaluations']} RHS), {t_fine:.1f} s refined "
            f"({fine.metadata['rhs_evaluations']} RHS)\n",
            flush=True,
        )
        summary.append((scenario.name, w, failed, verdict))
    print("== worst deviation per scenario")
    for name, w, _failed, verdict in summary:
        print(f"{name:<22} {verdict}; " + (_describe(w) if w is not None else ""))
    ran = [(name, w) for name, w, _, _ in summary if w is not None]
    if ran:
        name, w = max(ran, key=lambda item: item[1].ratio)
        print(f"worst overall: {name}: {_describe(w)}")
    print(f"total wall time {time.perf_counter() - start:.1f} s for {len(paths)} scenarios")
    bad = any(failed is None or failed for _, _, failed, _ in summary)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
