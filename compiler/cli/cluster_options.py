"""Where `rolecast map` and `rolecast layout` compute: the options that name a cluster, and
what the user trusts a running scheduler by (compiler.base.cluster says why each rule).
"""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

from compiler.cli.common import UsageError, positive_int

if TYPE_CHECKING:
    from compiler.base.cluster import RemoteScheduler

SCHEDULER_HELP = (
    "a running Dask scheduler to compute on instead of a local cluster. A scheduler is code "
    "you run: Dask's protocol carries pickles, so whoever answers at the address runs code as "
    "you, and rolecast's tasks (and the URDFs they hold) run on its workers. tls://HOST:PORT "
    "with --tls-ca-file, --tls-cert and --tls-key (or Dask's distributed.comm.tls config) is "
    "taken only from a scheduler whose certificate that CA signed; plain tcp:// authenticates "
    "nobody and needs --insecure-scheduler")


def add_cluster_options(parser: argparse.ArgumentParser) -> None:
    """Where the work runs: a local cluster (admitting only this run's own processes), or a
    running scheduler and what to trust it by (compiler.base.cluster)."""
    group = parser.add_argument_group("cluster")
    group.add_argument("--workers", type=positive_int, default=None,
                       help="worker processes of the local cluster (default: one per core)")
    group.add_argument("--scheduler", default=None, metavar="tls://HOST:PORT",
                       help=SCHEDULER_HELP)
    group.add_argument("--tls-ca-file", default=None, metavar="FILE",
                       help="the CA (PEM) that signed the scheduler's certificate")
    group.add_argument("--tls-cert", default=None, metavar="FILE",
                       help="your client certificate (PEM), the key in it or in --tls-key")
    group.add_argument("--tls-key", default=None, metavar="FILE",
                       help="the key (PEM) of --tls-cert")
    group.add_argument("--insecure-scheduler", action="store_true",
                       help="take a plain tcp:// --scheduler: whoever answers there runs code "
                       "as you")


def remote_scheduler(args: argparse.Namespace) -> RemoteScheduler | None:
    """The --scheduler and its trust, or None for a local cluster; the TLS and insecure
    flags without --scheduler are a mistake, said as one."""
    from compiler.base.cluster import ClusterError, RemoteScheduler, check_trusted

    given = [flag for flag, value in (("--tls-ca-file", args.tls_ca_file),
                                      ("--tls-cert", args.tls_cert),
                                      ("--tls-key", args.tls_key),
                                      ("--insecure-scheduler", args.insecure_scheduler))
             if value]
    if args.scheduler is None:
        if given:
            raise UsageError(f"{given[0]} is for a --scheduler; none is given")
        return None
    remote = RemoteScheduler(args.scheduler, insecure=args.insecure_scheduler,
                             ca_file=args.tls_ca_file, cert=args.tls_cert, key=args.tls_key)
    try:
        check_trusted(remote)
    except ClusterError as error:
        raise UsageError(str(error)) from None
    return remote
