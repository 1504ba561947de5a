"""Where commands write: checked before the long work, filled atomically, never destructive.

The rule every command that writes follows, kept here in one place:

- **It replaces only what it can prove it wrote.** Each folder rearimpact writes into
  holds a hidden manifest, :data:`MANIFEST` (text, one name a line), listing the names
  rearimpact wrote there. A result directory or an ISO-MME export is replaced whole only
  when every entry it holds is listed in its manifest (:func:`check_target`,
  :func:`replace_directory`); a single file is overwritten only when its folder's manifest
  lists it
  (:func:`check_file`, :func:`write_file`). A name is listed once its content is
  complete in staging and before it is renamed into place.
- **It never deletes a file it did not write**: a folder holding anything else (a file
  named like a result but not listed, a user's notes, a sub-folder) is refused with one
  line naming what is in the way.
- **It refuses an output that is one of its inputs, lies inside one, or (for a folder
  replaced whole) contains one** (:func:`check_not_input`): ``view RES --html
  RES/result.npz``, ``scale --from occ.urdf -o occ.urdf`` and ``run s.toml --out .`` beside
  ``s.toml`` are refused.
- **Nothing partial is left where a reader looks.** A folder or file is written into a
  staging folder beside its target (``.rearimpact-<name>-<hex>``, same file system) and
  renamed onto it when complete. The staging folder's owner holds an OS lock
  (:mod:`rearimpact.file_locks`) on a sibling file ``<staging>.owner`` for its whole
  life; the kernel drops it when the owner dies, even by SIGKILL, so a later write into
  the same folder removes the staging folders whose owner is gone
  (:func:`remove_stale_staging`) and only those: one whose owner still holds the lock is
  left alone (on Windows as well, where the lock is ``msvcrt``'s). Versions before the
  owner file left staging folders without one; such a folder is removed only when its
  name is exactly this module's pattern (``.rearimpact-<tag>-<8 hex digits>``, a real
  folder) and nothing in it has changed for :data:`ORPHAN_AGE` (a save lasts seconds, so
  such a folder is a killed run's, not a live one's).

Checks raise :class:`~rearimpact.exceptions.OutputError` (one line: the option, the path,
what is wrong, what is allowed) before anything is simulated or written.
"""

from __future__ import annotations

import os
import re
import secrets
import shutil
import socket
import stat
import tempfile
import time
from collections.abc import Callable, Iterable
from contextlib import contextmanager, suppress
from pathlib import Path

from rearimpact.exceptions import OutputError
from rearimpact.file_locks import hold, release, try_lock

STAGING_PREFIX = ".rearimpact-"
MANIFEST = ".rearimpact-written"
"""The hidden file listing what rearimpact wrote in its folder, one name a line, after
:data:`MANIFEST_HEADER`; names are only ever appended."""
MANIFEST_HEADER = "# rearimpact-written/1"
OWNER_SUFFIX = ".owner"
ORPHAN_AGE = 24 * 3600.0
"""How long a staging folder without an owner file (made by a version before the owner
lock) must have been left untouched before it is removed as a killed run's [s]."""
ORPHAN_NAME = re.compile(r"\.rearimpact-.+-[0-9a-f]{8}")
"""The name of a staging folder (:func:`_staging`), the only kind removed without an owner."""
HIDDEN_OWN = (MANIFEST,)
"""Entries of a folder that belong to this module's bookkeeping, never to a user."""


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


def _creatable(
    path: Path,
    option: str,
    create: bool = True,
    shown: Path | None = None,
    allowed: str = "a directory or a path that can be created",
) -> None:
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
        raise OutputError(
            f"{option} {shown}: cannot write there ({exc.strerror or exc}); "
            "allowed: a writable location"
        ) from None


def _inside(path: Path, folder: Path) -> bool:
    return path == folder or folder in path.parents


