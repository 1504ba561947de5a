"""Start-up: CPU and wall time of whole ``rearimpact run`` processes, warm and first.

    python benchmarks/bench_startup.py [--scenario viano_22deg] [--runs 5] [--first 3]
        TREE [TREE ...]

Each TREE is a source tree of rearimpact run as ``python -m rearimpact.cli run SCENARIO``
with ``PYTHONPATH=TREE``, the trees in turn (A B A B ...), so a loaded machine slows all
alike. For a tree whose kernels are compiled ahead of time, build them in place first
(``python setup.py build_ext --inplace`` in the tree); the script prints which trees use
them. Python writes its bytecode caches (as ``pip install`` does), and one warm-up run per
tree fills numba's and the settled-state caches.

- warm: the caches filled (numba's in a temporary ``NUMBA_CACHE_DIR``, the settled states
  in a temporary ``REARIMPACT_CACHE_DIR``), ``--runs`` runs per tree;
- first: both caches empty before every run (a first run after installation), ``--first``
  runs per tree.

CPU is user + sys of the finished process (``os.wait4``), the figure that holds on a
shared machine; wall is printed too. Medians, and each tree's ratio to the first tree
pair by pair.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def timed(command: list[str], env: dict, cwd: Path) -> tuple[float, float]:
    """Run ``command`` in ``cwd``; return its (CPU user + sys, wall) seconds; fail if it fails.

    ``cwd`` is not a tree: ``python -m`` puts the working folder first on ``sys.path``.
    """
    start = time.perf_counter()
    proc = subprocess.Popen(
        command, env=env, cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE
    )
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - start
    stderr = proc.stderr.read().decode()
    proc.stderr.close()
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(command)} failed ({proc.returncode}):\n{stderr}")
    return usage.ru_utime + usage.ru_stime, wall


def environment(tree: Path, numba_cache: Path, settled_cache: Path) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONDONTWRITEBYTECODE",)}
    env.update(
        PYTHONPATH=str(tree),
        NUMBA_CACHE_DIR=str(numba_cache),
        REARIMPACT_CACHE_DIR=str(settled_cache),
    )
    return env


def kernels_of(tree: Path, cwd: Path) -> str:
    probe = (
        "try:\n    from rearimpact.forces.compiled_kernels import compiled_module\n"
        "except ImportError:\n    print('numba JIT')\n"
        "else:\n    print('compiled ahead of time' if compiled_module() else 'numba JIT')"
    )
    env = dict(os.environ, PYTHONPATH=str(tree))
    return subprocess.run(
        [sys.executable, "-c", probe], env=env, cwd=cwd, capture_output=True, text=True, check=True
    ).stdout.strip()


def report(label: str, figures: dict[Path, list[tuple[float, float]]]) -> None:
    trees = list(figures)
    print(f"\n{label}: median CPU (user+sys) / wall [s]; ratio to the first tree, pair by pair")
    for tree in trees:
        cpu = [c for c, _ in figures[tree]]
        wall = [w for _, w in figures[tree]]
        line = (
            f"  {str(tree):40s} CPU {statistics.median(cpu):6.2f} "
            f"({min(cpu):.2f}-{max(cpu):.2f})  wall {statistics.median(wall):6.2f}"
        )
        if tree != trees[0]:
            ratios = [
                c / c0 for (c, _), (c0, _) in zip(figures[tree], figures[trees[0]], strict=True)
            ]
            line += (
                f"  CPU ratio {statistics.median(ratios):.2f} ({min(ratios):.2f}-{max(ratios):.2f})"
            )
        print(line)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("trees", nargs="+", type=Path)
    parser.add_argument("--scenario", default="viano_22deg")
    parser.add_argument("--runs", type=int, default=5, help="warm runs per tree")
    parser.add_argument("--first", type=int, default=3, help="first runs per tree")
    args = parser.parse_args()
    trees = [t.resolve() for t in args.trees]
    with tempfile.TemporaryDirectory(prefix="bench-startup-") as scratch:
        scratch = Path(scratch)
        for tree in trees:
            print(f"{tree}: kernels {kernels_of(tree, scratch)}")

        def command(tree: Path) -> list[str]:
            scenario = tree / "scenarios" / f"{args.scenario}.toml"
            return [sys.executable, "-m", "rearimpact.cli", "run", str(scenario), "--out",
                    str(scratch / "out")]  # fmt: skip

        warm_env = {
            tree: environment(tree, scratch / f"numba{i}", scratch / f"settled{i}")
            for i, tree in enumerate(trees)
        }
        for tree in trees:
            timed(command(tree), warm_env[tree], scratch)  # warm-up: bytecode, numba, settled state
        warm = {tree: [] for tree in trees}
        for _ in range(args.runs):
            for tree in trees:
                warm[tree].append(timed(command(tree), warm_env[tree], scratch))
        first = {tree: [] for tree in trees}
        for run in range(args.first):
            for i, tree in enumerate(trees):
                fresh = scratch / f"first{run}-{i}"
                env = environment(tree, fresh / "numba", fresh / "settled")
                first[tree].append(timed(command(tree), env, scratch))
    report(f"warm `rearimpact run {args.scenario}` ({args.runs} runs per tree)", warm)
    report(f"first `rearimpact run {args.scenario}`, caches empty ({args.first} runs)", first)


if __name__ == "__main__":
    main()
