"""The validation pipeline: CSV provenance, ISO/TS 18571 rating, peak errors."""

import numpy as np
import pytest

from rearimpact.exceptions import ChannelError
from rearimpact.paper.validation import (
    ValidationCurve,
    compare,
    iso18571_rating,
    read_curve,
    read_curves,
)

HEADER = """# source: synthetic
# figure: Huang 1998 Fig 7
# scenario: viano_22deg
# channel: chest_rotation_deg
# units: deg
# digitiser: test
"""
T = np.arange(0.0, 0.2 + 5e-5, 1e-4)


def pulse(shift=0.0, scale=1.0):
    return scale * 15.0 * np.exp(-(((T - 0.12 - shift) / 0.03) ** 2))


def write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_reads_curve_and_provenance(tmp_path):
    rows = "\n".join(f"{t:.4f},{v:.6f}" for t, v in zip(T[::10], pulse()[::10], strict=True))
    write(tmp_path, "a.csv", HEADER + "time_s,value\n" + rows + "\n")
    (curve,) = read_curves(tmp_path)
    assert curve.scenario == "viano_22deg" and curve.channel == "chest_rotation_deg"
    assert curve.header["units"] == "deg"
    np.testing.assert_allclose(curve.value, pulse()[::10], atol=1e-6)
    assert read_curves(tmp_path / "absent") == []


@pytest.mark.parametrize(
    "text, match",
    [
        ("time_s,value\n0,1\n1,2\n", "header lacks"),
        (HEADER + "t,v\n0,1\n1,2\n", "columns"),
        (HEADER + "time_s,value\n0,1\n0,2\n", "strictly increasing"),
        (HEADER + "time_s,value\n0,one\n", "not two numbers"),
    ],
)
def test_bad_csv_is_named(tmp_path, text, match):
    path = write(tmp_path, "bad.csv", text)
    with pytest.raises(ChannelError, match=match) as info:
        read_curve(path)
    assert str(path) in str(info.value)


def test_peak_and_time_errors(tmp_path):
    curve = ValidationCurve(tmp_path / "c.csv", {}, T, pulse())
    result = compare(curve, T, pulse(shift=0.01, scale=1.2))
    # sampled on the same 0.1 ms grid: peak +3 deg, time +10 ms, exact to the grid
    assert result.peak_error == pytest.approx(3.0, abs=1e-6)
    assert result.peak_time_error == pytest.approx(0.01, abs=1e-4)


def test_iso18571_identical_is_one_and_degrades_monotonically():
    pytest.importorskip("objective_rating_metrics")
    assert iso18571_rating(T, pulse(), pulse()) == pytest.approx(1.0, abs=1e-3)
    shifted = [iso18571_rating(T, pulse(), pulse(shift=s)) for s in (0.0, 0.005, 0.015, 0.03)]
    scaled = [iso18571_rating(T, pulse(), pulse(scale=k)) for k in (1.0, 1.1, 1.3, 1.6)]
    for scores in (shifted, scaled):
        assert all(a > b for a, b in zip(scores, scores[1:], strict=False)), scores
        assert 0.0 <= scores[-1] < 0.9


def test_reproduce_rates_a_dropped_in_curve_by_its_peak_and_peak_time(tmp_path):
    """A dropped-in triangle peaking at 5 deg at 10 ms is scored against the short
    (20 ms) run: peak error = model peak - 5 deg, time error = model peak time - 10 ms, the
    model's peak read from the run's own summary.csv row (cells rounded to 0.01 deg and
    0.1 ms in summary.md)."""
    import csv
    from pathlib import Path

    from rearimpact.paper.reproduce import reproduce

    scenarios = Path(__file__).resolve().parent.parent / "scenarios"
    t = np.arange(0.0, 0.0201, 1e-3)
    rows = "\n".join(f"{x:.4f},{5.0 * (1 - abs(x - 0.01) / 0.01):.6f}" for x in t)
    folder = tmp_path / "validation"
    folder.mkdir()
    write(folder, "fig07_chest.csv", HEADER + "time_s,value\n" + rows + "\n")
    out = reproduce(
        tmp_path / "out",
        scenarios,
        workers=2,
        validation_dir=folder,
        overrides=dict(duration=0.02, settle_time=0.02, output_interval=1e-3),
    )
    with (out / "summary.csv").open() as handle:
        run = next(r for r in csv.DictReader(handle) if r["scenario"] == "viano_22deg")
    peak, peak_ms = float(run["chest_rotation_deg_peak"]), float(run["chest_rotation_deg_time_ms"])
    summary = (out / "summary.md").read_text()
    line = next(x for x in summary.splitlines() if x.startswith("| fig07_chest.csv"))
    cells = [c.strip() for c in line.strip("|").split("|")]
    assert cells[1:3] == ["viano_22deg", "chest_rotation_deg"]
    assert float(cells[4].removesuffix(" deg")) == pytest.approx(peak - 5.0, abs=0.006)
    assert float(cells[5]) == pytest.approx(peak_ms - 10.0, abs=0.06)
    assert peak < 1.0 and peak_ms > 10.0  # the occupant barely turns in 20 ms


def test_reproduce_rejects_a_curve_for_an_unknown_scenario(tmp_path):
    from pathlib import Path

    from rearimpact.paper.reproduce import reproduce

    folder = tmp_path / "validation"
    folder.mkdir()
    write(
        folder,
        "x.csv",
        HEADER.replace("viano_22deg", "viano_99deg") + "time_s,value\n0,0\n0.01,1\n",
    )
    with pytest.raises(ChannelError, match="viano_99deg.*not reproduced"):
        reproduce(tmp_path / "out", Path("."), validation_dir=folder)
