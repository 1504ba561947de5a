"""The validation catalogue and ``rearimpact validate`` (rearimpact/validation/).

The independent check of the scorer: the SAFER HBM v11 finite-element model's curves of
the same two tests (copied unchanged into ``tests/corpus/safer_hbm_v11``, with their
attribution) scored with this code against the shipped corridors give the numbers the
Stemper README publishes for them (100 %/0.90 and 59 %/0.82 at 1.8 m/s, 100 %/0.96 and
36 %/0.67 at 2.6 m/s, scored by the README's author with the same package).
"""

from __future__ import annotations

import csv
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

from rearimpact.cli import main
from rearimpact.exceptions import ChannelError, ScenarioError
from rearimpact.validation.corridor import read_outline
from rearimpact.validation.experiment import CATALOGUE, catalogue, load_experiment
from rearimpact.validation.run import COLUMNS, ISO_MISSING, prepare, validate
from rearimpact.validation.scoring import RATING_DT, score

CORPUS = Path(__file__).resolve().parent / "corpus" / "safer_hbm_v11"
SAFER_README = {  # (speed, kind): (inside [%], ISO/TS 18571 overall), README of stemper2004
    ("1.8", "angle"): (100, 0.90),
    ("1.8", "Retraction"): (59, 0.82),
    ("2.6", "angle"): (100, 0.96),
    ("2.6", "Retraction"): (36, 0.67),
}


def _safer_curves(speed: str) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """The SAFER output: time [s] and head-T1 angle [deg] / retraction [mm], as its notebook."""
    with open(CORPUS / f"{speed}-Dynasaur_output.csv", newline="") as handle:
        rows = list(csv.reader(handle, delimiter=";"))
    head, body = rows[:4], rows[4:]

    def column(k: int) -> np.ndarray:
        return np.array([float(r[k]) for r in body if k < len(r) and r[k].strip()])

    series = {head[1][k]: (column(k) * 1e-3, column(k + 1)) for k in range(0, len(head[0]), 2)}
    time = series["Head_ry"][0]
    angle = -np.degrees(series["Head_ry"][1] - np.interp(time, *series["T1_ry"]))
    retraction = series["Head"][1] - np.interp(time, *series["T1"])
    return {"angle": (time, angle), "Retraction": (time, retraction)}


@pytest.mark.parametrize(("speed", "kind"), sorted(SAFER_README))
def test_scorer_reproduces_the_published_safer_hbm_scores(speed, kind):
    """Inside to 0.5 percentage point; ISO/TS 18571 to 0.005 (the README's rounding; the
    package rounds to three digits, and 2.6 m/s angle gives 0.955, 0.96 rounded half up).

    The README rounds to whole per cent and two digits, so a value that rounds to it lies
    within half a unit of its last digit. The SAFER scripts split the outline at its
    largest time (that point ends both bounds) and score on the absolute 0.1 ms grid up to
    the corridor's end; an outline whose closing point is left out of the second bound
    misses 1.8 m/s by 0.024 (angle 0.876) and 0.019 (retraction 0.801).
    """
    inside, iso = SAFER_README[speed, kind]
    corridor = read_outline(
        CATALOGUE / f"stemper2004_{speed}" / f"{speed}ms.csv", ("Stemper", "HT1", kind), 1e-3
    )
    result = score(corridor, *_safer_curves(speed)[kind])
    assert 100 * result.inside == pytest.approx(inside, abs=0.5)
    assert result.iso.overall == pytest.approx(iso, abs=0.005 + 1e-9)
    assert 0.0 <= corridor.end - result.end < RATING_DT


def test_outline_split_at_its_largest_time(tmp_path):
    """A hand outline: forward along y = t, back along y = -t; the turn point ends both.

    At 1.75 ms the second bound is on the closing side from (1.5, -2) to (2, 2): -2 + 4 *
    0.5 = 0, so the midline is (1.75 + 0) / 2 = 0.875.
    """
    corridor = _outline_corridor("0;0\n1;1\n2;2\n1.5;-2\n1;-1\n0;0\n", tmp_path)
    (ta, ya), (tb, yb) = corridor.bounds
    np.testing.assert_allclose(ta, [0, 1e-3, 2e-3])
    np.testing.assert_allclose(tb, [0, 1e-3, 1.5e-3, 2e-3])
    np.testing.assert_allclose(yb, [0, -1, -2, 2])
    assert (corridor.end, corridor.closing_start) == (2e-3, 1.5e-3)
    lower, upper, mid = corridor.at(np.array([1e-3, 1.75e-3]))
    np.testing.assert_allclose(mid, [0.0, 0.875])
    assert (lower[0], upper[0]) == (-1.0, 1.0)


