"""The one way rolecast gets a Dask cluster: a LocalCluster of this machine, or a running one.

`rolecast map` (compiler.reach.map_build) and `rolecast layout` (compiler.layout) hand their work
to `dask.distributed` and read the answers back through the same `Client` in both cases, so a
build on a laptop and on a cluster of many machines run the same code. A local cluster has one
worker process per core with one thread each: the IK is pure Python around C++ that holds the
GIL, so threads would share one core. Workers of a remote cluster need rolecast installed (the
tasks name its functions) and the files a task names (URDFs) at the same paths.

Who may use the cluster. Dask's protocol carries pickles both ways: whoever can talk to a
scheduler runs code on its workers, and a scheduler runs code in its clients. So:

- The local cluster speaks TLS with mutual authentication (Dask's `Security.temporary()`): a
  certificate and key made afresh for each run, held in this process's memory and handed to
  the worker processes through the pipe that starts them (never a file, an argument or an
  environment variable), so only this run's own processes can connect; another user of the
  machine who finds the port gets no further than the TLS handshake. Dask's own mechanism,
  rather than a Unix socket's permissions (Dask has no Unix-socket transport) or a password
  (it has none).
- A `--scheduler` address is code rolecast runs. `tls://HOST:PORT` is taken with the user's own
  CA, certificate and key (`--tls-ca-file`, `--tls-cert`, `--tls-key`, else Dask's config
  `distributed.comm.tls.*`): the scheduler must hold a certificate that CA signed. Plain
  `tcp://` authenticates nobody and is refused unless the user says `--insecure-scheduler`.
- Before Dask's client connects, rolecast reads the scheduler's first message itself, bounded
  in time and size (compiler.base.cluster_probe): Dask applies its connect timeout only up to
  the TCP connection and reads any frame length it is told. The client's own start is bounded
  by the same timeout.
"""

from __future__ import annotations

import contextlib
import logging
import os
import re
import ssl
from collections.abc import Iterator
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from compiler.base.cluster_probe import ProbeError, probe
from compiler.base.safe_read import PEM_LIMIT, ReadError, read_text

if TYPE_CHECKING:
    from distributed import Client
    from distributed.security import Security

CONNECT_SECONDS = 10.0
"""How long a `--scheduler` address may take to answer (its handshake, then the client's whole
start) before it is an error; also Dask's `distributed.comm.timeouts.connect` meanwhile."""

HTTP_ROUTES = ["distributed.http.health"]
"""What the local scheduler's and workers' HTTP servers serve (they serve one even without a
dashboard, on a free port of 127.0.0.1): a health check only, not Dask's pages of task names,
worker logs and the proxy to other ports, which anyone on the machine could read."""

_ADDRESS = re.compile(r"^(?:(?P<scheme>[a-z0-9+]+)://)?(?P<host>\[[0-9a-fA-F:.]+\]|[^\s:/\[\]]+)"
                      r":(?P<port>[0-9]{1,5})/?$")
_HELP = ("give a tls:// address with --tls-ca-file, --tls-cert and --tls-key (or Dask's "
         "distributed.comm.tls config), or --insecure-scheduler to trust a tcp:// one")


class ClusterError(Exception):
    """A scheduler that cannot be reached or a cluster that cannot start, in words."""


@dataclass(frozen=True)
class RemoteScheduler:
    """A running scheduler as the user named it, and what they gave to trust it."""

    address: str
    insecure: bool = False
    """--insecure-scheduler: a plain tcp:// address taken although nothing authenticates it"""
    ca_file: str | None = None
    cert: str | None = None
    key: str | None = None


def local_workers(workers: int | None = None) -> int:
    return workers or os.cpu_count() or 1


