"""Where a sweep runs its cases: a local process pool or a Dask distributed cluster.

Both are :class:`concurrent.futures.Executor` objects, so the sweep takes one path for both:
:func:`local_executor` (its workers end when the sweep process dies,
:mod:`rearimpact.studies.pool`) and :func:`dask_executor` (needs the optional
``distributed`` package; a cluster that has had no worker for :data:`LOST_WORKER_GRACE`
ends the sweep with an error). :func:`executor_for` picks one from the command's options.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from concurrent.futures import Executor, Future, ProcessPoolExecutor
from contextlib import contextmanager

from rearimpact.exceptions import RearImpactError
from rearimpact.studies.pool import process_pool

SCHEDULER_SCHEMES = ("tcp", "tls")
"""Protocols ``--scheduler`` takes (tls with Dask's TLS configuration)."""
LOST_WORKER_GRACE = 30.0
"""How long a Dask cluster may have no worker before the sweep gives up [s] (a nanny
restarts a dead worker within a few seconds)."""


def abandon(executor: Executor) -> None:
    """Stop waiting for an executor's hung work.

    A local pool's workers are killed (its shutdown would wait for them forever); a Dask
    cluster's futures are cancelled by the caller and its workers are the cluster's.
    """
    if isinstance(executor, ProcessPoolExecutor):
        for process in list((getattr(executor, "_processes", None) or {}).values()):
            process.kill()


def parallel_cases(executor: Executor) -> int:
    """How many cases ``executor`` runs at once: a pool's workers, a Dask cluster's."""
    if isinstance(executor, DaskExecutor):
        try:
            return max(len(executor.client.scheduler_info()["workers"]), 1)
        except (OSError, TimeoutError):
            return 1
    return max(int(getattr(executor, "_max_workers", 1) or 1), 1)


def local_executor(workers: int | None = None) -> ProcessPoolExecutor:
    """A process pool of ``workers`` processes (default: the number of CPUs).

    Its workers end when the sweep process dies (:func:`rearimpact.studies.pool.process_pool`).
    """
    return process_pool(workers)


class DaskExecutor(Executor):
    """A Dask client's ``concurrent.futures`` executor that notices a cluster with no worker.

    Args:
        client: a connected ``distributed.Client``.
    """

    def __init__(self, client) -> None:
        self.client = client
        self.executor = client.get_executor(pure=False)
        self.without_workers_since: float | None = None

    def submit(self, fn, /, *args, **kwargs) -> Future:
        """Run ``fn(*args, **kwargs)`` on the cluster."""
        return self.executor.submit(fn, *args, **kwargs)

    def check(self) -> None:
        """Raise once the cluster has had no worker for :data:`LOST_WORKER_GRACE`.

        Raises:
            RearImpactError: no worker for that long, or the scheduler is unreachable.
        """
        try:
            workers = len(self.client.scheduler_info()["workers"])
        except (OSError, TimeoutError) as exc:
            raise RearImpactError(
                f"lost the Dask scheduler {self.client.scheduler.address}: {exc}"
            ) from None
        now = time.monotonic()
        if workers:
            self.without_workers_since = None
            return
        if self.without_workers_since is None:
            self.without_workers_since = now
        if now - self.without_workers_since >= LOST_WORKER_GRACE:
            raise RearImpactError(
                f"the Dask cluster at {self.client.scheduler.address} has "
                f"had no worker for {LOST_WORKER_GRACE:g} s (its workers "
                "died or left); start workers on it"
            )


def check_scheduler_address(address: str) -> None:
    """Raise unless ``address`` is a Dask scheduler address such as ``tcp://host:8786``.

    Raises:
        RearImpactError: ``distributed`` is not installed, or the address is malformed.
    """
    try:
        from distributed.comm import get_address_host_port
    except ImportError:
        raise RearImpactError(
            "--scheduler needs the optional 'distributed' package: pip install 'rearimpact[dask]'"
        ) from None
    scheme = address.split("://", 1)[0] if "://" in address else "tcp"
    if scheme not in SCHEDULER_SCHEMES:
        raise RearImpactError(
            f"--scheduler {address!r}: the protocol {scheme}:// is not "
            f"supported; allowed: {', '.join(SCHEDULER_SCHEMES)}, e.g. "
            "tcp://127.0.0.1:8786 or tls://host:8786"
        )
    try:
        get_address_host_port(address)
    except ValueError as exc:
        raise RearImpactError(
            f"--scheduler {address!r}: {exc}; allowed: an address such as "
            "tcp://127.0.0.1:8786 or tcp://[::1]:8786"
        ) from None
    if scheme == "tls":
        _check_tls(address)


def _check_tls(address: str) -> None:
    """Raise unless Dask's configuration gives a TLS client its certificates.

    Raises:
        RearImpactError: no ``distributed.comm.tls`` client configuration, or one that
            cannot be read (naming Dask's complaint).
    """
    from distributed import Security

    try:
        context = Security().get_connection_args("client")["ssl_context"]
    except (OSError, ValueError, TypeError) as exc:
        raise RearImpactError(
            f"--scheduler {address!r}: the Dask TLS configuration cannot be "
            f"used ({' '.join(str(exc).split())}); allowed: valid "
            "distributed.comm.tls settings"
        ) from None
    if context is None:
        raise RearImpactError(
            f"--scheduler {address!r}: a tls:// scheduler needs the client's certificates, "
            "and Dask's configuration names none; allowed: set distributed.comm.tls.ca-file, "
            "distributed.comm.tls.client.cert and .key (a Dask YAML file or "
            "DASK_DISTRIBUTED__COMM__TLS__CA_FILE and the like), or a tcp:// address"
        )


@contextmanager
def dask_executor(address: str) -> Iterator[DaskExecutor]:
    """Connect to a running Dask scheduler; yield its executor.

    Args:
        address: the scheduler, e.g. ``tcp://127.0.0.1:8786``.

    Raises:
        RearImpactError: ``distributed`` is not installed, the address is malformed or
            the scheduler is unreachable.
    """
    check_scheduler_address(address)
    from distributed import Client

    try:
        client = Client(address, timeout="10s")
    except (OSError, TimeoutError, TypeError, ValueError) as exc:
        raise RearImpactError(
            f"cannot reach the Dask scheduler at {address}: {' '.join(str(exc).split())}"
        ) from None
    try:
        yield DaskExecutor(client)
    finally:
        client.close()


def executor_for(scheduler: str | None, workers: int | None):
    """The executor context of ``--scheduler`` (Dask) if given, else of ``--workers``.

    An empty ``--scheduler ''`` (an unset shell variable) is an address to check, not
    the local pool: :func:`check_scheduler_address` refuses it.
    """
    return dask_executor(scheduler) if scheduler is not None else local_executor(workers)