def check_not_input(
    target: str | Path, inputs: Iterable[str | Path], option: str, whole_directory: bool = False
) -> None:
    """Refuse ``target`` if it is an input, lies inside an input folder, or contains one.

    Args:
        target: the file or folder to write.
        inputs: the files and folders the command reads.
        option: how the message names the target.
        whole_directory: ``target`` is a folder replaced whole, so an input inside it
            would be removed: refuse that too.

    Raises:
        OutputError: naming the input.
    """
    target = Path(target).resolve()
    for given in inputs:
        source = Path(given).resolve()
        if target == source:
            what = "is the input"
        elif _inside(target, source):
            what = "lies inside the input"
        elif whole_directory and _inside(source, target):
            what = "contains the input"
        else:
            continue
        raise OutputError(
            f"{option} {target}: {what} {source}; allowed: an output path "
            "that is none of the command's inputs and holds none of them"
        )


_read_manifests: dict[Path, tuple[tuple[int, int, int], frozenset[str]]] = {}
"""Manifests read by this process, by path, with the (inode, size, mtime) they had: a
folder written thousands of times (a sweep's ``curves/``) is not read again each time."""


NO_FOLLOW = getattr(os, "O_NOFOLLOW", 0)
"""Open flag refusing a symbolic link: the manifest and owner files are only ever this
module's regular files (a link could point at any file, the system's when run as root)."""


def _stamp(path: Path) -> tuple[int, int, int] | None:
    """The (inode, size, mtime) of the regular file ``path``; None if absent or a link."""
    try:
        st = os.lstat(path)
    except OSError:
        return None
    if not stat.S_ISREG(st.st_mode):
        return None
    return st.st_ino, st.st_size, st.st_mtime_ns


def _listed(folder: Path) -> frozenset[str]:
    """The names the manifest of ``folder`` lists (none if it is absent or not one)."""
    path = folder / MANIFEST
    stamp = _stamp(path)
    if stamp is None:
        return frozenset()
    known = _read_manifests.get(path)
    if known is not None and known[0] == stamp:
        return known[1]
    try:
        fd = os.open(path, os.O_RDONLY | NO_FOLLOW)
        with os.fdopen(fd, encoding="utf-8") as handle:
            lines = handle.read().split("\n")
    except (OSError, ValueError):
        return frozenset()
    names = (
        frozenset(line for line in lines[1:] if line)
        if lines[0].startswith(MANIFEST_HEADER)
        else frozenset()
    )
    _read_manifests[path] = (stamp, names)
    return names


def _foreign(folder: Path) -> list[str]:
    """Entries of ``folder`` that its manifest does not prove rearimpact wrote."""
    listed = _listed(folder)
    return sorted(
        entry.name
        for entry in folder.iterdir()
        if entry.name not in listed and entry.name not in HIDDEN_OWN and not _is_staging(entry)
    )


def _is_staging(entry: Path) -> bool:
    """True for this module's staging folders and owner files (never a user's entry)."""
    name = entry.name
    if not name.startswith(STAGING_PREFIX) or name == MANIFEST:
        return False
    owner = entry if name.endswith(OWNER_SUFFIX) else entry.with_name(name + OWNER_SUFFIX)
    return owner.is_file()


def _not_ours(option: str, path: Path, names: list[str], allowed: str) -> OutputError:
    shown = ", ".join(names[:3]) + (f" and {len(names) - 3} more" if len(names) > 3 else "")
    return OutputError(
        f"{option} {path}: holds {shown}, not written by rearimpact (so it "
        f"is never replaced or removed); allowed: {allowed}"
    )


def check_directory(
    path: str | Path, option: str = "--out", inputs: Iterable[str | Path] = ()
) -> Path:
    """Check, creating nothing, that ``path`` is or can become a writable directory.

    Files written into it later go through :func:`write_file`.

    Raises:
        OutputError: naming ``option``, the path and what is allowed; or ``path`` is or
            lies inside one of ``inputs``.
    """
    path = Path(path).absolute()
    _creatable(path, option, create=False)
    check_not_input(path, inputs, option)
    return path


