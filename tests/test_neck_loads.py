"""The neck-load table of summary.md: the model's values from the channels, the ranges cited."""

import re
from pathlib import Path

import numpy as np
import pytest

from rearimpact.analysis.criteria import nkm
from rearimpact.analysis.filters import cfc_filter
from rearimpact.config.scenario import load_scenario
from rearimpact.engine.simulation import simulate
from rearimpact.paper.neck_loads import (
    PUBLISHED,
    REFERENCE,
    SOURCES,
    criterion_names,
    neck_load_lines,
)
from rearimpact.paper.reproduce import _simulate_one

SCENARIO = Path(__file__).parents[1] / "scenarios" / "no_headrest_22deg.toml"
RUN = dict(duration=0.16, settle_time=0.0, output_interval=1e-4)
"""No settling (cheap); 160 ms at 0.1 ms output: CFC 600 needs 6 kHz, the whiplash window
of a run without headrest contact is the first 150 ms."""
REFERENCE_FILE = Path(__file__).parents[1] / "docs" / REFERENCE


@pytest.fixture(scope="module")
def row_and_result():
    run = _simulate_one(SCENARIO, RUN)
    lines = neck_load_lines({run.name: run.criteria})
    row = next(line for line in lines if line.startswith(f"| {run.name} |"))
    result = simulate(load_scenario(SCENARIO).replace(**RUN))
    return row, result


def test_table_values_are_the_filtered_channel_extremes_in_the_window(row_and_result):
    """Recomputed here from the channels: CFC 600, then min and max over 0-150 ms."""
    row, result = row_and_result
    cells = [c.strip() for c in row.strip("|").split("|")][1:]
    t = np.asarray(result.time)
    dt = float(t[1] - t[0])
    inside = t <= 0.15 + 1e-9
    expected = []
    for section in ("upper_neck", "lower_neck"):
        for comp, unit in (("fx", "N"), ("fz", "N"), ("my", "Nm")):
            x = cfc_filter(result.channels[f"{section}_{comp}_{unit}"], dt, 600)[inside]
            expected.append((float(x.min()), float(x.max())))
    for cell, (lo, hi) in zip(cells[:6], expected, strict=True):
        got = [float(v) for v in cell.split(" / ")]
        # 4 significant digits in the table, so 1e-3 relative (plus 0.01 near zero)
        assert got == pytest.approx([lo, hi], rel=1e-3, abs=0.01), cell
    f = lambda name: cfc_filter(result.channels[name], dt, 600)  # noqa: E731
    value = nkm(t, f("upper_neck_fx_N"), f("upper_neck_my_Nm"), window=(0.0, 0.15))["max"][0]
    assert float(cells[6]) == pytest.approx(value, rel=1e-3)
    assert len(cells) == 7 == len(criterion_names()) // 2 + 1


def test_every_published_range_is_cited_and_quoted_from_the_reference():
    lines = "\n".join(neck_load_lines({}))
    reference = REFERENCE_FILE.read_text(encoding="utf-8") if REFERENCE_FILE.is_file() else None
    for published in PUBLISHED:
        assert f"{REFERENCE} {published.citation}" in lines, published
        section, row, source = re.fullmatch(
            r"§(\d) '(.+)' \[(R\d+)\], [HMU]", published.citation
        ).groups()
        assert f"[{source}] {SOURCES[source]}" in lines, source
        if reference is None:
            continue
        # the row exists in that section, and each number quoted is on it
        part = reference.split(f"## {section}.")[1].split("\n## ")[0]
        line = next((x for x in part.splitlines() if x.startswith(f"| {row}")), None)
        assert line is not None and f"[{source}]" in line, published.citation
        for number in re.findall(r"\d+(?:\.\d+)?", published.value):
            assert number in line, (number, published.citation)
