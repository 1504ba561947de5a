"""Saved result files: corrupt ``result.npz``, re-runs into an old directory, the CSV text.

Every corrupt file must give one ``ResultError`` line naming the file, from
``Result.load`` and from the ``view`` and ``export`` commands, never a traceback; a
re-run replaces the whole directory, a failed one leaves it as it was.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import zipfile
from pathlib import Path
from tempfile import mkdtemp

import numpy as np
import pytest
from helpers.cli import SHORT, write
from helpers.results import synthetic

import rearimpact.engine.simulation
from rearimpact.cli import main
from rearimpact.exceptions import OutputError, ResultError, SimulationError
from rearimpact.outputs import MANIFEST
from rearimpact.results.result import ARRAY_FIELDS, Result


@pytest.fixture(scope="module")
def saved(tmp_path_factory) -> Path:
    """A synthetic result saved once; tests corrupt copies of its ``result.npz``."""
    out = tmp_path_factory.mktemp("saved") / "run"
    synthetic(duration=0.05).save(out)
    return out / "result.npz"


def _arrays(npz: Path) -> dict[str, np.ndarray]:
    with np.load(npz) as z:
        return {key: z[key] for key in z.files}


def _rewritten(npz: Path, target: Path, **changes) -> None:
    arrays = _arrays(npz)
    for key, value in changes.items():
        if value is None:
            del arrays[key]
        else:
            arrays[key] = value
    np.savez(target, **arrays)


def _bad_crc(npz: Path, target: Path) -> None:
    data = bytearray(npz.read_bytes())
    with zipfile.ZipFile(npz) as z:
        info = z.getinfo("time.npy")
    # the member's bytes start after its 30-byte local header, name and extra field; its
    # last (deflated) byte is flipped
    start = info.header_offset + 30 + len(info.filename) + len(info.extra)
    data[start + info.compress_size - 1] ^= 0xFF
    target.write_bytes(bytes(data))


def _corrupt(kind: str, npz: Path, target: Path) -> None:
    raw = npz.read_bytes()
    n = len(_arrays(npz)["time"])
    if kind == "truncated":
        target.write_bytes(raw[: len(raw) // 2])
    elif kind == "empty":
        target.write_bytes(b"")
    elif kind == "random bytes":
        target.write_bytes(np.random.default_rng(0).bytes(4096))
    elif kind == "bad CRC":
        _bad_crc(npz, target)
    elif kind == "missing key":
        _rewritten(npz, target, sled=None)
    elif kind == "object array":
        _rewritten(npz, target, body_names=np.array(["neck", {"x": 1}], dtype=object))
    elif kind == "bad JSON metadata":
        _rewritten(npz, target, metadata=np.asarray("{not json"))
    elif kind == "metadata not an object":
        _rewritten(npz, target, metadata=np.asarray("[1, 2]"))
    elif kind == "metadata nested 100 000 deep":
        _rewritten(npz, target, metadata=np.asarray("[" * 100_000 + "]" * 100_000))
    elif kind == "mismatched array lengths":
        _rewritten(npz, target, sled=np.zeros((n - 1, 3)))
    elif kind == "channel names and values disagree":
        arrays = _arrays(npz)
        _rewritten(npz, target, channels_values=arrays["channels_values"][:-1])
    elif kind == "text where numbers belong":
        _rewritten(npz, target, q=np.full((n, 1), "x"))
    elif kind == "a single array":
        np.save(target.with_suffix(".npy"), np.zeros(3))
        target.with_suffix(".npy").replace(target)
    else:
        raise AssertionError(kind)


CORRUPTIONS = {
    "truncated": "not a readable result file",
    "empty": "not a readable result file",
    "random bytes": "not a readable result file",
    "bad CRC": "not a readable result file",
    "missing key": "missing sled",
    "object array": "not a readable result file",
    "bad JSON metadata": "metadata is not valid JSON",
    "metadata not an object": "metadata is list; expected a JSON object",
    "metadata nested 100 000 deep": "metadata nests too deep to read",
    "mismatched array lengths": "Result.sled has shape",
    "channel names and values disagree": "channels_values has shape",
    "text where numbers belong": "q holds <U1; expected real numbers",
    "a single array": "holds a single array, not a saved result",
}


@pytest.fixture(params=list(CORRUPTIONS))
def corrupt(request, saved, tmp_path) -> tuple[Path, str]:
    """A result directory whose ``result.npz`` is broken one way; and the expected text."""
    directory = tmp_path / "broken"
    directory.mkdir()
    _corrupt(request.param, saved, directory / "result.npz")
    return directory, CORRUPTIONS[request.param]


def test_load_of_a_corrupt_file_names_the_file_and_the_fault(corrupt):
    directory, expected = corrupt
    with pytest.raises(ResultError) as info:
        Result.load(directory)
    message = str(info.value)
    assert message.startswith(f"{directory / 'result.npz'}: "), message
    assert expected in message
    assert "\n" not in message


@pytest.mark.parametrize("command", ["view", "export"])
def test_cli_on_a_corrupt_file_is_one_line(corrupt, command, tmp_path, capsys):
    directory, expected = corrupt
    target = (
        ["--html", str(tmp_path / "page.html")]
        if command == "view"
        else ["--iso-mme", str(tmp_path / "iso")]
    )
    assert main([command, str(directory), *target]) == 2
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("rearimpact: error: "), captured.err
    assert str(directory / "result.npz") in lines[0] and expected in lines[0]
    assert "Traceback" not in captured.err + captured.out
    assert not (tmp_path / "page.html").exists() and not (tmp_path / "iso").exists()


def test_a_saved_result_loads_without_pickle(saved):
    # every stored array is a plain (non-object) array: numpy reads it with pickles off
    with np.load(saved, allow_pickle=False) as z:
        assert all(z[key].dtype != object for key in z.files)


def test_rerun_into_an_older_result_replaces_it_whole(tmp_path):
    out = tmp_path / "run"
    synthetic(duration=0.05).save(out)
    newer = synthetic(duration=0.04)
    newer.save(out)
    assert sorted(p.name for p in out.iterdir()) == [".rearimpact-written", "result.npz"]
    assert len(Result.load(out).time) == len(newer.time)
    assert not list(tmp_path.glob(".rearimpact-*")), "staging directory left behind"


@pytest.mark.parametrize("added", ("run.html", "notes"))
def test_rerun_refuses_a_result_folder_someone_added_to(added, tmp_path):
    out = tmp_path / "run"
    synthetic(duration=0.05).save(out)
    extra = out / added
    if added == "notes":
        extra.mkdir()
        (extra / "todo.txt").write_text("mine")
    else:
        extra.write_text("a page the user wrote")
    before = sorted(p.relative_to(out) for p in out.rglob("*"))
    with pytest.raises(OutputError, match=f"holds {added}, not written by rearimpact"):
        synthetic(duration=0.04).save(out)
    assert sorted(p.relative_to(out) for p in out.rglob("*")) == before
    assert len(Result.load(out).time) == len(synthetic(duration=0.05).time)


def test_save_refuses_a_directory_that_holds_no_result(tmp_path):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "thesis.tex").write_text("not ours")
    with pytest.raises(
        OutputError,
        match="holds thesis.tex, not written by rearimpact .* "
        "allowed: a new or empty directory, or one holding only an older "
        "result rearimpact wrote",
    ):
        synthetic(duration=0.05).save(out)
    assert [p.name for p in out.iterdir()] == ["thesis.tex"]


def test_a_failed_write_leaves_the_older_result_untouched(tmp_path, monkeypatch):
    out = tmp_path / "run"
    synthetic(duration=0.05).save(out)
    before = {p.name: p.read_bytes() for p in out.iterdir()}

    def failing_csv(self, path):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(Result, "write_csv", failing_csv)
    with pytest.raises(OutputError, match="writing failed"):
        synthetic(duration=0.04).save(out, with_csv=True)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert not list(tmp_path.glob(".rearimpact-*"))


def test_a_failed_run_leaves_the_older_result_untouched(tmp_path, capsys, monkeypatch):
    out = tmp_path / "out"
    synthetic(duration=0.05).save(out)
    before = {p.name: p.read_bytes() for p in out.iterdir()}

    def simulate(sim, progress=None):
        raise SimulationError("integration diverged at t = 1 ms")

    monkeypatch.setattr(rearimpact.engine.simulation, "simulate", simulate)
    assert main(["run", str(write(tmp_path, SHORT)), "--out", str(out)]) == 2
    assert "integration diverged" in capsys.readouterr().err
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


def test_csv_holds_every_number_exactly(tmp_path):
    rng = np.random.default_rng(1)
    result = synthetic(duration=0.05)
    n = len(result.time)
    # magnitudes over 600 decades, subnormals and signed zeros: the shortest text must
    # still read back to the same float64 (exact equality)
    wide = rng.normal(size=n) * 10.0 ** rng.integers(-300, 300, size=n)
    wide[:4] = (5e-324, -0.0, 1e16, 1e-5)
    result = dataclasses.replace(result, channels={**result.channels, "wide_1": wide})
    result.write_csv(tmp_path / "channels.csv")
    with (tmp_path / "channels.csv").open(newline="") as handle:
        rows = list(csv.reader(handle))
    data = np.array(rows[1:], dtype=float)
    np.testing.assert_array_equal(data[:, rows[0].index("wide_1")], wide)
    np.testing.assert_array_equal(data[:, 0], result.time)
    text = (tmp_path / "channels.csv").read_text()
    assert "0.00001" in text and "1e+16" in text, "plain decimal and exponent forms"


def test_csv_writes_non_finite_numbers_as_python_does(tmp_path):
    result = synthetic(duration=0.05)
    odd = np.linspace(0.0, 1.0, len(result.time))
    odd[1:4] = (np.nan, np.inf, -np.inf)
    result = dataclasses.replace(result, channels={**result.channels, "odd_1": odd})
    result.write_csv(tmp_path / "channels.csv")
    with (tmp_path / "channels.csv").open(newline="") as handle:
        rows = list(csv.reader(handle))
    column = [row[rows[0].index("odd_1")] for row in rows[1:]]
    assert column[1:4] == ["nan", "inf", "-inf"]
    np.testing.assert_array_equal(np.array(column, dtype=float), odd)


def test_an_older_compressed_result_still_loads(saved, tmp_path):
    # results written before the uncompressed format: same keys, deflated members
    old = tmp_path / "old"
    old.mkdir()
    np.savez_compressed(old / "result.npz", **_arrays(saved))
    loaded = Result.load(old)
    np.testing.assert_array_equal(loaded.time, Result.load(saved.parent).time)


def _format_1(result: Result, directory: Path) -> None:
    """Write ``result`` as format 1 did: float64 arrays, stored, no ``format`` key."""
    directory.mkdir()
    arrays = {key: getattr(result, key) for key in ARRAY_FIELDS}
    for group in ("channels", "energy"):
        arrays[f"{group}_names"] = np.asarray(list(getattr(result, group)), dtype=str)
        values = list(getattr(result, group).values())
        arrays[f"{group}_values"] = np.stack(values) if values else np.zeros((0, len(result.time)))
    arrays["metadata"] = np.asarray(json.dumps(result.metadata))
    np.savez(directory / "result.npz", **arrays)


@pytest.fixture(scope="module")
def short_result() -> Result:
    """A real 20 ms run (every channel and energy term of the shipped model)."""
    import rearimpact

    return rearimpact.simulate(rearimpact.load_scenario(write(Path(mkdtemp()), SHORT)))


def test_saved_arrays_are_float32_of_the_run_and_time_is_exact(short_result, tmp_path):
    """Format 2 rounds each value to float32: within 2^-24 of its magnitude (a value and
    its float32 differ by at most half a unit in the last place, 2^-24 relative); the
    sample times are kept exactly; every array reloads as float64."""
    short_result.save(tmp_path / "run")
    back = Result.load(tmp_path / "run")
    np.testing.assert_array_equal(back.time, short_result.time)
    for key in ("q", "v", "a", "com_acceleration", "body_rotation", "sled"):
        got, want = getattr(back, key), getattr(short_result, key)
        assert got.dtype == np.float64
        np.testing.assert_allclose(got, want, rtol=2.0**-24, atol=0.0, err_msg=key)
    for group in ("channels", "energy"):
        for name, want in getattr(short_result, group).items():
            np.testing.assert_allclose(
                getattr(back, group)[name], want, rtol=2.0**-24, atol=0.0, err_msg=name
            )
    assert back.metadata == short_result.metadata
    with np.load(tmp_path / "run" / "result.npz") as z:
        assert z["q"].dtype == np.float32 and z["time"].dtype == np.float64
        assert int(z["format"]) == 2


@pytest.mark.parametrize("make", [synthetic, None], ids=["synthetic", "real 20 ms"])
def test_criteria_of_a_reloaded_result_print_as_the_run_s(make, short_result, tmp_path):
    """The assessment printed from a saved result (float32 channels) is the run's, line for
    line, and every criterion value agrees to 1e-5 relative (float32 rounding, 6e-8, grown
    by the filters and differences; the printed digits are 3 to 4)."""
    from rearimpact.analysis.whiplash import assess

    result = make() if make else short_result
    result.save(tmp_path / "run")
    back = Result.load(tmp_path / "run")
    before, after = assess(result), assess(back)
    assert after.lines() == before.lines()
    for name, row in before.rows.items():
        assert after.rows[name].value == pytest.approx(row.value, rel=1e-5, abs=1e-9), name


def test_a_format_1_result_loads_exactly(tmp_path):
    """A result written by the previous format (float64, uncompressed, no format key)
    loads with every value as written."""
    result = synthetic(duration=0.05)
    _format_1(result, tmp_path / "old")
    back = Result.load(tmp_path / "old")
    np.testing.assert_array_equal(back.q, result.q)
    for name, values in result.channels.items():
        np.testing.assert_array_equal(back.channels[name], values)


def test_view_export_and_assess_read_a_format_1_result(short_result, tmp_path, capsys):
    _format_1(short_result, tmp_path / "old")
    assert main(["assess", str(tmp_path / "old")]) == 0
    assert "whiplash seat assessment" in capsys.readouterr().out
    assert main(["export", str(tmp_path / "old"), "--iso-mme", str(tmp_path / "iso")]) == 0
    assert main(["view", str(tmp_path / "old"), "--html", str(tmp_path / "page.html")]) == 0
    assert (tmp_path / "page.html").stat().st_size > 0


def test_a_newer_format_is_refused_in_one_line(saved, tmp_path):
    (tmp_path / "new").mkdir()
    _rewritten(saved, tmp_path / "new" / "result.npz", format=np.asarray(3))
    with pytest.raises(ResultError, match=r"result format 3; allowed: 1 to 2 \(a newer "):
        Result.load(tmp_path / "new")


def test_save_writes_the_csv_only_when_asked(tmp_path):
    synthetic(duration=0.05).save(tmp_path / "a")
    synthetic(duration=0.05).save(tmp_path / "b", with_csv=True)
    assert sorted(p.name for p in (tmp_path / "a").iterdir()) == [MANIFEST, "result.npz"]
    assert sorted(p.name for p in (tmp_path / "b").iterdir()) == [
        MANIFEST,
        "channels.csv",
        "result.npz",
    ]
