"""What the local cluster's TLS costs: its start and a task's round trip, TLS against plain TCP.

    .venv/bin/python bench/bench_cluster.py [--workers 2] [--runs 5]

Each run starts a LocalCluster as compiler.base.cluster does (the TLS one through `dask_client`
itself, the plain one with the same settings but no security), submits 200 tiny tasks one after
another and 200 at once, and stops it. Prints the medians (docs/performance.md, Reachability
maps).
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import statistics
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from compiler.base.cluster import dask_client  # noqa: E402


@contextlib.contextmanager
def _plain(workers: int) -> Iterator[Any]:
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                      protocol="tcp://", host="127.0.0.1", dashboard_address="127.0.0.1:0",
                      silence_logs=logging.ERROR) as cluster, Client(cluster) as client:
        yield client


def _one(x: int) -> int:
    return x + 1


def _run(kind: str, workers: int) -> tuple[float, float, float]:
    started = time.perf_counter()
    cluster = dask_client(workers=workers) if kind == "tls" else _plain(workers)
    with cluster as client:
        up = time.perf_counter() - started
        started = time.perf_counter()
        for k in range(200):
            client.submit(_one, k, pure=False).result()
        serial = (time.perf_counter() - started) / 200
        started = time.perf_counter()
        assert sum(client.gather(client.map(_one, range(200), pure=False))) == 20100
        batch = time.perf_counter() - started
    return up, serial, batch


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--runs", type=int, default=5)
    args = parser.parse_args()
    results: dict[str, list[tuple[float, float, float]]] = {"tls": [], "tcp": []}
    _run("tls", args.workers)  # warm-up: imports, the first process spawns
    for _ in range(args.runs):
        for kind in ("tls", "tcp"):  # in turn, so a busy moment hits both
            results[kind].append(_run(kind, args.workers))
    for kind, rows in results.items():
        up, serial, batch = (statistics.median(r[k] for r in rows) for k in range(3))
        print(f"{kind}: start {up:.2f} s, one task's round trip {serial * 1000:.1f} ms, "
              f"200 tasks at once {batch:.2f} s (medians of {len(rows)})")


if __name__ == "__main__":
    main()
