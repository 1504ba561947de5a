"""Reuse of settled states: the occupant settles once per occupant, seat and posture.

Settling (:func:`rearimpact.engine.simulation.simulate`, step 1) depends only on the built
occupant model, its force elements, the posed configuration and the settling time, not on
the pulse, the event's integrator or the recording. Runs that share those (a sweep over
ΔV or pulse shape, a repeated run, the paper scenarios rerun by ``reproduce``) can start
from the same settled state, so it is kept in memory and in a cache directory and reused.

The key is a SHA-256 digest of everything settling reads: the digest of the occupant URDF
as it was loaded, the joint laws, every scenario record but the event's (seat, posture,
contacts, elements, settling time; pickled to be hashed, never unpickled), the settling
integrator, rearimpact's source and data files and the versions of the numerical
libraries, and the content of the built model, posed configuration and seat planes as
they are when it runs (so a part changed in place after :func:`build` is seen); a
simulation whose elements a caller has replaced is settled afresh and not kept
(:meth:`rearimpact.engine.simulation.Simulation.settling_key`). Settling is
deterministic, so a reused state is bit-identical to a recomputed one and so are the
results. The cache directory is ``$REARIMPACT_CACHE_DIR`` or ``~/.cache/rearimpact``
(``$XDG_CACHE_HOME/rearimpact``); ``REARIMPACT_CACHE_DIR=off`` keeps states in memory
only. Entries are small (about 2.5 kB); deleting the directory is always safe. A cache file
that cannot be read or written is ignored: the state is then settled again.
"""

from __future__ import annotations

import functools
import hashlib
import os
import pickle
import tempfile
import zipfile
import zlib
from collections import OrderedDict
from collections.abc import Mapping
from pathlib import Path

import numpy as np

CACHE_ENV = "REARIMPACT_CACHE_DIR"
"""Environment variable naming the cache directory; ``off`` disables the disk cache."""
MEMORY_ENTRIES = 64
"""Settled states kept in memory per process (least recently used dropped first)."""
_FIELDS = ("q", "v", "memory", "state")
_memory: OrderedDict[str, tuple[np.ndarray, ...]] = OrderedDict()


def cache_directory() -> Path | None:
    """Return the disk cache directory, or ``None`` when ``REARIMPACT_CACHE_DIR=off``."""
    configured = os.environ.get(CACHE_ENV)
    if configured is not None:
        return None if configured.strip().lower() == "off" else Path(configured)
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "rearimpact"


@functools.cache
def _code_digest() -> bytes:
    """Digest of rearimpact's source and data files and the numerical libraries' versions.

    numba's version is read from its metadata: with the kernels compiled ahead of time a
    run does not import numba.
    """
    import importlib.metadata

    import pinocchio

    digest = hashlib.sha256(
        f"{np.__version__} {pinocchio.__version__} {importlib.metadata.version('numba')}".encode()
    )
    package = Path(__file__).resolve().parents[1]
    for path in sorted(package.rglob("*")):
        if path.suffix in (".py", ".toml", ".csv") and "__pycache__" not in path.parts:
            digest.update(path.relative_to(package).as_posix().encode())
            digest.update(path.read_bytes())
    return digest.digest()


def settling_key(occupant: str, joint_laws: Mapping, setup: tuple) -> str:
    """Return the cache key of a settling run (hex SHA-256).

    Args:
        occupant: the SHA-256 digest of the occupant URDF it was loaded from.
        joint_laws: the joint laws by joint name.
        setup: everything else settling reads from the scenario (records that pickle
            deterministically: seat, posture, contacts, element specs, settling time and
            integrator).
    """
    digest = hashlib.sha256(_code_digest())
    digest.update(occupant.encode())
    digest.update(pickle.dumps((sorted(joint_laws.items()), setup), protocol=5))
    return digest.hexdigest()


def lookup(key: str) -> tuple[np.ndarray, ...] | None:
    """Return ``(q, v, memory, state)`` settled under ``key`` (fresh copies), or ``None``."""
    found = _memory.get(key)
    if found is None:
        found = _read(key)
        if found is None:
            return None
        _remember(key, found)
    else:
        _memory.move_to_end(key)
    return tuple(x.copy() for x in found)


def store(key: str, q: np.ndarray, v: np.ndarray, memory: np.ndarray, state: np.ndarray) -> None:
    """Keep a settled state under ``key`` in memory and, if possible, on disk."""
    arrays = tuple(np.array(x, dtype=float) for x in (q, v, memory, state))
    _remember(key, arrays)
    directory = cache_directory()
    if directory is None:
        return
    temporary = None
    try:
        directory.mkdir(parents=True, exist_ok=True)
        handle, temporary = tempfile.mkstemp(dir=directory, suffix=".tmp")
        with os.fdopen(handle, "wb") as stream:
            np.savez(stream, **dict(zip(_FIELDS, arrays, strict=True)))
        os.replace(temporary, directory / f"{key}.npz")
    except OSError:
        if temporary is not None:
            Path(temporary).unlink(missing_ok=True)


def _remember(key: str, arrays: tuple[np.ndarray, ...]) -> None:
    _memory[key] = arrays
    _memory.move_to_end(key)
    while len(_memory) > MEMORY_ENTRIES:
        _memory.popitem(last=False)


def _read(key: str) -> tuple[np.ndarray, ...] | None:
    directory = cache_directory()
    if directory is None:
        return None
    try:
        with np.load(directory / f"{key}.npz", allow_pickle=False) as stored:
            arrays = tuple(np.array(stored[name], dtype=float) for name in _FIELDS)
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile, zlib.error):
        return None
    if not all(a.ndim == 1 and np.isfinite(a).all() for a in arrays):
        return None
    return arrays
