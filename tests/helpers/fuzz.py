"""Hypothesis strategies that mutate seed documents: TOML values replaced, removed or added,
bytes inserted, deleted or truncated; the settings every fuzz test runs with."""

from __future__ import annotations

import json
import math
import tomllib

from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

FUZZ = settings(
    max_examples=200,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow],
)


def toml_value(value) -> str:
    """Write one value as inline TOML (tables as inline tables)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float) and not math.isfinite(value):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf")
    if isinstance(value, int | float):
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, list):
        return "[" + ", ".join(map(toml_value, value)) + "]"
    return "{" + ", ".join(f"{toml_value(k)} = {toml_value(v)}" for k, v in value.items()) + "}"


def toml_document(data: dict) -> str:
    return "".join(f"{toml_value(k)} = {toml_value(v)}\n" for k, v in data.items())


def lookup(data, path):
    for part in path:
        data = data[part]
    return data


def paths(node, prefix=()):
    """Every path (keys and indices) to a value inside the parsed tables."""
    items = node.items() if isinstance(node, dict) else enumerate(node)
    for key, value in items:
        yield (*prefix, key)
        if isinstance(value, dict | list):
            yield from paths(value, (*prefix, key))


TEXT = st.text(st.characters(exclude_categories=["Cs"]), max_size=12)
KEYS = (
    st.sampled_from(
        [
            "name",
            "shape",
            "file",
            "peak_g",
            "duration",
            "delta_v",
            "links",
            "joints",
            "urdf",
            "path",
            "anchor",
            "link",
            "point",
            "method",
            "head_level",
            "knee_left",
            "neck",
            "K0",
            "x",
        ]
    )
    | TEXT
)
LEAVES = (
    st.integers()
    | st.integers(300, 500).map(lambda d: 3 * 10**d * (-1) ** d)
    | st.floats()
    | st.booleans()
    | TEXT
    | st.sampled_from(
        [
            "table",
            "half_sine",
            "triangle",
            "trapezoid",
            "euroncap_low",
            "rk4",
            "dopri5",
            "literature",
            "calibrated",
            "pelvis",
            "head",
            "../x",
            "/",
            ".",
            "..",
            "sled.csv",
            "viano.toml",
        ]
    )
)
VALUES = (
    LEAVES
    | LEAVES
    | st.recursive(
        LEAVES,
        lambda inner: st.lists(inner, max_size=4) | st.dictionaries(KEYS, inner, max_size=3),
        max_leaves=8,
    )
)
"""Mostly single values (a number where a number belongs tests its range), some nested."""


@st.composite
def table_mutations(draw, seeds: dict[str, str]) -> bytes:
    """A seed document (scenario or study) with one to three values replaced, removed or
    added."""
    data = tomllib.loads(seeds[draw(st.sampled_from(sorted(seeds)))])
    for _ in range(draw(st.integers(1, 3))):
        where = list(paths(data))
        leaves = [p for p in where if not isinstance(lookup(data, p), dict | list)]
        if leaves and draw(st.integers(0, 3)):
            where = leaves
        *parents, key = draw(st.sampled_from(where)) if where else ("x",)
        node = data
        for part in parents:
            node = node[part]
        action = draw(st.sampled_from(["replace", "remove", "add"]))
        if action == "add" and isinstance(node, dict):
            node[draw(KEYS)] = draw(VALUES)
        elif action == "remove" and isinstance(node, dict):
            del node[key]
        else:
            node[key] = draw(VALUES)
    return toml_document(data).encode()


@st.composite
def byte_mutations(draw, seeds: dict[str, bytes]) -> bytes:
    """A seed file's bytes with a few bytes inserted, deleted or replaced, or a BOM."""
    data = bytearray(seeds[draw(st.sampled_from(sorted(seeds)))])
    for _ in range(draw(st.integers(1, 3))):
        at = draw(st.integers(0, len(data)))
        action = draw(st.sampled_from(["insert", "delete", "truncate", "bom", "nest"]))
        if action == "insert":
            data[at:at] = draw(
                st.binary(min_size=1, max_size=6)
                | st.sampled_from(
                    [b"\xff", b"\xc3", b"\x00", b'"', b"\r", b"\n", b"#", b",", b"1e308", b"-"]
                )
            )
        elif action == "delete":
            del data[at : at + draw(st.integers(1, 8))]
        elif action == "truncate":
            del data[at:]
        elif action == "bom":
            data[0:0] = b"\xef\xbb\xbf"
        else:
            depth = draw(st.integers(1, 1500))
            data[at:at] = b"[" * depth + b"]" * depth
    return bytes(data)
