"""What ``run`` writes beside the result (criteria.json) and what ``plot`` draws."""

from __future__ import annotations

import json

import numpy as np
import pytest
from PIL import Image

from rearimpact.analysis.injury import injury_criteria
from rearimpact.cli import main
from rearimpact.report.result_plot import PANELS, panel_curves
from rearimpact.results.result import Result
from rearimpact.shipped import scenario_file

SHORT = """base = "{base}"
name = "short_viano"
[simulation]
duration = 0.16
settle_time = 0.0
"""
"""The shipped viano_22deg for 160 ms without settling: every criterion of the whiplash
window (0-150 ms), quickly."""


def refuse_nan(text):
    raise ValueError(f"criteria.json holds {text}, which is not JSON")


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("run")
    scenario = tmp / "short.toml"
    scenario.write_text(SHORT.format(base=scenario_file("viano_22deg").as_posix()))
    assert main(["run", str(scenario), "--out", str(tmp / "out")]) == 0
    return tmp / "out"


def test_run_writes_the_criteria_of_its_result_as_strict_json(run_dir):
    data = json.loads(
        (run_dir / "criteria.json").read_text(encoding="utf-8"), parse_constant=refuse_nan
    )
    expected = injury_criteria(Result.load(run_dir))  # recomputed from the saved result
    assert data["scenario"] == "short_viano"
    assert data["whiplash_window_s"] == list(expected.window)
    assert set(data["criteria"]) == set(expected.values)
    assert data["unavailable"] == expected.unavailable
    for name, c in expected.values.items():
        written = data["criteria"][name]
        # criteria.json is computed from the run in memory (float64); the saved result
        # stores its channels as float32 (2^-24 relative), so a criterion recomputed from
        # it, through filters and a square (NIC), agrees to about 1e-7 relative
        assert written["value"] == pytest.approx(c.value, rel=1e-6, abs=1e-9), name
        assert (written["unit"], written["filter"]) == (c.unit, c.filter)
        assert written["time_s"] == c.time
    assert data["criteria"]["NIC"]["unit"] == "m²/s²"


def test_run_lists_criteria_json_among_what_it_wrote(tmp_path, capsys):
    scenario = tmp_path / "short.toml"
    scenario.write_text(SHORT.format(base=scenario_file("viano_22deg").as_posix()))
    assert main(["run", str(scenario), "--out", str(tmp_path / "o")]) == 0
    last = capsys.readouterr().out.strip().splitlines()[-1]
    assert last.endswith(f"and {tmp_path / 'o' / 'criteria.json'}")


def test_plot_draws_every_panel_from_the_results_own_channels(run_dir):
    assert main(["plot", str(run_dir)]) == 0
    image = np.asarray(Image.open(run_dir / "channels.png").convert("RGB"))
    assert image.shape[:2] == (1100, 1320)
    result = Result.load(run_dir)
    for index, (title, _, _) in enumerate(PANELS):
        curves = panel_curves(result, index)
        assert curves, title
        source = result.energy if index == len(PANELS) - 1 else result.channels
        for name, values in curves.items():
            assert values is source[name]
    # matplotlib's first four line colours are drawn: blue, orange, green, red
    colours = {tuple(c) for c in image.reshape(-1, 3)[::7]}
    for colour in ((31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40)):
        assert colour in colours, colour


def test_plot_of_a_folder_without_a_result_is_one_line_and_status_2(tmp_path, capsys):
    status = main(["plot", str(tmp_path)])
    err = capsys.readouterr().err
    assert status == 2
    assert err.startswith("rearimpact: error: ") and err.count("\n") == 1
    assert not (tmp_path / "channels.png").exists()


def test_a_rerun_replaces_a_result_with_its_criteria_and_plot(tmp_path):
    """criteria.json and channels.png are listed as rearimpact's own, so a re-run may
    replace the directory (a file rearimpact did not write would be refused)."""
    scenario = tmp_path / "short.toml"
    scenario.write_text(SHORT.format(base=scenario_file("viano_22deg").as_posix()))
    out = tmp_path / "out"
    assert main(["run", str(scenario), "--out", str(out)]) == 0
    assert main(["plot", str(out)]) == 0
    assert main(["run", str(scenario), "--out", str(out)]) == 0
    assert (out / "criteria.json").is_file()
    assert not (out / "channels.png").exists()  # the re-run replaced the directory whole
    (out / "mine.txt").write_text("not rearimpact's")
    assert main(["run", str(scenario), "--out", str(out)]) == 2