def _quiet() -> None:
    # Quiet: a worker's routine log lines would tear the progress bar apart.
    for name in ("distributed", "distributed.nanny", "distributed.scheduler",
                 "distributed.worker", "distributed.core", "distributed.http",
                 "distributed.comm", "distributed.batched", "distributed.client",
                 "asyncio", "tornado"):
        logging.getLogger(name).setLevel(logging.CRITICAL if name in ("asyncio", "tornado")
                                         else logging.ERROR)


_CONFIG: dict[str, Any] = {
    "distributed.worker.daemon": True,
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "500ms",
    "distributed.admin.system-monitor.interval": "2s",
    "distributed.admin.tick.limit": "30s",
    "distributed.scheduler.http.routes": HTTP_ROUTES,
    "distributed.worker.http.routes": HTTP_ROUTES,
    # a worker's heartbeat that meets the cluster's own shutdown is not worth a traceback
    "distributed.worker.preload": ["compiler.base.cluster_worker"],
}


@contextlib.contextmanager
def dask_client(scheduler: RemoteScheduler | str | None = None,
                workers: int | None = None) -> Iterator[Client]:
    """A Client of the cluster at `scheduler`, else of a new LocalCluster with `workers`
    processes (default: one per core) that admits only this process's own, closed (and the
    local one stopped) on exit, also when the body raises. A bare string is a scheduler given
    with no certificates: only tls:// with Dask's config, or refused."""
    import dask
    import distributed  # noqa: F401 - its defaults in Dask's config before any is set here

    _quiet()
    with dask.config.set(_CONFIG):
        if scheduler is not None:
            remote = scheduler if isinstance(scheduler, RemoteScheduler) \
                else RemoteScheduler(scheduler)
            with _remote_client(remote) as client:
                yield client
            return
        with _local_client(workers) as client:
            yield client


@contextlib.contextmanager
def _local_client(workers: int | None) -> Iterator[Client]:
    from distributed import Client, LocalCluster
    from distributed.security import Security

    security = Security.temporary()
    try:
        cluster = LocalCluster(n_workers=local_workers(workers), threads_per_worker=1,
                               processes=True, protocol="tls://", host="127.0.0.1",
                               security=security,
                               # On a free port, not 8787, so two builds on one machine never
                               # compete for it.
                               dashboard_address="127.0.0.1:0",
                               silence_logs=logging.ERROR)
    except (OSError, TimeoutError) as error:
        raise ClusterError(f"cannot start a local Dask cluster: {error}") from None
    with cluster, Client(cluster, security=security) as client:
        yield client


def parse_address(address: str) -> tuple[str, str, int]:
    """(scheme, host, port) of `tls://HOST:PORT` or `tcp://HOST:PORT` (no scheme: tcp)."""
    match = _ADDRESS.match(address.strip())
    port = int(match.group("port")) if match else 0
    if match is None or not 0 < port < 65536:
        raise ClusterError(f"cannot reach the Dask scheduler at {address}: not an address "
                           "(tls://HOST:PORT, or tcp://HOST:PORT with --insecure-scheduler)")
    scheme = match.group("scheme") or "tcp"
    if scheme not in ("tcp", "tls"):
        raise ClusterError(f"cannot reach the Dask scheduler at {address}: rolecast connects "
                           f"over tls:// (or tcp:// with --insecure-scheduler), not {scheme}://")
    return scheme, match.group("host").strip("[]"), port


def _pem(value: str | None, what: str) -> str | None:
    """A certificate or key file's text, read as any input is (a regular file, bounded); PEM
    text given inline (Dask's config allows it) as it is."""
    if value is None or "\n" in value:
        return value
    try:
        return read_text(os.path.expanduser(value), limit=PEM_LIMIT, what=what)
    except ReadError as error:
        raise ClusterError(f"cannot read the TLS {what} {error.path}: {error.reason}") from None


