"""Size of one saved sweep case with and without a study's ``[output] channels``.

Runs the first case of a shipped study (default ``scenarios/studies/paper_unknowns.toml``,
300 ms) once and saves its result twice: whole, and keeping only what ``[output] channels
= CHANNELS`` (default ``head_chest_rotation_deg``) with the study's metrics keeps
(:mod:`rearimpact.studies.saved_channels`); prints the channel counts and both sizes of
``result.npz``.

Run from the repository root: ``python benchmarks/bench_saved_channels.py [STUDY [CHANNEL ...]]``.
"""

import sys
import tempfile
from dataclasses import replace
from pathlib import Path

from rearimpact.config.study import load_study
from rearimpact.engine.simulation import simulate
from rearimpact.results.result import RESULT_FILE
from rearimpact.studies.saved_channels import keep_channels, saved_channels


def main() -> None:
    path = sys.argv[1] if len(sys.argv) > 1 else "scenarios/studies/paper_unknowns.toml"
    listed = tuple(sys.argv[2:]) or ("head_chest_rotation_deg",)
    study = replace(load_study(path), output_channels=listed)
    result = simulate(study.scenario(study.cases[0]))
    kept = keep_channels(result, saved_channels(study))
    with tempfile.TemporaryDirectory() as tmp:
        full = (result.save(Path(tmp) / "full") / RESULT_FILE).stat().st_size
        small = (kept.save(Path(tmp) / "kept") / RESULT_FILE).stat().st_size
    print(
        f"{path}, case_0000: {len(result.channels)} channels, result.npz {full / 1e6:.2f} MB; "
        f"[output] channels = {list(listed)}: {len(kept.channels)} channels, "
        f"{small / 1e6:.2f} MB ({full / small:.2f}x smaller)"
    )


if __name__ == "__main__":
    main()
