"""The Dask backend of ``gearcad sweep`` and ``gearcad tolerance``.

Without a scheduler address gearcad starts a local cluster: one worker
process per core, one thread each, every socket on the loopback
(``127.0.0.1``) and no dashboard, so nothing listens on the network. With
``--scheduler tcp://HOST:PORT`` (or ``DASK_SCHEDULER_ADDRESS``) it uses an
existing cluster unchanged.

Security: a Dask scheduler runs whatever its clients send, and its workers
run it. A plain ``tcp://`` address that is not on the loopback is
unauthenticated and unencrypted, so gearcad warns. For a shared cluster use
``tls://HOST:PORT`` with certificate files (Dask's
:class:`distributed.Security`): the CA that signed the scheduler's and the
workers' certificates, and this client's certificate and key; without the
files gearcad uses the ``distributed.comm.tls`` settings of the Dask
configuration.

Work goes out in batches of points (one Dask task each) so that the task
overhead stays a small fraction of the work; results come back as the tasks
finish, in any order, and the caller keys them by point id. A task whose
worker dies is re-run by Dask on another worker; since a batch's result is
taken once, from its future, no row is lost or counted twice.
"""

from __future__ import annotations

import importlib
import ipaddress
import logging
import os
import socket
import uuid
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any
from urllib.parse import urlsplit

import dask
from distributed import Client, LocalCluster, Security, as_completed

from gearcad import __version__
from gearcad.errors import DesignError

__all__ = ["ClusterOptions", "dask_client", "local_worker_count", "run_tasks", "scheduler_address", "warm_up",
           "worker_count"]

ENV_ADDRESS = "DASK_SCHEDULER_ADDRESS"
LOOPBACK = "127.0.0.1"
# The local workers' environment, set before they start (Dask's distributed.nanny.pre-spawn-environ): numpy
# single-threaded, one process per core. Dask's default also sets MALLOC_TRIM_THRESHOLD_=65536, which fixes
# glibc's mmap threshold at 128 KiB: every numpy temporary above it (the meshing analysis makes many of a few
# MB) is then a fresh mmap, faulted in page by page, and a 200/202 sweep point costs about 30 % more CPU
# (0.70 -> 0.92 s measured in one process). The local cluster leaves glibc's defaults.
WORKER_ENVIRONMENT = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


@dataclass(frozen=True)
class ClusterOptions:
    """Where the work runs.

    Args:
        scheduler: ``tcp://HOST:PORT`` or ``tls://HOST:PORT``; None: ``DASK_SCHEDULER_ADDRESS``, else a local cluster.
        workers: local cluster only: worker processes (default: one per core).
        tls_ca_file, tls_cert, tls_key: certificate files for a ``tls://`` scheduler.
        timeout: seconds to wait for the scheduler before giving up.
    """

    scheduler: str | None = None
    workers: int | None = None
    tls_ca_file: str | None = None
    tls_cert: str | None = None
    tls_key: str | None = None
    timeout: float = 10.0


