"""Run by every worker process of rolecast's local Dask cluster as it starts (Dask's worker
preload, `distributed.worker.preload`).

A worker whose heartbeat is in flight while the cluster shuts down logs "Failed to communicate
with scheduler during heartbeat" with a traceback of 40 lines to the terminal: the scheduler
closed the worker's stream on purpose, at the end of `map` or `layout`, and the run had
succeeded. Under load this came in about one `layout` in a few hundred, and it broke the promise
that a command's warnings are one line each. This drops that one message in the worker
processes; every other worker log line stays, and a scheduler lost mid-run still fails the
command through its client.
"""

from __future__ import annotations

import logging

SHUTDOWN_HEARTBEAT = "Failed to communicate with scheduler during heartbeat"


class NoShutdownHeartbeat(logging.Filter):
    """Passes every record but a failed heartbeat's."""

    def filter(self, record: logging.LogRecord) -> bool:
        return not record.getMessage().startswith(SHUTDOWN_HEARTBEAT)


def dask_setup(worker: object) -> None:
    """Dask calls this in the worker process before the worker starts."""
    logger = logging.getLogger("distributed.worker")
    if not any(isinstance(f, NoShutdownHeartbeat) for f in logger.filters):
        logger.addFilter(NoShutdownHeartbeat())
