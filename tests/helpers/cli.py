"""The short real scenario the command-line tests run, and the check of a clean failure."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
URDF = ROOT / "urdf" / "occupant_50m.urdf"
LAP = "[belts.lap]"
SHORT = (
    (ROOT / "tests/corpus/paper_scenarios_before/viano_22deg.toml").read_text()
    .replace('urdf = "../../../urdf/occupant_50m.urdf"', f'urdf = "{URDF.as_posix()}"')
    .replace("\nduration = 0.3\n", "\nduration = 0.02\n")
    .replace("settle_time = 0.4", "settle_time = 0.05")
    .replace("output_interval = 1e-4", "output_interval = 1e-3")
)
RESULT_FILES = ("result.npz", "channels.csv", "criteria.json")


def write(tmp_path: Path, text: str, name: str = "scenario.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def assert_clean_failure(tmp_path: Path, out: Path, status: int, captured) -> str:
    """Check status 2, one error line and nothing left behind; return the message."""
    assert status == 2
    lines = captured.err.splitlines()
    assert len(lines) == 1, captured.err
    assert lines[0].startswith("rearimpact: error: "), lines[0]
    assert "Traceback" not in captured.err + captured.out
    assert not any((out / name).exists() for name in RESULT_FILES)
    assert not list(tmp_path.glob(".rearimpact-*")), "staging directory left behind"
    return lines[0].removeprefix("rearimpact: error: ")
