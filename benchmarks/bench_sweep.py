"""Parallel efficiency of a 16-case sweep (1 vs 2 local workers) and the Dask path's overhead.

The study: scenarios/headrest_22deg.toml, seatback angle (9, 17.7, 26.3, 35 deg) x backset
(0, 33, 67, 100 mm), metric peak head-to-chest rotation; ``--duration`` and
``--settle-time`` shorten each case (default: the scenario's 300 ms after 0.4 s settling).

For each executor it prints the wall time T, the summed case time C (what the cases took
inside the workers), the utilisation C / (N_workers T) and the per-case overhead
(N_workers T - C) / N_cases: process start, dispatch, result transfer and idle workers.
The parallel efficiency is T(1 worker) / (2 T(2 workers)); on a machine shared with other
jobs it drifts with their load between the runs, which the utilisation does not. With
``--dask`` (needs ``distributed``) the same sweep also runs on a ``LocalCluster`` of 2
single-threaded worker processes. Run:
``python benchmarks/bench_sweep.py [--duration 0.1 --settle-time 0.1] [--dask]``.
"""

import argparse
import tempfile
import time
from pathlib import Path

from rearimpact.config.study import load_study
from rearimpact.studies.executors import dask_executor, local_executor
from rearimpact.studies.sweep import run_sweep

ROOT = Path(__file__).resolve().parent.parent
STUDY = """name = "bench"
base = "{base}"
[fixed]
{fixed}
[design]
type = "grid"
[design.parameters]
"seat.back_angle_deg" = [9.0, 17.7, 26.3, 35.0]
"seat.backset" = [0.0, 0.033, 0.067, 0.1]
[[metrics]]
channel = "head_chest_rotation_deg"
"""


def sweep(study, out: Path, executor, workers: int) -> dict:
    start = time.perf_counter()
    with executor as pool:
        summary = run_sweep(study, out, pool)
    wall = time.perf_counter() - start
    assert not summary.failed, summary.failed
    n = len(summary.ran)
    return dict(
        wall=wall,
        cases=summary.case_wall,
        use=summary.case_wall / (workers * wall),
        overhead=(workers * wall - summary.case_wall) / n,
        n=n,
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, help="[s] after the pulse starts")
    parser.add_argument("--settle-time", type=float, help="[s] of settling")
    parser.add_argument("--dask", action="store_true", help="also run on a Dask LocalCluster")
    args = parser.parse_args()
    fixed = []
    if args.duration is not None:
        fixed.append(f'"simulation.duration" = {args.duration}')
    if args.settle_time is not None:
        fixed.append(f'"simulation.settle_time" = {args.settle_time}')
    tmp = Path(tempfile.mkdtemp(prefix="bench-sweep-"))
    path = tmp / "bench.toml"
    base = (ROOT / "scenarios" / "headrest_22deg.toml").as_posix()
    path.write_text(STUDY.format(base=base, fixed="\n".join(fixed)))
    study = load_study(path)
    runs = {
        "local pool, 1 worker": sweep(study, tmp / "w1", local_executor(1), 1),
        "local pool, 2 workers": sweep(study, tmp / "w2", local_executor(2), 2),
    }
    if args.dask:
        from distributed import LocalCluster

        with LocalCluster(
            n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address=None
        ) as cluster:
            runs["Dask LocalCluster, 2 workers"] = sweep(
                study, tmp / "dask", dask_executor(cluster.scheduler_address), 2
            )
    print(
        f"{'executor':<30} {'cases':>5} {'wall s':>8} {'case s':>8} {'utilisation':>12} "
        f"{'overhead s/case':>16}"
    )
    for label, r in runs.items():
        print(
            f"{label:<30} {r['n']:>5} {r['wall']:>8.2f} {r['cases']:>8.2f} "
            f"{r['use']:>12.1%} {r['overhead']:>16.3f}"
        )
    one, two = runs["local pool, 1 worker"], runs["local pool, 2 workers"]
    print(
        f"parallel efficiency, 2 local workers: {one['wall'] / (2 * two['wall']):.1%} "
        "(target >= 90 %)"
    )
    if args.dask:
        dask = runs["Dask LocalCluster, 2 workers"]
        print(
            f"Dask overhead minus local-pool overhead: "
            f"{dask['overhead'] - two['overhead']:+.3f} s per case"
        )


if __name__ == "__main__":
    main()