def check_trusted(remote: RemoteScheduler) -> str:
    """The address's scheme once it is one rolecast may connect to: ClusterError for what is
    no address, and for plain tcp:// without --insecure-scheduler (checked before any work)."""
    scheme, _, _ = parse_address(remote.address)
    if scheme == "tcp" and not remote.insecure:
        raise ClusterError(f"refusing the Dask scheduler at {remote.address}: plain tcp:// "
                           "authenticates nobody, and whoever answers there runs code as you "
                           f"(Dask's protocol carries pickles); {_HELP}")
    return scheme


def security_for(remote: RemoteScheduler) -> Security | None:
    """The client's TLS for a tls:// scheduler (None for an accepted tcp:// one); ClusterError
    for a tcp:// one not accepted, or a tls:// one without certificates."""
    import dask
    from distributed.security import Security

    if check_trusted(remote) == "tcp":
        return None
    ca = remote.ca_file or dask.config.get("distributed.comm.tls.ca-file", None)
    cert = remote.cert or dask.config.get("distributed.comm.tls.client.cert", None)
    key = remote.key or dask.config.get("distributed.comm.tls.client.key", None)
    if not ca or not cert:
        raise ClusterError(f"the Dask scheduler at {remote.address} needs the CA that signed its "
                           "certificate and your client certificate: --tls-ca-file and "
                           "--tls-cert (and --tls-key where the key is a file of its own), or "
                           "Dask's config distributed.comm.tls.ca-file and .client.cert/.key")
    try:
        return Security(require_encryption=True, tls_ca_file=_pem(ca, "CA file"),
                        tls_client_cert=_pem(cert, "certificate"),
                        tls_client_key=_pem(key, "key"))
    except (ValueError, TypeError) as error:
        raise ClusterError(f"cannot use the TLS settings for {remote.address}: {error}") from None


def _client_context(security: Security | None) -> ssl.SSLContext | None:
    if security is None:
        return None
    try:
        context = security.get_connection_args("client")["ssl_context"]
    except (ssl.SSLError, OSError, ValueError) as error:
        reason = getattr(error, "reason", None) or str(error)
        raise ClusterError(f"cannot use the TLS certificate, key or CA given: {reason}")\
            from None
    return context if isinstance(context, ssl.SSLContext) else None


@contextlib.contextmanager
def _remote_client(remote: RemoteScheduler) -> Iterator[Client]:
    import dask

    security = security_for(remote)
    _, host, port = parse_address(remote.address)
    try:
        probe(host, port, _client_context(security), CONNECT_SECONDS)
    except ProbeError as error:
        raise ClusterError(f"cannot reach the Dask scheduler at {remote.address}: {error}")\
            from None
    with dask.config.set({"distributed.comm.timeouts.connect": f"{CONNECT_SECONDS}s"}):
        client = _bounded_client(remote.address, security)
    with client:
        yield client


def _bounded_client(address: str, security: Security | None) -> Client:
    """Dask's Client of `address`, its whole start (connection, handshake, registration) within
    CONNECT_SECONDS: its own `timeout` stops at the TCP connection."""
    from distributed import Client

    class _Bounded(Client):
        def start(self, **kwargs: Any) -> None:
            # Client.start hands these to distributed.utils.sync, which bounds the coroutine.
            super().start(callback_timeout=CONNECT_SECONDS, **kwargs)

    try:
        return _Bounded(address, timeout=CONNECT_SECONDS, security=security)
    except TimeoutError:
        raise ClusterError(f"cannot reach the Dask scheduler at {address}: it sent a Dask "
                           f"handshake, then did not answer the client within "
                           f"{CONNECT_SECONDS:g} s") from None
    except (OSError, ValueError, ssl.SSLError) as error:
        raise ClusterError(f"cannot reach the Dask scheduler at {address}: "
                           f"{str(error).splitlines()[0] if str(error) else type(error).__name__}")\
            from None


def describe(client: Client) -> str:
    """`2 workers at tls://127.0.0.1:PORT` for messages."""
    count = len(client.nthreads())
    address = client.scheduler.address if client.scheduler is not None else "?"
    return f"{count} worker{'s' if count != 1 else ''} at {address}"
