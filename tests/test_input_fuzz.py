"""Property-based tests of the input readers: any input loads or fails on one line.

For any mutation of the seed scenarios (tests/corpus/scenario/), studies
(tests/corpus/study/) and pulse tables (tests/corpus/pulse/), :func:`load_scenario`,
:func:`load_study` and :meth:`Tabulated.from_csv` either return
a valid object or raise a :class:`RearImpactError` whose message is one line; any other
exception or a numpy warning (overflow, NaN) fails the test. A few generated scenarios go
through ``rearimpact run`` (5 ms, no settling): the exit status is 0 with both result files
or 2 with one error line and nothing written.

Mutations act on the parsed tables (a value replaced, a key removed or added, then written
back as TOML) and on the bytes (inserted, deleted, a byte-order mark, a truncation). The
runs are derandomized so CI sees the same examples every time.
"""

from __future__ import annotations

import contextlib
import io
import math
import shutil
import tempfile
import tomllib
from pathlib import Path

import pytest
from helpers.fuzz import FUZZ, TEXT, byte_mutations, table_mutations, toml_document
from hypothesis import example, given, settings
from hypothesis import strategies as st

from rearimpact.cli import main
from rearimpact.config.scenario import load_scenario
from rearimpact.config.study import MAX_CASES, load_study
from rearimpact.constants import G
from rearimpact.exceptions import RearImpactError
from rearimpact.outputs import MANIFEST
from rearimpact.pulses.limits import PULSE_LIMITS
from rearimpact.pulses.tabulated import Tabulated
from rearimpact.toml_reader import is_name

ROOT = Path(__file__).resolve().parents[1]
CORPUS = ROOT / "tests" / "corpus"
SEEDS = {
    path.name: path.read_text()
    .replace('"../../../urdf/', f'"{(ROOT / "urdf").as_posix()}/')
    .replace('"../pulse/', f'"{(CORPUS / "pulse").as_posix()}/')
    for path in sorted((CORPUS / "scenario").glob("*.toml"))
}
PULSE_SEEDS = {path.name: path.read_bytes() for path in sorted((CORPUS / "pulse").glob("*.csv"))}
STUDY_SEEDS = {
    path.name: path.read_text().replace('"../scenario/', f'"{(CORPUS / "scenario").as_posix()}/')
    for path in sorted((CORPUS / "study").glob("*.toml"))
}
WORK = Path(tempfile.mkdtemp(prefix="rearimpact-fuzz-"))

pytestmark = pytest.mark.filterwarnings("error")


@pytest.fixture(scope="module", autouse=True)
def _remove_work_folder():
    yield
    shutil.rmtree(WORK, ignore_errors=True)


def test_seeds_are_valid():
    assert len(SEEDS) >= 3 and len(PULSE_SEEDS) >= 3 and len(STUDY_SEEDS) >= 3
    for name, text in SEEDS.items():
        load_scenario(write(text.encode(), name))
    for name, text in STUDY_SEEDS.items():
        load_study(write(text.encode(), name))
    for name, data in PULSE_SEEDS.items():
        Tabulated.from_csv(write(data, name))


def write(data: bytes, name: str = "case.toml") -> Path:
    path = WORK / name
    path.write_bytes(data)
    return path


def loads_or_one_line(load, path: Path):
    """Return what ``load(path)`` returns, or None after checking its one-line error."""
    try:
        return load(path)
    except RearImpactError as exc:
        message = str(exc)
        assert message and len(message.splitlines()) == 1, repr(message)
        return None


def check_pulse(pulse) -> None:
    assert PULSE_LIMITS["duration"].lo <= pulse.duration <= PULSE_LIMITS["duration"].hi
    assert abs(pulse.extreme) <= PULSE_LIMITS["peak_g"].hi * G
    assert 0.0 <= pulse.delta_v <= PULSE_LIMITS["delta_v"].hi
    assert math.isfinite(pulse.displacement(2.0))


