"""The leave-one-out table: written atomically, read back, refused when malformed."""

from pathlib import Path

import pytest

from rearimpact.exceptions import CalibrationError
from rearimpact.paper.huang1998 import PAPER_MAXIMA
from rearimpact.paper.leave_one_out_table import (
    SHIPPED_TABLE,
    Row,
    Table,
    read_table,
    summary_lines,
    table_text,
    write_table,
)

ABOUT = {"date": "2026-12-16", "model": "rearimpact test model"}


def example() -> Table:
    rows = tuple(
        Row(
            case,
            paper,
            paper + 0.5,
            paper - 1.25 + k,
            {"backset": 0.1 + k / 100, "neck_extension_scale": 0.3},
        )
        for k, (case, paper) in enumerate(PAPER_MAXIMA.items())
    )
    return Table(rows, ABOUT)


def test_written_table_reads_back(tmp_path):
    write_table(example(), tmp_path / "loo.csv")
    assert [p.name for p in tmp_path.iterdir()] == ["loo.csv"]
    table = read_table(tmp_path / "loo.csv")
    assert table.about == ABOUT
    for got, want in zip(table.rows, example().rows, strict=True):
        assert got.case == want.case and got.paper == want.paper
        # 5e-4 deg: the file rounds to 3 decimals
        assert got.prediction == pytest.approx(want.prediction, abs=5e-4)
        assert got.error == pytest.approx(want.prediction - want.paper, abs=1e-3)
        assert got.values == pytest.approx(want.values, rel=1e-5)


def test_shipped_table_reads_and_says_when_and_on_what_it_was_made():
    table = read_table(SHIPPED_TABLE)
    lines = summary_lines(table, SHIPPED_TABLE)
    assert table.about["date"] in lines[0] and table.about["model"] in lines[0]
    assert len(lines) == 4 + len(PAPER_MAXIMA)


def edit(text: str, old: str, new: str) -> str:
    assert old in text, old
    return text.replace(old, new, 1)


GOOD = table_text(example())
MALFORMED = {
    "no date": (lambda t: edit(t, "# date: 2026-12-16\n", ""), "no '# date: ...' line"),
    "renamed column": (
        lambda t: edit(t, "left_out_prediction_deg", "prediction"),
        "line 3: columns",
    ),
    "short row": (lambda t: edit(t, ",0.3\n", "\n"), "line 4: 6 fields; allowed: 7"),
    "not a number": (
        lambda t: edit(t, "16.500", "sixteen"),
        "line 4: fitted_on_all_deg = 'sixteen'; allowed: a finite number",
    ),
    "unknown case": (
        lambda t: edit(t, "headrest_22deg", "headrest_23deg"),
        "line 5: case 'headrest_23deg' unknown",
    ),
    "wrong paper value": (
        lambda t: edit(t, "headrest_35deg,16,", "headrest_35deg,15,"),
        "line 4: paper_deg = 15 for headrest_35deg; allowed: the paper's 16",
    ),
    "error not prediction minus paper": (
        lambda t: edit(t, ",-1.250,", ",-1.000,"),
        "line 4: error_deg = -1",
    ),
    "missing row": (
        lambda t: "\n".join(t.splitlines()[:-1]) + "\n",
        "no row for no_headrest_09deg",
    ),
}


@pytest.mark.parametrize("defect", MALFORMED)
def test_malformed_table_is_one_line_naming_file_and_defect(defect, tmp_path):
    change, expected = MALFORMED[defect]
    path = tmp_path / "loo.csv"
    path.write_text(change(GOOD), encoding="utf-8")
    with pytest.raises(CalibrationError) as info:
        read_table(path)
    message = str(info.value)
    assert message.startswith(f"{path}: ") and expected in message, message
    assert "\n" not in message and "allowed" in message


def test_a_failed_write_leaves_the_old_table(tmp_path, monkeypatch):
    path = tmp_path / "loo.csv"
    write_table(example(), path)
    before = path.read_text()

    def broken(table):
        raise OSError("disk full")

    monkeypatch.setattr("rearimpact.paper.leave_one_out_table.table_text", broken)
    with pytest.raises(OSError):
        write_table(example(), path)
    assert path.read_text() == before
    assert [p.name for p in tmp_path.iterdir()] == ["loo.csv"]


def test_missing_table_is_one_line(tmp_path):
    with pytest.raises(CalibrationError, match=r"cannot read the leave-one-out table"):
        read_table(Path(tmp_path / "absent.csv"))