def test_midline_peak_is_taken_before_the_closing_side(tmp_path):
    """Bounds y = 1 and y = -1 + 4 t [ms] up to 1 ms, both closed to (2 ms, 5).

    By hand: at 1 ms the bounds are 1 and 3, midline 2, its largest before the closing
    side (1-2 ms), where the midline climbs to 5 at the turn point. A model equal to 2
    everywhere has no peak error.
    """
    corridor = _outline_corridor("0;1\n1;1\n2;5\n1;3\n0;-1\n", tmp_path)
    time = np.linspace(0.0, 2e-3, 201)
    result = score(corridor, time, np.full_like(time, 2.0))
    assert result.peak_corridor == pytest.approx(2.0, abs=1e-9)
    assert result.peak_error == pytest.approx(0.0, abs=1e-9)
    assert result.end == pytest.approx(2e-3, abs=1e-12)


def _outline_corridor(body: str, tmp: Path):
    path = tmp / "outline.csv"
    path.write_text("S;S\nQ;Q\nX;Y\n" + body)
    return read_outline(path, ("S", "Q"), 1e-3)


def test_outline_time_going_back_is_refused_beyond_the_noise(tmp_path):
    corridor = _outline_corridor("0;0\n1;1\n0.999995;1\n2;2\n1;-1\n0;0\n", tmp_path)
    np.testing.assert_allclose(corridor.bounds[0][0], [0, 1e-3, 2e-3])
    with pytest.raises(ChannelError, match="time goes back from 0.001 s to 0.0005 s"):
        _outline_corridor("0;0\n1;1\n0.5;1\n2;2\n1;-1\n0;0\n", tmp_path)


def _experiment_copy(tmp_path: Path, edit=None) -> Path:
    """Copy the shipped 1.8 m/s experiment, unchanged but for ``edit``, into ``tmp_path``/cat."""
    folder = tmp_path / "cat" / "stemper2004_1.8"
    shutil.copytree(CATALOGUE / "stemper2004_1.8", folder)
    if edit is not None:
        path = folder / "experiment.toml"
        path.write_text(edit(path.read_text()))
    return folder


def test_a_copied_catalogue_runs_the_shipped_occupant(tmp_path):
    """A catalogue copied elsewhere (--catalogue) loads: its scenarios name no occupant
    file and run the repository's urdf/occupant_50m.urdf."""
    experiment = load_experiment(_experiment_copy(tmp_path))
    assert experiment.scenario.occupant == CATALOGUE.parents[2] / "urdf" / "occupant_50m.urdf"


@pytest.mark.parametrize(
    ("edit", "error", "message"),
    [
        (
            lambda t: t.replace('file = "1.8ms.csv"', 'file = "missing.csv"', 1),
            ScenarioError,
            "curves\\[0\\].file = 'missing.csv'; allowed: an existing file",
        ),
        (lambda t: t.replace('"HT1", "angle"', '"HT1", "torque"'), ChannelError, "0 column pairs"),
        (
            lambda t: t.replace('time_unit = "ms"\n', "", 1),
            ScenarioError,
            "missing key 'curves\\[0\\].time_unit'",
        ),
        (
            lambda t: t.replace('unit = "deg"', 'unit = "furlong"'),
            ScenarioError,
            "curves\\[0\\].unit = 'furlong'",
        ),
        (
            lambda t: t.replace('role = "calibration"', 'role = "fit"'),
            ScenarioError,
            "role = 'fit'; allowed: one of calibration, prediction",
        ),
    ],
)
def test_bad_experiments_are_refused_in_one_line(tmp_path, edit, error, message):
    folder = _experiment_copy(tmp_path, edit)
    with pytest.raises(error, match=message) as info:
        load_experiment(folder)
    assert "\n" not in str(info.value)


