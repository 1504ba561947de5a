"""Which heavy modules a fresh interpreter imports to run some code."""

from __future__ import annotations

import subprocess
import sys

HEAVY = ("pinocchio", "numba", "matplotlib", "meshcat", "yourdfpy", "trimesh", "scipy", "tqdm")


def imported_after(code: str) -> list[str]:
    """Run ``code`` in a new interpreter; return the modules of HEAVY it imported."""
    probe = (
        f"import sys\n{code}\n"
        f"print('imported:' + ','.join(m for m in {HEAVY!r} if m in sys.modules))"
    )
    proc = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 0, proc.stderr
    last = proc.stdout.splitlines()[-1]
    assert last.startswith("imported:"), proc.stdout
    return [m for m in last.removeprefix("imported:").split(",") if m]
