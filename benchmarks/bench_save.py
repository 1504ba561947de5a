"""Wall time of writing and reading back one full shipped result.

Runs scenarios/viano_22deg.toml once (300 ms at 10 kHz output: 3 001 samples of every
channel), then prints the best of several ``Result.save`` (``result.npz`` and
``channels.csv``), ``Result.write_csv`` alone and ``Result.load``, with the file sizes.

Run from the repository root: ``python benchmarks/bench_save.py [SCENARIO]``.
"""

import sys
import tempfile
import time
from pathlib import Path

import rearimpact

ROOT = Path(__file__).resolve().parent.parent
REPEATS = 7


def best(action) -> float:
    """Best wall time [s] of ``REPEATS`` calls of ``action``."""
    times = []
    for _ in range(REPEATS):
        t = time.perf_counter()
        action()
        times.append(time.perf_counter() - t)
    return min(times)


def main() -> None:
    path = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "scenarios/viano_22deg.toml"
    result = rearimpact.simulate(rearimpact.load_scenario(path))
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run"
        save = best(lambda: result.save(out))
        csv = best(lambda: result.write_csv(out / "channels.csv"))
        load = best(lambda: rearimpact.Result.load(out))
        sizes = {p.name: p.stat().st_size / 1e6 for p in sorted(out.iterdir())}
    print(f"{path.name}: {len(result.time)} samples, {len(result.channels)} channels; "
          f"best of {REPEATS}")
    print(f"  Result.save       {save:7.3f} s")
    print(f"  Result.write_csv  {csv:7.3f} s")
    print(f"  Result.load       {load:7.3f} s")
    for name, size in sizes.items():
        print(f"  {name:<17} {size:7.2f} MB")


if __name__ == "__main__":
    main()
