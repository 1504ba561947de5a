"""An exclusive, advisory lock on an output directory, held by one process at a time.

The lock is an operating-system lock (:mod:`rearimpact.file_locks`) on the hidden file
:data:`LOCK_FILE` in the directory, which records the holder (process id, host and start
time) so that a refused process can name it. The kernel drops the lock when its holder
dies, even by SIGKILL, so a stale file never blocks a later run; the file is removed when
the lock is released (on Windows, where an open file cannot be removed, it stays). No
result reader looks at dot-files.
"""

from __future__ import annotations

import os
import socket
import time
from collections.abc import Iterator
from contextlib import contextmanager, suppress
from pathlib import Path

from rearimpact.exceptions import RearImpactError
from rearimpact.file_locks import hold, release, try_lock

LOCK_FILE = ".rearimpact.lock"


class DirectoryLocked(RearImpactError):
    """Another process holds the lock of the directory."""


NO_FOLLOW = getattr(os, "O_NOFOLLOW", 0)
"""Open flag refusing a symbolic link (the lock file is written: a link could point at
any file of the user, or of the system when run as root)."""


def _open_locked(path: Path, what: str) -> int:
    """Open and lock ``path``, retrying if the holder removed it in between; return its fd.

    Raises:
        RearImpactError: ``path`` is a symbolic link or not a regular file.
    """
    while True:
        if path.is_symlink() or (path.exists() and not path.is_file()):
            raise RearImpactError(
                f"--out {path.parent}: {path.name} is not the lock file "
                "rearimpact makes (a link or not a regular file), so it is "
                "never written; allowed: a directory without it (remove it)"
            )
        fd = os.open(path, os.O_RDWR | os.O_CREAT | NO_FOLLOW, 0o644)
        if not try_lock(fd):
            with os.fdopen(fd, encoding="utf-8", errors="replace") as handle:
                holder = " ".join(handle.read().split()) or "a process that is starting"
            raise DirectoryLocked(
                f"{path.parent}: in use by another {what} ({holder}); "
                f"allowed: wait for it to end, or another --out"
            )
        try:
            same = os.path.samestat(os.fstat(fd), os.stat(path))
        except FileNotFoundError:
            same = False
        if same:
            return fd
        os.close(fd)


@contextmanager
def locked(directory: Path, what: str = "sweep") -> Iterator[Path]:
    """Create ``directory`` if needed and hold its lock for the ``with`` block.

    Args:
        directory: the output directory.
        what: the kind of run, for the refusal message.

    Raises:
        DirectoryLocked: another process holds the lock; the message names it.
        RearImpactError: the directory cannot be created or written.
    """
    directory = Path(directory)
    path = directory / LOCK_FILE
    try:
        directory.mkdir(parents=True, exist_ok=True)
        fd = _open_locked(path, what)
    except (DirectoryLocked, RearImpactError):
        raise
    except OSError as exc:
        raise RearImpactError(
            f"--out {directory}: cannot use it as an output directory "
            f"({exc.strerror or exc}); allowed: a writable directory "
            "path"
        ) from None
    hold(fd)
    try:
        os.ftruncate(fd, 0)
        stamp = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
        os.write(fd, f"pid {os.getpid()} on {socket.gethostname()} since {stamp}\n".encode())
        yield directory
    finally:
        with suppress(OSError):
            path.unlink()
        release(fd)