def local_worker_count() -> int:
    """Cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def scheduler_address(options: ClusterOptions) -> str | None:
    """The scheduler to use: the option, else ``DASK_SCHEDULER_ADDRESS``, else None (a local cluster)."""
    return options.scheduler or os.environ.get(ENV_ADDRESS) or None


def _is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        try:
            return all(ipaddress.ip_address(a[4][0]).is_loopback for a in socket.getaddrinfo(host, None))
        except (socket.gaierror, ValueError):
            return False


def check_address(address: str) -> str | None:
    """Validate a scheduler address; returns a warning for an unauthenticated remote one.

    Raises:
        DesignError: not ``tcp://HOST:PORT`` or ``tls://HOST:PORT``.
    """
    parts = urlsplit(address)
    if parts.scheme not in ("tcp", "tls") or not parts.hostname:
        raise DesignError("--scheduler", f"must be tcp://HOST:PORT or tls://HOST:PORT, got {address!r}")
    try:
        port = parts.port
    except ValueError:
        port = None
    if port is None:
        raise DesignError("--scheduler", f"needs a port, e.g. tcp://{parts.hostname}:8786, got {address!r}")
    if parts.scheme == "tcp" and not _is_loopback(parts.hostname):
        return (f"the connection to {address} is unauthenticated and unencrypted: anyone who can reach that "
                "scheduler can run code on its workers (use tls:// with certificates on a shared network)")
    return None


def _security(options: ClusterOptions, address: str) -> Security | None:
    files = (options.tls_ca_file, options.tls_cert, options.tls_key)
    if not address.startswith("tls://"):
        if any(files):
            raise DesignError("--tls-ca-file", "certificate files need a tls:// scheduler address")
        return None
    if not any(files):
        return None  # the Dask configuration's distributed.comm.tls settings
    for flag, path in zip(("--tls-ca-file", "--tls-cert", "--tls-key"), files, strict=True):
        if not path:
            raise DesignError(flag, "tls:// with certificate files needs all three: --tls-ca-file, --tls-cert, "
                                    "--tls-key")
        if not os.path.isfile(path):
            raise DesignError(flag, f"no such file: {path}")
    return Security(tls_ca_file=options.tls_ca_file, tls_client_cert=options.tls_cert, tls_client_key=options.tls_key,
                    require_encryption=True)


@contextmanager
def dask_client(options: ClusterOptions, warn: Callable[[str], None] = lambda m: None) -> Iterator[Client]:
    """A connected Dask client: the given scheduler's, or a local loopback-only cluster's (closed on exit).

    Raises:
        DesignError: a bad address or certificate option, or a scheduler not reachable within the timeout.
    """
    address = scheduler_address(options)
    if address is None:
        n = options.workers or local_worker_count()
        if n < 1:
            raise DesignError("--workers", f"must be at least 1, got {n}")
        # one single-threaded process per core; no dashboard; scheduler, nannies, workers and the scheduler's
        # HTTP (health) endpoint on the loopback only; the workers' environment without MALLOC_TRIM_THRESHOLD_
        with dask.config.set({"distributed.nanny.pre-spawn-environ": WORKER_ENVIRONMENT}), \
                LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host=LOOPBACK, protocol="tcp://",
                             dashboard_address=None, silence_logs=logging.CRITICAL,
                             scheduler_kwargs={"dashboard": False, "dashboard_address": f"{LOOPBACK}:0"},
                             env=WORKER_ENVIRONMENT) as cluster, \
                Client(cluster, set_as_default=False) as client:
            yield client
        return
    if options.workers is not None:
        raise DesignError("--workers", "sets the size of the local cluster; an existing scheduler has its own workers")
    warning = check_address(address)
    if warning:
        warn(warning)
    security = _security(options, address)
    try:
        client = Client(address, timeout=f"{options.timeout}s", security=security, set_as_default=False)
    except (OSError, TimeoutError) as exc:
        raise DesignError("--scheduler", f"cannot reach the Dask scheduler at {address} within {options.timeout:g} s "
                                         f"({type(exc).__name__}: {exc})") from None
    try:
        yield client
    finally:
        client.close()


def _gearcad_version(module: str) -> str:
    importlib.import_module(module)
    return __version__


def warm_up(client: Client, module: str, warn: Callable[[str], None] = lambda m: None) -> None:
    """Import ``module`` on every worker now (the first tasks' timings then hold no import time); warn about
    workers whose gearcad version is not this one's (their results could differ)."""
    versions = client.run(_gearcad_version, module)
    other = sorted({v for v in versions.values() if v != __version__})
    if other:
        warn(f"workers run gearcad {', '.join(other)}, this client {__version__}: install the same version on them")


def worker_count(client: Client) -> int:
    """Workers the scheduler knows now (at least 1)."""
    return max(1, len(client.scheduler_info().get("workers", {})))


def run_tasks(client: Client, fn: Callable[..., Any], args: Sequence[tuple[Any, ...]], name: str,
              on_result: Callable[[Any], None]) -> None:
    """Run ``fn(*a)`` for every ``a`` on the cluster; ``on_result`` gets each return value as its task finishes.

    Tasks are impure (``pure=False``) with unique keys, so Dask never merges two of them; one failing with an
    exception stops the run with that exception (points themselves never raise, see
    :func:`gearcad.explore.evaluate.evaluate_point`).
    """
    token = uuid.uuid4().hex[:12]  # two runs on one shared scheduler never share a key
    futures = [client.submit(fn, *a, key=f"gearcad-{name}-{token}-{i}", pure=False, retries=2)
               for i, a in enumerate(args)]
    try:
        for future in as_completed(futures, loop=client.loop):
            on_result(future.result())
    finally:
        client.cancel(futures)