@FUZZ
@given(table_mutations(SEEDS))
def test_mutated_scenario_tables_load_or_fail_on_one_line(data):
    scenario = loads_or_one_line(load_scenario, write(data))
    if scenario is not None:
        assert is_name(scenario.name)
        check_pulse(scenario.pulse)


@FUZZ
@given(byte_mutations({name: text.encode() for name, text in SEEDS.items()}))
def test_mutated_scenario_bytes_load_or_fail_on_one_line(data):
    scenario = loads_or_one_line(load_scenario, write(data))
    if scenario is not None:
        check_pulse(scenario.pulse)


@FUZZ
@given(table_mutations(STUDY_SEEDS))
def test_mutated_study_tables_load_or_fail_on_one_line(data):
    study = loads_or_one_line(load_study, write(data, "study.toml"))
    if study is not None:
        assert 1 <= len(study.cases) <= MAX_CASES
        assert study.metrics


@FUZZ
@given(byte_mutations({name: text.encode() for name, text in STUDY_SEEDS.items()}))
def test_mutated_study_bytes_load_or_fail_on_one_line(data):
    loads_or_one_line(load_study, write(data, "study.toml"))


CELLS = (
    st.floats().map(repr)
    | st.integers(300, 500).map(lambda d: str(-(10**d)))
    | TEXT
    | st.sampled_from(
        [
            "",
            "nan",
            "-inf",
            "1e308",
            "-1e-320",
            "0x10",
            "1_000",
            '"1"',
            "1,2",
            "\ufefftime_s",
            "time_s",
            "accel_g",
            "accel_m_s2",
            "1" * 131_073,
        ]
    )
)


@st.composite
def csv_mutations(draw) -> bytes:
    """A seed pulse table with cells replaced, rows added or removed, or bytes changed."""
    if draw(st.booleans()):
        return draw(byte_mutations(PULSE_SEEDS))
    lines = PULSE_SEEDS[draw(st.sampled_from(sorted(PULSE_SEEDS)))].decode().splitlines()
    rows = [line.split(",") for line in lines]
    for _ in range(draw(st.integers(1, 4))):
        i = draw(st.integers(0, len(rows) - 1)) if rows else 0
        action = draw(st.sampled_from(["cell", "cell", "row", "drop"]))
        if action == "cell" and rows:
            rows[i][draw(st.integers(0, len(rows[i]) - 1))] = draw(CELLS)
        elif action == "row":
            rows.insert(i, draw(st.lists(CELLS, min_size=1, max_size=3)))
        elif rows:
            del rows[i]
    return "\n".join(",".join(row) for row in rows).encode("utf-8", "surrogatepass")


@FUZZ
@given(csv_mutations())
def test_mutated_pulse_tables_load_or_fail_on_one_line(data):
    pulse = loads_or_one_line(Tabulated.from_csv, write(data, "pulse.csv"))
    if pulse is not None:
        check_pulse(pulse)


def short(seed: str) -> str:
    """A seed scenario shortened to a 5 ms run without settling."""
    return (
        SEEDS[seed]
        .replace("duration = 0.3", "duration = 0.005")
        .replace("settle_time = 0.4", "settle_time = 0.0")
    )


