"""Runs and wall time of converged Sobol indices (the grown design of ``sensitivity``).

Runs ``rearimpact sensitivity STUDY --method sobol --workers 2`` without ``--samples``
(default STUDY: scenarios/studies/paper_unknowns.toml) into a temporary directory, or
into OUT with ``--out OUT`` (then ``--resume`` continues it), and prints each round's line
as it goes, then the figures: total runs, wall time, wall time per run, the widest
total-index interval of each metric, and whether every one is below the target. With
``--refit DIR`` it runs nothing: it fits the finished table of DIR again and prints the
widths and the fits' CPU time (e.g. to compare a run of another machine).

Run from the repository root: ``python benchmarks/bench_sobol.py [STUDY] [--workers N]``.
"""

import argparse
import tempfile
import time
from pathlib import Path

from rearimpact.studies.converged_sobol import (
    TARGET_WIDTH,
    design,
    fit_all,
    load_grown,
    round_line,
    run_converged_sobol,
)
from rearimpact.studies.results_table import TABLE, read_table

ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("study", nargs="?", default=ROOT / "scenarios/studies/paper_unknowns.toml")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", type=Path)
    parser.add_argument("--resume", action="store_true")
    parser.add_argument("--refit", type=Path, metavar="DIR")
    args = parser.parse_args()
    study = load_grown(args.study)
    if args.refit:
        runs = len(read_table(args.refit / TABLE)[1])
        grown = design(study, runs)
        start = time.process_time()
        fitted = fit_all(grown, args.refit)
        print(round_line(grown, fitted, TARGET_WIDTH, None))
        print(f"fit of {len(fitted)} metrics: {time.process_time() - start:.1f} s CPU")
        return
    with tempfile.TemporaryDirectory() as tmp:
        out = args.out or Path(tmp) / "sobol"
        before = len(read_table(out / TABLE)[1]) if (out / TABLE).exists() else 0
        start = time.perf_counter()
        report = run_converged_sobol(study, out, args.workers, resume=args.resume, progress=False)
        wall = time.perf_counter() - start
        runs = report.sweep.total
        grown = design(study, runs)
        fitted = fit_all(grown, out)
    ran = runs - before
    print(
        f"{Path(args.study).name}: {runs} runs ({ran} by this call) in {wall:.0f} s wall on "
        f"{args.workers} workers, {wall / max(ran, 1):.2f} s per run"
    )
    for metric, (chaos, _) in fitted.items():
        print(
            f"  {metric:<32} widest ST interval {2 * chaos.ST_conf.max():.3f} "
            f"({grown.parameters[chaos.widest]}), Q2 {chaos.q2:.3f}"
        )
    print(*report.notes, sep="\n")


if __name__ == "__main__":
    main()
