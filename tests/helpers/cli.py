"""The short real scenario the command-line tests run, and the check of a clean failure."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
URDF = ROOT / "urdf" / "occupant_50m.urdf"
LAP = "[belts.lap]"
SHORT = (
    (ROOT / "tests/corpus/paper_scenarios_before/viano_22deg.toml")
    .read_text()
    .replace('urdf = "../../../urdf/occupant_50m.urdf"', f'urdf = "{URDF.as_posix()}"')
    .replace("\nduration = 0.3\n", "\nduration = 0.02\n")
    .replace("settle_time = 0.4", "settle_time = 0.05")
    .replace("output_interval = 1e-4", "output_interval = 1e-3")
)
"""viano_22deg as a user's file with the checkout's occupant: 20 ms after 50 ms of settling,
sampled every 1 ms (a few seconds to run)."""
RESULT_FILES = ("result.npz", "channels.csv", "criteria.json")


def write(tmp_path: Path, text: str, name: str = "scenario.toml") -> Path:
    """Write ``text`` to ``tmp_path / name``; return the path."""
    path = tmp_path / name
    path.write_text(text)
    return path


def error_line(stderr: str) -> str:
    """Check that ``stderr`` is one ``rearimpact: error:`` line, no traceback; return it."""
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("rearimpact: error: "), stderr
    assert "Traceback" not in stderr
    return lines[0]


def one_error_line(capsys) -> str:
    """Read what an in-process command printed; check :func:`error_line`; return the line."""
    captured = capsys.readouterr()
    assert "Traceback" not in captured.out
    return error_line(captured.err)


def assert_clean_failure(tmp_path: Path, out: Path, status: int, captured) -> str:
    """Check status 2, one error line and nothing left behind; return the message."""
    assert status == 2
    line = error_line(captured.err)
    assert "Traceback" not in captured.out
    assert not any((out / name).exists() for name in RESULT_FILES)
    assert not list(tmp_path.glob(".rearimpact-*")), "staging directory left behind"
    return line.removeprefix("rearimpact: error: ")