def check_file(
    path: str | Path, option: str, inputs: Iterable[str | Path] = (), replace: bool = False
) -> Path:
    """Check that :func:`write_file` may write ``path`` (its folder is created if needed).

    An existing file may be overwritten only if its folder's manifest lists it (or with
    ``replace``, which the caller sets from an explicit user option).

    Raises:
        OutputError: ``path`` is a directory, lies under a file, is not writable, is an
            existing file rearimpact did not write, or is (inside) one of ``inputs``.
    """
    path = Path(path).absolute()
    if path.is_dir():
        raise OutputError(f"{option} {path}: is a directory; allowed: a file name")
    check_not_input(path, inputs, option)
    _creatable(path.parent, option, shown=path, allowed="a file name in a directory")
    if path.exists() or path.is_symlink():
        if not replace and path.name not in _listed(path.parent):
            raise OutputError(
                f"{option} {path}: is an existing file not written by "
                "rearimpact (it is never overwritten); allowed: a new file "
                "name, or one rearimpact wrote"
            )
        if not os.access(path, os.W_OK):
            raise OutputError(f"{option} {path}: the file is read-only; allowed: a writable file")
    return path


def check_files(
    folder: str | Path,
    names: Iterable[str],
    option: str = "--out",
    inputs: Iterable[str | Path] = (),
    replace: bool = False,
) -> Path:
    """Check before the long work that :func:`write_file` may write ``names`` in ``folder``.

    Returns:
        ``folder``, absolute (not created).

    Raises:
        OutputError: as :func:`check_directory` for ``folder``, then as :func:`check_file`
            for the first name that may not be written.
    """
    inputs = tuple(inputs)
    folder = check_directory(folder, option, inputs)
    if folder.is_dir():
        for name in names:
            check_file(folder / name, option, inputs, replace)
    return folder


def output_file(path: str | Path, option: str, inputs: Iterable[str | Path] = ()) -> Path:
    """Check a single output file given on the command line; see :func:`check_file`."""
    return check_file(path, option, inputs)


def claim(folder: Path, names: Iterable[str]) -> None:
    """Append to the manifest of ``folder`` (created if needed) the ``names`` it lacks.

    Appends are single small ``O_APPEND`` writes, so processes claiming names in one
    folder at once do not lose each other's lines.

    Raises:
        OutputError: a name holds a line break (it could not be listed).
    """
    listed = _listed(folder)
    new = sorted(set(names) - listed)
    if not new:
        return
    bad = [n for n in new if "\n" in n or "\r" in n]
    if bad:
        raise OutputError(
            f"{folder / bad[0]!s}: a file name with a line break; allowed: a name on one line"
        )
    path = folder / MANIFEST
    read = _read_manifests.get(path)
    data = ("" if listed else MANIFEST_HEADER + "\n") + "".join(n + "\n" for n in new)
    try:
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_APPEND | NO_FOLLOW, 0o644)
    except OSError as exc:
        raise OutputError(
            f"{path}: cannot record what rearimpact wrote here "
            f"({exc.strerror or exc}; a link or not a file is never written "
            "to); allowed: a folder without it (remove it)"
        ) from None
    try:
        size = os.fstat(fd).st_size
        if size and not listed:
            data = data.removeprefix(MANIFEST_HEADER + "\n")
        os.write(fd, data.encode("utf-8"))
        os.fsync(fd)
    finally:
        os.close(fd)
    stamp = _stamp(path)
    unchanged = (read[0][1] if read else 0) == size  # nobody appended since it was read
    if stamp is not None and unchanged and stamp[1] == size + len(data.encode("utf-8")):
        _read_manifests[path] = (stamp, listed | frozenset(new))


