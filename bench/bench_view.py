"""How long `rolecast view` takes to start: from the command to a scene a browser can load.

    .venv/bin/python bench/bench_view.py [--repeats 7] [--once] [SPEC_OR_PLAN]

Each repeat starts `rolecast view SPEC_OR_PLAN --no-browser` on a free port in a fresh process,
as a user does, and takes three times: `ready`, when the command prints its URL (the spec
compiled, the models loaded, the scene built and served); `served`, when a client connected to
the websocket has received the whole scene (what the browser draws from, read as
tests/viser_state.py reads it); `stopped`, when Ctrl-C has ended the process. The reachability
cache is filled by one run first (warm, as the target is stated), in $ROLECAST_CACHE_DIR or a
temporary folder. `--once` runs a single repeat and prints nothing but the three times: a whole
process to time with an external timer.
"""

from __future__ import annotations

import argparse
import os
import signal
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path[:0] = [str(ROOT), str(ROOT / "tests")]


def _port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port: int = s.getsockname()[1]
        return port


def one(target: str, env: dict[str, str]) -> tuple[float, float, float]:
    from viser_state import read_scene

    port = _port()
    start = time.perf_counter()
    process = subprocess.Popen(
        [sys.executable, "-m", "compiler.cli", "view", target, "--no-browser", "--port",
         str(port)], cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert process.stdout is not None
    line = process.stdout.readline()
    ready = time.perf_counter() - start
    if "http://127.0.0.1" not in line:
        process.kill()
        raise SystemExit(f"the view did not start: {line}{process.communicate()[1]}")
    read_scene(port)
    served = time.perf_counter() - start
    process.send_signal(signal.SIGINT)
    process.communicate(timeout=30)
    stopped = time.perf_counter() - start
    return ready, served, stopped


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("target", nargs="?", default="examples/aluminium_frame.asm")
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--once", action="store_true")
    args = parser.parse_args()
    env = dict(os.environ)
    env.setdefault("ROLECAST_CACHE_DIR", tempfile.mkdtemp(prefix="rolecast-bench-view-"))
    if args.once:
        print(" ".join(f"{t:.3f}" for t in one(args.target, env)))
        return 0
    one(args.target, env)  # fills the cache
    runs = [one(args.target, env) for _ in range(args.repeats)]
    print(f"{args.target}, warm cache, {args.repeats} runs (load {os.getloadavg()[0]:.2f}):")
    for k, name in enumerate(("ready (URL printed)", "served (a client has the scene)",
                              "stopped (after Ctrl-C)")):
        values = [r[k] for r in runs]
        print(f"  {name:<34} median {statistics.median(values):.2f} s "
              f"(min {min(values):.2f}, max {max(values):.2f})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