NEAR_VALID = {
    ("pulse", "peak_g"): st.floats(-5.0, 150.0),
    ("pulse", "delta_v"): st.floats(-1.0, 40.0) | st.just(1e308),
    ("seat", "back_angle_deg"): st.floats(-10.0, 70.0),
    ("integrator", "step"): st.sampled_from([1e-4, 4e-4, 1e-3, 1e-2, 0.0]),
    ("posture", "head_level"): st.floats(-0.5, 1.5) | st.booleans(),
    ("name",): st.sampled_from(["ok_name", "../up", "a/b", ".x"]),
}
RECLINER_NUMBERS = (
    st.floats(-1e3, 1e5)
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.sampled_from([0.0, 5e-324, 1e-320, 1e-300, 1e300, 1.7e308])
)
NEAR_VALID_YIELDING = {
    **{
        ("seat", "recliner", key): RECLINER_NUMBERS
        for key in (
            "yield_moment",
            "stiffness",
            "hardening",
            "unloading_stiffness",
            "damping",
            "mass",
            "com_height",
            "com_behind",
            "pitch_inertia",
        )
    },
    ("contact", "law_per"): st.sampled_from(["sphere", "segment", "segments", ""]),
    ("joints", "neck", "y", "k1_neg"): RECLINER_NUMBERS,
    ("joints", "neck", "y", "k1"): st.floats(0.0, 100.0),
}
"""Values near and far from the allowed ones of the yielding seed's new tables (a
``k1`` beside the seed's ``k1_neg`` is a symmetric key beside one of its sides)."""


def changed_values(near_valid: dict) -> st.SearchStrategy[dict]:
    """One to three of the ``near_valid`` keys, each with a value of its strategy."""
    return st.dictionaries(
        st.sampled_from(sorted(near_valid)), st.none(), min_size=1, max_size=3
    ).flatmap(lambda keys: st.fixed_dictionaries({k: near_valid[k] for k in keys}))


def run_exits_0_or_2(seed: str, changes: dict) -> None:
    """Run the shortened ``seed`` with ``changes``: exit 0 with both files, or 2 with one line."""
    data = tomllib.loads(short(seed))
    for (*tables, key), value in changes.items():
        node = data
        for table in tables:
            node = node[table]
        node[key] = value
    case = Path(tempfile.mkdtemp(dir=WORK))
    path = case / "scenario.toml"
    path.write_text(toml_document(data))
    out = case / "out"
    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        status = main(["run", str(path), "--out", str(out)])
    written = sorted(p.name for p in out.glob("*")) if out.exists() else []
    assert not list(case.glob(".rearimpact-*")), "staging directory left behind"
    assert "rearimpact: warning" not in stderr.getvalue(), stderr.getvalue()
    if status == 0:
        assert written == [MANIFEST, "channels.csv", "criteria.json", "result.npz"], written
    else:
        assert status == 2, (status, stderr.getvalue())
        lines = stderr.getvalue().splitlines()
        assert len(lines) == 1 and lines[0].startswith("rearimpact: error: "), lines
        assert written == [], written


@settings(max_examples=8, deadline=None, derandomize=True, database=None)
@given(changed_values(NEAR_VALID))
def test_cli_run_exits_0_or_2_and_writes_all_or_nothing(changes):
    run_exits_0_or_2("viano.toml", changes)


@settings(max_examples=8, deadline=None, derandomize=True, database=None)
@given(changed_values(NEAR_VALID_YIELDING))
@example({("seat", "recliner", "yield_moment"): 1e-320})
def test_cli_run_of_the_new_tables_exits_0_or_2_and_writes_all_or_nothing(changes):
    run_exits_0_or_2("yielding.toml", changes)


SEATS = st.fixed_dictionaries(
    {
        "back_angle_deg": st.floats(0.0, 60.0),
        "backset": st.floats(-0.03, 0.3),
        "headrest": st.booleans(),
    }
)
"""Any seatback angle and backset the reader allows, with or without a headrest."""


@settings(max_examples=3, deadline=None, derandomize=True, database=None)
@given(SEATS)
def test_allowed_seats_start_settled_and_close_their_energy_account(seat):
    """Three generated seats (each settles for 0.4 s, then 10 ms of the event): the run
    starts settled (rest_check) and simulate's energy check (the account closes, no
    element gives back what it dissipated) passes."""
    from rearimpact.engine.simulation import simulate

    data = tomllib.loads(SEEDS["viano.toml"])
    data["seat"].update(seat)
    data["simulation"].update(duration=0.01, output_interval=1e-3)
    result = simulate(load_scenario(write(toml_document(data).encode(), "seat.toml")))
    assert result.metadata["settling"]["settled"], result.metadata["settling"]
