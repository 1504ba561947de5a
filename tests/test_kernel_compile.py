"""First-run compile: the joint, belt, point-kinematics and dynamics kernels compile cheaply.

The first run after installation compiles every numba kernel; most of that time used to go
to numba's library code compiled on behalf of array expressions in the kernels (array
allocation, ``min``/``max``, and the shape-mismatch error message of broadcasting, which
alone pulls in numba's string formatting) and to helpers compiled once per literal
argument. The check compiles everything afresh in a new interpreter with an empty cache
and lists what numba compiled, which is deterministic, instead of timing it.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
OWN_MODULES = (
    "rearimpact.engine.dynamics",
    "rearimpact.forces.base",
    "rearimpact.forces.belt",
    "rearimpact.forces.joint_resistance",
    "rearimpact.forces.contact_kernel",
    "rearimpact.forces.contact_law",
    "rearimpact.forces.plane_contact",
)
PROBE = """
import json, sys
from numba.core import event
import rearimpact

compiled = []  # [function, kernel compiled from Python that needed it, signature]

class Listener(event.Listener):
    def __init__(self):
        self.stack = []

    def on_start(self, ev):
        func = ev.data["dispatcher"].py_func
        self.stack.append(f"{func.__module__}.{func.__qualname__}")

    def on_end(self, ev):
        name = self.stack.pop()
        compiled.append([name, self.stack[0] if self.stack else name, str(ev.data["args"])])

event.register("numba:compile", Listener())
scenario = rearimpact.load_scenario(sys.argv[1]).replace(duration=0.005, settle_time=0.0)
rearimpact.simulate(scenario)
print(json.dumps(compiled))
"""


def test_own_kernels_compile_only_own_code_once(tmp_path):
    env = dict(
        os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba-cache"), REARIMPACT_JIT="1"
    )  # numba's compile, even beside a module of kernels compiled ahead of time
    proc = subprocess.run(
        [sys.executable, "-c", PROBE, str(ROOT / "scenarios" / "viano_22deg.toml")],
        capture_output=True,
        text=True,
        timeout=600,
        env=env,
    )
    assert proc.returncode == 0, proc.stderr
    compiled = json.loads(proc.stdout.splitlines()[-1])
    roots = {root for _, root, _ in compiled}
    for kernel in (
        "engine.dynamics._gather",
        "engine.dynamics._write_wrenches",
        "forces.belt._belt_kernel",
        "forces.joint_resistance._joint_kernel",
    ):
        assert f"rearimpact.{kernel}" in roots, f"{kernel} was not compiled (cache not empty?)"
    own = [(name, root, sig) for name, root, sig in compiled if root.startswith(OWN_MODULES)]
    library = sorted(
        {f"{name} (for {root})" for name, root, _ in own if not name.startswith("rearimpact.")}
    )
    assert library == [], "numba library code compiled for the kernels: " + "; ".join(library)
    names = [name for name, _, _ in own]
    repeated = sorted({f"{name}: {sig}" for name, _, sig in own if names.count(name) > 1})
    assert repeated == [], "compiled more than once: " + "; ".join(repeated)
