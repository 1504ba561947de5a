"""Process pools whose workers exit when the process that started them dies.

A :class:`~concurrent.futures.ProcessPoolExecutor` worker whose parent is killed (SIGKILL,
out of memory) is not told: it keeps taking the queued work, writing files, and then
blocks forever. The workers of :func:`process_pool` run a daemon thread that polls their
parent process id and ends the worker (``os._exit``) within :data:`POLL_INTERVAL` of the
parent's death, when the orphan is re-parented. Portable: it needs no signal or ``prctl``.
"""

from __future__ import annotations

import os
import threading
import time
from concurrent.futures import ProcessPoolExecutor

POLL_INTERVAL = 0.2
"""How often a worker checks its parent is alive [s]."""
ORPHAN_EXIT_STATUS = 70
"""Exit status of a worker that ended because its parent died."""


def _watch(parent: int) -> None:
    while os.getppid() == parent:
        time.sleep(POLL_INTERVAL)
    os._exit(ORPHAN_EXIT_STATUS)


def end_with(parent: int) -> None:
    """End this process (``os._exit``) once its parent ``parent`` is gone.

    Used as the pool workers' initializer and by the viewer's server
    (:mod:`rearimpact.io.meshcat_server`). The parent's pid is passed in rather than
    read with ``os.getppid()`` here: a parent that died before this process started would
    otherwise be mistaken for its new parent.
    """
    threading.Thread(target=_watch, args=(parent,), name="orphan-watchdog", daemon=True).start()


def process_pool(workers: int | None = None) -> ProcessPoolExecutor:
    """A pool of ``workers`` processes (default: the number of CPUs) that die with it."""
    return ProcessPoolExecutor(
        max_workers=workers or os.cpu_count(), initializer=end_with, initargs=(os.getpid(),)
    )