def write_file(
    path: str | Path,
    write: Callable[[Path], object],
    option: str = "output",
    inputs: Iterable[str | Path] = (),
    replace: bool = False,
    clean_staging: bool = True,
) -> Path:
    """Write one file through a staging folder and rename it onto ``path``.

    Args:
        path: the file to produce.
        write: called with the staging path (same name as ``path``); writes the file. An
            exception it raises leaves ``path`` as it was and nothing else behind.
        option: how messages name the file.
        inputs: the command's inputs (:func:`check_not_input`).
        replace: overwrite an existing file even if rearimpact did not write it (only
            from an explicit user option, such as ``calibrate --replace-shipped``).
        clean_staging: first remove the folder's staging folders of dead processes
            (:func:`remove_stale_staging`); a caller writing thousands of files into one
            folder does that once itself.

    Returns:
        ``path``, absolute.

    Raises:
        OutputError: as :func:`check_file`; or writing failed (``path`` is then as it was).
    """
    path = check_file(path, option, inputs, replace)
    if clean_staging:
        remove_stale_staging(path.parent)
    with _staging(path.parent, path.name) as staging:
        try:
            write(staging / path.name)
            claim(path.parent, [path.name])
            os.replace(staging / path.name, path)
        except OSError as exc:
            raise OutputError(f"{option} {path}: writing failed ({exc})") from None
    return path


def write_text(
    path: str | Path,
    text: str,
    option: str = "output",
    inputs: Iterable[str | Path] = (),
    replace: bool = False,
) -> Path:
    """Write UTF-8 ``text`` to ``path`` by :func:`write_file`."""
    return write_file(path, lambda p: p.write_text(text, encoding="utf-8"), option, inputs, replace)


def check_target(
    target: str | Path,
    option: str,
    allowed: str,
    inputs: Iterable[str | Path] = (),
) -> Path:
    """Check that :func:`replace_directory` may produce ``target``; return it absolute.

    An existing ``target`` may be replaced when it is empty or when every entry in it is
    listed in its manifest (a folder rearimpact wrote whole and nobody added to since).

    Args:
        target: the directory to produce.
        option: how messages name the target (``--out``, ``--iso-mme``).
        allowed: what messages say is allowed.
        inputs: the command's inputs; ``target`` may be none of them, lie in none and
            contain none.

    Raises:
        OutputError: ``target`` is a file, holds an entry rearimpact did not write, is or
            holds an input, or its folder is not writable.
    """
    target = Path(target).absolute()
    _refuse_file(target, option, target, allowed)
    check_not_input(target, inputs, option, whole_directory=True)
    if target.is_dir():
        foreign = _foreign(target)
        if foreign:
            raise _not_ours(option, target, foreign, allowed)
    _creatable(target.parent, option, shown=target, allowed=allowed)
    return target


def replace_directory(
    target: str | Path,
    write: Callable[[Path], object],
    option: str,
    allowed: str,
    inputs: Iterable[str | Path] = (),
    clean_staging: bool = True,
) -> Path:
    """Fill a staging sibling of ``target`` with ``write`` and rename it onto ``target``.

    The staging folder gets a manifest listing every entry ``write`` made; the older
    ``target`` is checked again (:func:`check_target`) just before it is moved aside and
    removed, so a file added to it during the run stops the replacement.

    Args:
        target: the directory to produce.
        write: called with the staging directory; it writes every file of the target.
        option: as for :func:`check_target`, which runs first.
        allowed: as for :func:`check_target`.
        inputs: as for :func:`check_target`.
        clean_staging: as for :func:`write_file`, in ``target``'s folder.

    Returns:
        ``target``, absolute.

    Raises:
        OutputError: as :func:`check_target`; or writing or renaming failed (``target``
            is then as it was).
    """
    target = check_target(target, option, allowed, inputs)
    if clean_staging:
        remove_stale_staging(target.parent)
    with _staging(target.parent, target.name) as staging:
        try:
            write(staging)
            claim(staging, [p.name for p in staging.iterdir() if p.name != MANIFEST])
            if target.exists():
                check_target(target, option, allowed, inputs)
                with _staging(target.parent, "old") as aside:
                    os.replace(target, aside / "old")
                    try:
                        os.replace(staging, target)
                    except OSError:
                        os.replace(aside / "old", target)
                        raise
            else:
                os.replace(staging, target)
        except OSError as exc:
            raise OutputError(f"{option} {target}: writing failed ({exc})") from None
    return target


