"""Wall time of writing and reading back one full shipped result.

Runs scenarios/viano_22deg.toml once (300 ms at 10 kHz output: 3 001 samples of every
channel), then prints the best of several ``Result.save`` (``result.npz``: float32,
deflated), ``Result.save(with_csv=True)`` (and ``channels.csv``), ``Result.write_csv`` alone
and ``Result.load``, with the file sizes and the size of the format-1 layout (float64
arrays stored uncompressed, and the CSV), written here with ``np.savez`` for comparison.

Run from the repository root: ``python benchmarks/bench_save.py [SCENARIO]``.
"""

import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import rearimpact
from rearimpact.results.result import ARRAY_FIELDS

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
        load = best(lambda: rearimpact.Result.load(out))
        npz = (out / "result.npz").stat().st_size / 1e6
        save_csv = best(lambda: result.save(out, with_csv=True))
        csv = best(lambda: result.write_csv(out / "channels.csv"))
        csv_size = (out / "channels.csv").stat().st_size / 1e6
        old = Path(tmp) / "format1.npz"
        np.savez(old, **format_1_arrays(result))
        old_size = old.stat().st_size / 1e6
    print(
        f"{path.name}: {len(result.time)} samples, {len(result.channels)} channels; "
        f"best of {REPEATS}"
    )
    print(f"  Result.save                  {save:7.3f} s")
    print(f"  Result.save(with_csv=True)   {save_csv:7.3f} s")
    print(f"  Result.write_csv             {csv:7.3f} s")
    print(f"  Result.load                  {load:7.3f} s")
    print(f"  result.npz                   {npz:7.2f} MB")
    print(f"  channels.csv                 {csv_size:7.2f} MB")
    print(
        f"  format 1 (npz + csv)         {old_size + csv_size:7.2f} MB "
        f"({old_size:.2f} + {csv_size:.2f}): {(old_size + csv_size) / npz:.1f} x result.npz"
    )


def format_1_arrays(result) -> dict:
    """The arrays of the format-1 ``result.npz`` (float64, as stored before format 2)."""
    arrays = {key: getattr(result, key) for key in ARRAY_FIELDS}
    for group in ("channels", "energy"):
        arrays[f"{group}_names"] = np.asarray(list(getattr(result, group)), dtype=str)
        arrays[f"{group}_values"] = np.stack(list(getattr(result, group).values()))
    arrays["metadata"] = np.asarray(json.dumps(result.metadata))
    return arrays


if __name__ == "__main__":
    main()
