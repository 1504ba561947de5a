"""Advisory, non-blocking file locks that a process holds until it ends, and not its children.

The lock is an operating-system lock (``flock`` on POSIX, ``msvcrt.locking`` on Windows),
so the kernel drops it when its holder dies, even by SIGKILL. A forked child (a pool
worker) closes its copies of the descriptors held here at once, so that it cannot keep
the lock of a dead parent.
"""

from __future__ import annotations

import os
from contextlib import suppress

try:
    import fcntl

    def try_lock(fd: int) -> bool:
        """Lock the open file ``fd`` if no process holds it; return whether it is now held."""
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            return False
        return True

except ImportError:  # Windows
    import msvcrt

    def try_lock(fd: int) -> bool:
        """Lock the open file ``fd`` if no process holds it; return whether it is now held."""
        try:
            msvcrt.locking(fd, msvcrt.LK_NBLCK, 1)
        except OSError:
            return False
        return True


_held: set[int] = set()
"""File descriptors of the locks this process holds."""


def hold(fd: int) -> None:
    """Count ``fd`` among this process's locks, closed in every forked child."""
    _held.add(fd)


def release(fd: int) -> None:
    """Close ``fd``, which drops its lock, and stop counting it."""
    _held.discard(fd)
    os.close(fd)


def _close_inherited() -> None:
    for fd in _held:
        with suppress(OSError):
            os.close(fd)
    _held.clear()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_close_inherited)
