"""Helpers for tests that watch processes: children, liveness, waiting."""

import os
import signal
import time
from pathlib import Path


def wait_for(condition, timeout: float, what: str) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f"{what}: not within {timeout} s")
        time.sleep(0.05)


def children(pid: int) -> set[int]:
    """Living processes whose parent is ``pid`` (from /proc)."""
    found = set()
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except (OSError, IndexError):
            continue
        if int(fields[1]) == pid and fields[0] != "Z":
            found.add(int(stat.parent.name))
    return found


def alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def expect_workers_to_exit(workers: set[int]) -> None:
    """Wait until ``workers`` are gone (10 s), killing any left so no test leaks them.

    10 s: pool workers poll their parent every 0.2 s, but a busy machine may slow them.
    """
    try:
        wait_for(lambda: not any(map(alive, workers)), 10, f"workers {workers} to exit")
    finally:
        for pid in filter(alive, workers):
            os.kill(pid, signal.SIGKILL)
