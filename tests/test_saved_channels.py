"""A study's ``[output] channels``: what a sweep's saved case results keep.

Real 20 ms cases of headrest_22deg (two backsets); the saved results of a study with
``[output]`` are compared with those of the same study without it.
"""

from __future__ import annotations

import pytest
from helpers.studies import write_study

from rearimpact.analysis.criteria import registered
from rearimpact.analysis.injury import injury_criteria
from rearimpact.cli import main
from rearimpact.results.result import Result
from rearimpact.studies.results_table import TABLE, read_table

METRICS = (
    '[[metrics]]\nchannel = "head_chest_rotation_deg"\n'
    '[[metrics]]\ncriterion = "T1 x-acceleration"\n'
)
OUTPUT = '[output]\nchannels = ["pelvis_accel_g"]\n'


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    """The same two cases saved with and without ``[output]``: (full, selected, table)."""
    out = {}
    for label, extra in (("full", ""), ("selected", OUTPUT)):
        tmp = tmp_path_factory.mktemp(label)
        study = write_study(tmp, "[22.0]", METRICS + extra)
        assert (
            main(
                ["sweep", str(study), "--out", str(tmp / "out"), "--workers", "1", "--save-results"]
            )
            == 0
        )
        out[label] = tmp / "out"
    return out


def test_a_saved_result_keeps_the_listed_metric_and_criterion_channels_only(saved):
    full = Result.load(saved["full"] / "cases" / "case_0000")
    kept = Result.load(saved["selected"] / "cases" / "case_0000")
    criteria = {c for criterion in registered() for c in criterion.channels}
    expected = {
        "pelvis_accel_g",
        "head_chest_rotation_deg",
        "headrest_force_N",
        *(criteria & set(full.channels)),
    }
    assert set(kept.channels) == expected
    assert len(full.channels) > 2 * len(expected)  # a selection, not every channel again
    for name in expected:  # the kept channels are the full run's, unchanged
        assert (kept.channel(name) == full.channel(name)).all(), name


def test_the_study_criteria_recomputed_from_a_saved_result_are_the_table_s(saved):
    columns, body = read_table(saved["selected"] / TABLE)
    compared = 0
    for row in body:
        found = injury_criteria(Result.load(saved["selected"] / "cases" / row[0])).values
        cell = row[columns.index("T1_x_acceleration")]
        if not cell:  # not computed in the run: not from its saved result either
            assert "T1 x-acceleration" not in found, row
            continue
        # the saved channels are float32 (Result.save): T1 to well within 1e-5 relative
        assert found["T1 x-acceleration"].value == pytest.approx(float(cell), rel=1e-5)
        compared += 1
    assert compared


def test_the_selection_makes_the_saved_result_smaller(saved):
    size = {k: (v / "cases" / "case_0000" / "result.npz").stat().st_size for k, v in saved.items()}
    assert size["selected"] < 0.9 * size["full"], size


def test_an_unknown_output_channel_is_one_line_before_any_case(tmp_path, capsys):
    study = write_study(tmp_path, "[22.0]", METRICS + '[output]\nchannels = ["pelvis_accel"]\n')
    assert main(["sweep", str(study), "--out", str(tmp_path / "out"), "--workers", "1"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1, err
    assert (
        f"{study}: [output] channels entry 'pelvis_accel' is not a channel of "
        "headrest_22deg.toml's results (did you mean 'pelvis_accel_g'"
    ) in err[0]
    assert "; allowed: " in err[0] and "head_chest_rotation_deg" in err[0]
    assert not (tmp_path / "out" / TABLE).exists()


@pytest.mark.parametrize("value", ["[]", '["a", "a"]', '"pelvis_accel_g"'])
def test_a_channel_list_that_is_not_one_is_refused_in_one_line(tmp_path, capsys, value):
    study = write_study(tmp_path, "[22.0]", METRICS + f"[output]\nchannels = {value}\n")
    assert main(["sweep", str(study), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and "output.channels = " in err[0], err
    assert "allowed: a non-empty list of distinct channel names" in err[0]
