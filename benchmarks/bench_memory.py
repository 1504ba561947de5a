"""Peak memory of one run at the longest allowed duration, saved and reloaded.

Runs a shipped scenario (default scenarios/viano_22deg.toml) in a fresh process with
``[simulation] duration`` at the largest value the reader allows (5 s; output every
0.1 ms: 50 001 samples of every channel), saves the result, lets it go and loads it
back (as ``run`` then ``assess`` would, in one process), then prints the peak resident
memory of that process (``ru_maxrss``) and whether it is below
the 1 GB limit of issue 27. A run the energy check refuses still reports its peak (the
memory was used before the refusal).

Run from the repository root: ``python benchmarks/bench_memory.py [SCENARIO] [DURATION]``.
"""

import resource
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
LIMIT = 1e9
"""Issue 27's limit on a run's memory [bytes]."""

CHILD = """
import sys, tempfile
from rearimpact.config.scenario import load_scenario
from rearimpact.engine.simulation import simulate
from rearimpact.exceptions import RearImpactError
from rearimpact.results.result import Result
scenario = load_scenario(sys.argv[1]).replace(duration=float(sys.argv[2]))
try:
    result = simulate(scenario)
except RearImpactError as exc:
    print("refused:", exc)
else:
    with tempfile.TemporaryDirectory() as folder:
        result.save(folder + "/res")
        del result  # as a later command (assess, plot) would load it: one result at a time
        again = Result.load(folder + "/res")
    print(f"samples {len(again.time)}, channels {len(again.channels)}")
"""


def main() -> None:
    """Run the child process and print its peak memory."""
    scenario = sys.argv[1] if len(sys.argv) > 1 else str(ROOT / "scenarios" / "viano_22deg.toml")
    duration = sys.argv[2] if len(sys.argv) > 2 else "5.0"
    with tempfile.TemporaryDirectory():
        done = subprocess.run(
            [sys.executable, "-c", CHILD, scenario, duration],
            capture_output=True,
            text=True,
            cwd=ROOT,
        )
    peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss * 1024  # Linux: kB
    print(done.stdout.strip() or done.stderr.strip().splitlines()[-1])
    print(
        f"{Path(scenario).name}, duration {duration} s: peak resident memory "
        f"{peak / 1e6:.0f} MB ({'below' if peak < LIMIT else 'ABOVE'} the 1 GB limit)"
    )


if __name__ == "__main__":
    main()