@contextmanager
def _staging(parent: Path, tag: str):
    """Make a staging folder in ``parent`` owned (locked) by this process; remove it after.

    The owner file ``<staging>.owner`` is created and locked first, then the folder; on
    leaving, the folder (if still there) then the owner file are removed.
    """
    path = parent / f"{STAGING_PREFIX}{tag}-{secrets.token_hex(4)}"
    owner = path.with_name(path.name + OWNER_SUFFIX)
    fd = os.open(owner, os.O_RDWR | os.O_CREAT | os.O_EXCL, 0o644)
    hold(fd)
    try:
        try_lock(fd)
        os.write(fd, f"pid {os.getpid()} on {socket.gethostname()}\n".encode())
        path.mkdir()
        yield path
    finally:
        shutil.rmtree(path, ignore_errors=True)
        with suppress(OSError):
            owner.unlink()
        release(fd)


def remove_stale_staging(parent: str | Path) -> list[Path]:
    """Remove the staging folders in ``parent`` whose owning process has died.

    Only entries this module made are touched: a ``.rearimpact-*.owner`` file whose lock
    no process holds (its owner ended, even by SIGKILL), and the staging folder it names;
    and a staging folder of an older version (no owner file, the staging name pattern,
    nothing in it changed for :data:`ORPHAN_AGE`).

    Returns:
        The staging folders removed.
    """
    parent = Path(parent)
    try:
        entries = [p for p in parent.iterdir() if p.name.startswith(STAGING_PREFIX)]
    except OSError:
        return []
    owners = [
        p for p in entries if p.name.endswith(OWNER_SUFFIX) and p.is_file() and not p.is_symlink()
    ]
    return _remove_unlocked(owners) + _remove_orphans(entries)


def _remove_unlocked(owners: list[Path]) -> list[Path]:
    """Remove the owner files no process holds a lock on, and the folders they name."""
    removed: list[Path] = []
    for owner in owners:
        try:
            fd = os.open(owner, os.O_RDWR | NO_FOLLOW)
        except OSError:
            continue
        try:
            if not try_lock(fd):
                continue
            folder = owner.with_name(owner.name[: -len(OWNER_SUFFIX)])
            if folder.is_dir() and not folder.is_symlink():
                shutil.rmtree(folder, ignore_errors=True)
                removed.append(folder)
            with suppress(OSError):
                owner.unlink()
        finally:
            os.close(fd)
    return removed


def _remove_orphans(entries: list[Path], now: float | None = None) -> list[Path]:
    """Remove the staging folders without an owner file untouched for :data:`ORPHAN_AGE`."""
    now = time.time() if now is None else now
    removed = []
    for folder in entries:
        if (
            ORPHAN_NAME.fullmatch(folder.name)
            and folder.is_dir()
            and not folder.is_symlink()
            and not folder.with_name(folder.name + OWNER_SUFFIX).exists()
            and now - _last_change(folder) > ORPHAN_AGE
        ):
            shutil.rmtree(folder, ignore_errors=True)
            removed.append(folder)
    return removed


def _last_change(folder: Path) -> float:
    """The latest modification time of ``folder`` and of everything in it [s since epoch]."""
    latest = folder.lstat().st_mtime
    for root, dirs, files in os.walk(folder):
        for name in (*dirs, *files):
            with suppress(OSError):
                latest = max(latest, os.lstat(os.path.join(root, name)).st_mtime)
    return latest
