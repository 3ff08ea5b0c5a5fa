"""The one way rolecast gets a Dask cluster: a LocalCluster of this machine, or a running one.

`rolecast map` (compiler.reach.map_build) and `rolecast layout` (compiler.layout) hand their work
to `dask.distributed` and read the answers back through the same `Client` in both cases, so a
build on a laptop and on a cluster of many machines run the same code. A local cluster has one
worker process per core with one thread each: the IK is pure Python around C++ that holds the
GIL, so threads would share one core. Workers of a remote cluster need rolecast installed (the
tasks name its functions) and the files a task names (URDFs) at the same paths.
"""

from __future__ import annotations

import contextlib
import logging
import os
from collections.abc import Iterator
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from distributed import Client

CONNECT_TIMEOUT = "10s"
"""How long a `--scheduler` address may take to answer before it is an error."""


class ClusterError(Exception):
    """A scheduler that cannot be reached or a cluster that cannot start, in words."""


def local_workers(workers: int | None = None) -> int:
    return workers or os.cpu_count() or 1


@contextlib.contextmanager
def dask_client(scheduler: str | None = None, workers: int | None = None) -> Iterator[Client]:
    """A Client of the cluster at `scheduler` (tcp://HOST:PORT), else of a new LocalCluster
    with `workers` processes (default: one per core), closed (and the local one stopped) on
    exit, also when the body raises."""
    import dask
    from distributed import Client, LocalCluster

    # Quiet: a worker's routine log lines would tear the progress bar apart.
    for name in ("distributed", "distributed.nanny", "distributed.scheduler",
                 "distributed.worker", "distributed.core", "distributed.http"):
        logging.getLogger(name).setLevel(logging.ERROR)
    with dask.config.set({"distributed.worker.daemon": True,
                          "distributed.worker.profile.enabled": False,
                          "distributed.admin.tick.interval": "500ms",
                          "distributed.admin.system-monitor.interval": "2s",
                          "distributed.admin.tick.limit": "30s"}):
        if scheduler is not None:
            try:
                client = Client(scheduler, timeout=CONNECT_TIMEOUT)
            except (OSError, TimeoutError, ValueError) as error:  # ValueError: no address
                raise ClusterError(f"cannot reach the Dask scheduler at {scheduler}: "
                                   f"{error}") from None
            with client:
                yield client
            return
        try:
            cluster = LocalCluster(n_workers=local_workers(workers), threads_per_worker=1,
                                   # The scheduler serves its health routes over HTTP even
                                   # without a dashboard: on a free port, not 8787, so two
                                   # builds on one machine never compete for it.
                                   processes=True, dashboard_address="127.0.0.1:0",
                                   silence_logs=logging.ERROR)
        except (OSError, TimeoutError) as error:
            raise ClusterError(f"cannot start a local Dask cluster: {error}") from None
        with cluster, Client(cluster) as client:
            yield client


def describe(client: Client) -> str:
    """`2 workers at tcp://127.0.0.1:PORT` for messages."""
    count = len(client.nthreads())
    address = client.scheduler.address if client.scheduler is not None else "?"
    return f"{count} worker{'s' if count != 1 else ''} at {address}"