def test_a_channel_the_run_does_not_record_exits_2_before_running(tmp_path, capsys):
    folder = _experiment_copy(
        tmp_path,
        lambda t: t.replace('channel = "head_t1_extension_deg"', 'channel = "head_t1_twist_deg"'),
    )
    status = main(["validate", "--catalogue", str(folder.parent), "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip()
    assert status == 2 and "\n" not in err
    assert "channel 'head_t1_twist_deg' is not recorded by the run" in err
    assert not (tmp_path / "o").exists()


def test_only_names_an_experiment_of_the_catalogue():
    assert [f.name for f in catalogue()] == ["stemper2004_1.8", "stemper2004_2.6"]
    with pytest.raises(ScenarioError, match="--only nope: no such experiment"):
        catalogue(only="nope")


def test_every_shipped_experiment_loads_with_its_licence():
    for folder in catalogue():
        experiment = load_experiment(folder)
        assert experiment.source["licence"] == "Apache-2.0"
        assert "Apache License" in Path(experiment.source["licence_file"]).read_text()
        assert "Stemper" in experiment.source["citation"]


def test_validate_short_form_writes_results_figure_and_summary(tmp_path):
    """One experiment, 30 ms: the result directory, the PNG, and a summary row per curve.

    The inside share in the summary is checked against one computed here from the raw
    corridor file and the written ``channels.csv`` (np.interp of each bound, on the
    multiples of 0.1 ms from the corridor's start, 0.65 ms, to the run's end, 30 ms).
    """
    out = tmp_path / "v"
    prepared = prepare(catalogue(only="stemper2004_2.6"), out, duration=0.03)
    rows = validate(prepared, out, log=lambda line: None)
    assert [r.curve.name for r in rows] == ["head_t1_angle", "head_retraction"]
    assert (out / "stemper2004_2.6" / "channels.csv").is_file()
    assert (out / "stemper2004_2.6.png").stat().st_size > 10_000
    with open(out / "summary.csv", newline="") as handle:
        table = list(csv.DictReader(handle))
    assert list(table[0]) == list(COLUMNS) and len(table) == 2
    assert table[0]["role"] == "prediction" and table[0]["window_ms"] == "0.7-30.0"  # 0.1 ms
    with open(out / "stemper2004_2.6" / "channels.csv", newline="") as handle:
        channels = list(csv.DictReader(handle))
    time = np.array([float(r["time_s"]) for r in channels])
    model = np.array([float(r["head_t1_extension_deg"]) for r in channels])
    with open(CATALOGUE / "stemper2004_2.6" / "2.6ms.csv", newline="") as handle:
        raw = list(csv.reader(handle, delimiter=";"))
    k = next(i for i in range(len(raw[0])) if raw[1][i] == "HT1" and raw[2][i] == "angle")
    x = np.array([float(r[k]) for r in raw[4:] if r[k]]) * 1e-3
    y = np.array([float(r[k + 1]) for r in raw[4:] if r[k + 1]])
    turn = int(np.argmax(x))
    grid = 1e-4 * np.arange(7, 301)  # the multiples of 0.1 ms from 0.7 to 30 ms
    a = np.interp(grid, x[: turn + 1], y[: turn + 1])
    b = np.interp(grid, x[turn:][::-1], y[turn:][::-1])  # the turn point ends both
    m = np.interp(grid, time, model)
    inside = 100 * np.mean((m >= np.minimum(a, b)) & (m <= np.maximum(a, b)))
    assert float(table[0]["inside_pct"]) == pytest.approx(inside, abs=0.5)


def test_validate_says_once_how_to_get_the_iso_rating_when_it_is_missing(tmp_path, monkeypatch):
    """Without objective-rating-metrics the summary has no ISO rating, and the log says so
    once, with the extra that installs it."""
    monkeypatch.setitem(sys.modules, "objective_rating_metrics.rating", None)
    out, lines = tmp_path / "v", []
    prepared = prepare(catalogue(only="stemper2004_2.6"), out, duration=0.01)
    rows = validate(prepared, out, log=lines.append)
    assert all(r.score.iso is None for r in rows)
    assert lines.count(ISO_MISSING) == 1 and "rearimpact[validation]" in ISO_MISSING
