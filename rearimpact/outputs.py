"""Output locations: checked before the long work starts, filled atomically.

A command that writes files checks its output location first (:func:`check_target`,
:func:`check_directory`, :func:`output_file`), so that a bad ``--out`` (an existing file,
a path under a file, a read-only folder) is one line and exit 2 before anything is
simulated.

A result directory or an ISO-MME export is written whole into a temporary sibling
directory (``.rearimpact-<name>-*``, on the same file system) and renamed onto the target
only when complete (:func:`replace_directory`): a failure leaves the target as it was
and nothing else behind, and a target replaced this way holds no file of what it held
before.
"""

from __future__ import annotations

import os
import secrets
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path

from rearimpact.exceptions import OutputError

STAGING_PREFIX = ".rearimpact-"


def _blocking_file(path: Path) -> Path | None:
    """Return ``path`` or the first of its ancestors that exists and is not a directory."""
    for candidate in (path, *path.parents):
        if candidate.exists() or candidate.is_symlink():
            return None if candidate.is_dir() else candidate
    return None


def _refuse_file(path: Path, option: str, shown: Path, allowed: str) -> None:
    """Raise if ``path`` or one of its ancestors is an existing non-directory."""
    blocker = _blocking_file(path)
    if blocker is not None:
        where = "is" if blocker == shown else f"lies under {blocker}, which is"
        raise OutputError(f"{option} {shown}: {where} an existing file; allowed: {allowed}")


def _creatable(path: Path, option: str, create: bool = True, shown: Path | None = None,
               allowed: str = "a directory or a path that can be created") -> None:
    """Check that the directory ``path`` is or can become a writable directory.

    With ``create``, make it (and its parents) and try a file in it; without, make and
    remove a probe directory in its nearest existing ancestor. Messages name ``shown``
    (default ``path``).
    """
    shown = path if shown is None else shown
    _refuse_file(path, option, shown, allowed)
    try:
        if create:
            path.mkdir(parents=True, exist_ok=True)
            tempfile.TemporaryFile(dir=path).close()
        else:
            existing = next(p for p in (path, *path.parents) if p.exists())
            os.rmdir(tempfile.mkdtemp(prefix=STAGING_PREFIX, dir=existing))
    except OSError as exc:
        raise OutputError(f"{option} {shown}: cannot write there ({exc.strerror or exc}); "
                          "allowed: a writable location") from None


def _sibling(target: Path, tag: str) -> Path:
    """Create a new empty directory beside ``target`` (mode as ``mkdir`` gives)."""
    path = target.parent / f"{STAGING_PREFIX}{tag}-{secrets.token_hex(4)}"
    path.mkdir()
    return path


def check_directory(path: str | Path, option: str = "--out") -> Path:
    """Check, creating nothing, that ``path`` is or can become a writable directory.

    Raises:
        OutputError: naming ``option``, the path and what is allowed.
    """
    path = Path(path).absolute()
    _creatable(path, option, create=False)
    return path


def output_file(path: str | Path, option: str) -> Path:
    """Check that a file can be written at ``path`` (its folder is created if needed).

    Raises:
        OutputError: ``path`` is a directory, lies under a file or is not writable.
    """
    path = Path(path).absolute()
    if path.is_dir():
        raise OutputError(f"{option} {path}: is a directory; allowed: a file name")
    _creatable(path.parent, option, shown=path, allowed="a file name in a directory")
    if path.exists() and not os.access(path, os.W_OK):
        raise OutputError(f"{option} {path}: the file is read-only; allowed: a writable file")
    return path


def check_target(
    target: str | Path,
    replaceable: Callable[[Path], bool],
    option: str,
    allowed: str,
) -> Path:
    """Check that :func:`replace_directory` may produce ``target``; return it absolute.

    Args:
        target: the directory to produce.
        replaceable: says whether an existing non-empty ``target`` may be replaced whole
            (an empty directory always may).
        option: how messages name the target (``--out``, ``--iso-mme``).
        allowed: what messages say is allowed.

    Raises:
        OutputError: ``target`` is a file, a non-empty directory that ``replaceable``
            refuses, or its folder is not writable.
    """
    target = Path(target).absolute()
    _refuse_file(target, option, target, allowed)
    if target.is_dir() and any(target.iterdir()) and not replaceable(target):
        raise OutputError(f"{option} {target}: is a non-empty directory; allowed: {allowed}")
    _creatable(target.parent, option, shown=target, allowed=allowed)
    return target


def replace_directory(
    target: str | Path,
    write: Callable[[Path], object],
    replaceable: Callable[[Path], bool],
    option: str,
    allowed: str,
) -> Path:
    """Fill a temporary sibling of ``target`` with ``write`` and rename it onto ``target``.

    Args:
        target: the directory to produce.
        write: called with the staging directory; it writes every file of the target.
        replaceable: as for :func:`check_target`, which runs first.
        option: as for :func:`check_target`.
        allowed: as for :func:`check_target`.

    Returns:
        ``target``, absolute.

    Raises:
        OutputError: as :func:`check_target`, before ``write`` runs; or an ``OSError``
            while writing or renaming.
    """
    target = check_target(target, replaceable, option, allowed)
    staging = _sibling(target, target.name)
    aside: Path | None = None
    try:
        try:
            write(staging)
            if target.exists():
                aside = _sibling(target, "old")
                os.replace(target, aside / "old")
            try:
                os.replace(staging, target)
            except OSError:
                if aside is not None:
                    os.replace(aside / "old", target)
                raise
        except OSError as exc:
            raise OutputError(f"{option} {target}: writing failed ({exc})") from None
    finally:
        shutil.rmtree(staging, ignore_errors=True)
        if aside is not None:
            shutil.rmtree(aside, ignore_errors=True)
    return target
