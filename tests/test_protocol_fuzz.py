"""Property-based tests of the rating-protocol reader: any document loads or fails on one line.

For any mutation of the shipped protocols (rearimpact/data/protocols/*.toml: a value
replaced, a key removed or added, bytes inserted, deleted or truncated, a byte-order mark,
deep nesting), :func:`load_protocol` either returns a :class:`Protocol` or raises a
:class:`ProtocolError` (the :class:`RearImpactError` family) whose message is one line
naming the file; any other exception or a warning fails the test. What loads is
consistent: its criteria name pulses it has and their limits are ordered. The mutations
are those of tests/test_input_fuzz.py, derandomized.
"""

from __future__ import annotations

import math
import shutil
import tempfile
from pathlib import Path

import pytest
from helpers.fuzz import FUZZ, byte_mutations, table_mutations
from hypothesis import given
from hypothesis import strategies as st

from rearimpact.exceptions import ProtocolError
from rearimpact.rating.protocol import PROTOCOL_DIR, Protocol, load_protocol

SEEDS = {
    path.name: path.read_text(encoding="utf-8") for path in sorted(PROTOCOL_DIR.glob("*.toml"))
}
WORK = Path(tempfile.mkdtemp(prefix="rearimpact-protocol-fuzz-"))

pytestmark = pytest.mark.filterwarnings("error")


@pytest.fixture(scope="module", autouse=True)
def _remove_work_folder():
    yield
    shutil.rmtree(WORK, ignore_errors=True)


def loaded_or_refused(data: bytes, name: str) -> Protocol | None:
    """Write ``data`` as ``name`` and load it; check a refusal is one line naming the file."""
    path = WORK / name
    path.write_bytes(data)
    try:
        return load_protocol(path)
    except ProtocolError as exc:
        message = str(exc)
        assert len(message.splitlines()) == 1, repr(message)
        assert str(path) in message, message
        assert "allowed" in message or "line" in message or "TOML" in message, message
        return None


def check_consistent(protocol: Protocol) -> None:
    for criterion in protocol.criteria:
        assert criterion.pulse in protocol.pulses
        limits = [
            x
            for x in (criterion.higher_limit, criterion.lower_limit, criterion.capping_limit)
            if x is not None
        ]
        assert all(math.isfinite(x) for x in limits)
        assert limits == sorted(limits)


def test_the_shipped_protocols_are_the_seeds():
    assert len(SEEDS) >= 2
    for name, text in SEEDS.items():
        check_consistent(loaded_or_refused(text.encode(), name))


MUTATED_TABLES = st.sampled_from(sorted(SEEDS)).flatmap(
    lambda name: table_mutations({name: SEEDS[name]}).map(lambda data: (data, name))
)
"""A shipped protocol with one to three values replaced, removed or added, and its name
(a protocol's ``name`` must be its file's stem)."""


@FUZZ
@given(MUTATED_TABLES)
def test_mutated_protocol_tables_load_or_fail_on_one_line(mutated):
    data, name = mutated
    protocol = loaded_or_refused(data, name)
    if protocol is not None:
        check_consistent(protocol)


@FUZZ
@given(byte_mutations({name: text.encode() for name, text in SEEDS.items()}))
def test_mutated_protocol_bytes_load_or_fail_on_one_line(data):
    for name in SEEDS:
        protocol = loaded_or_refused(data, name)
        if protocol is not None:
            check_consistent(protocol)
