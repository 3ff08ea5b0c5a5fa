"""Who may use rolecast's Dask clusters (issue 25): the local cluster admits only its own
processes (mutual TLS, a certificate made for the run), and a `--scheduler` is trusted only as
far as the user says: tls:// with their certificates, plain tcp:// only with
`--insecure-scheduler`, and whatever answers that is not a Dask scheduler (silence, HTTP, a huge
frame) is one line and exit 2 in seconds, never a hang, an internal error or gigabytes read.

Every cluster here is a real LocalCluster with one worker; the hostile servers are real sockets
served by a second process (tests/cluster_fakes.py)."""

from __future__ import annotations

import os
import resource
import shutil
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
FAKES = Path(__file__).resolve().parent / "cluster_fakes.py"
FRAME = ROOT / "examples" / "aluminium_frame.asm"
REGION = "0.5:0.55,-0.05:0.0,0.05:0.1"
"""Eight voxels at 5 cm next to the paper's bench: one chunk of two a side."""
HANG = 90
"""Seconds after which a command is taken to hang (a silent server held it > 120 s before)."""


def _rolecast(*args: str, cache: Path, timeout: float = 600) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, ROLECAST_CACHE_DIR=str(cache))
    return subprocess.run([sys.executable, "-m", "compiler.cli", *args], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=timeout)


def _command(name: str, tmp_path: Path) -> list[str]:
    """`map` or `layout`, as far as they go before they need a cluster."""
    if name == "map":
        return ["map", "panda", "--region", REGION, "--chunk", "2", "-o",
                str(tmp_path / "x.zarr")]
    return ["layout", str(FRAME), "--vary", "operator.base", "x=1.1:1.1:0.1"]


def _files(store: Path) -> dict[str, bytes]:
    return {str(p.relative_to(store)): p.read_bytes() for p in sorted(store.rglob("*"))
            if p.is_file()}


# --- the local cluster --------------------------------------------------------------------

def _python_for_nobody() -> list[str] | None:
    """An interpreter the user `nobody` can run with this environment's packages: this one if
    its files are readable by all, else the system's python3 of the same version pointed at
    the environment's site-packages (readable: it lives in the worktree)."""
    import distributed

    site = str(Path(distributed.__file__).resolve().parent.parent)
    version = f"{sys.version_info[0]}.{sys.version_info[1]}"
    for python in (sys.executable, f"/usr/bin/python{version}"):
        probe = subprocess.run(["runuser", "-u", "nobody", "--", "env", f"PYTHONPATH={site}",
                                python, "-c", "import distributed"], capture_output=True,
                               cwd="/", timeout=120)
        if probe.returncode == 0:
            return ["runuser", "-u", "nobody", "--", "env", f"PYTHONPATH={site}", python]
    return None


ATTACK = r"""
import asyncio, os, sys
from distributed import Client
from distributed.comm import connect
from distributed.security import Security

scheduler, *others = sys.argv[1:]
def attempt(label, make):
    try:
        client = make()
        print(label, "RAN AS", client.submit(os.getuid, pure=False).result(timeout=20))
    except Exception as error:
        print(label, "refused:", type(error).__name__)
attempt("no-credentials", lambda: Client(scheduler, timeout=5))
attempt("own-certificate", lambda: Client(scheduler, timeout=5, security=Security.temporary()))
attempt("plain-tcp", lambda: Client(scheduler.replace("tls://", "tcp://"), timeout=5))
own = Security.temporary().get_connection_args("client")
for address in others:  # the workers' and nannies' own ports
    try:
        asyncio.run(connect(address, timeout=5, **own))
        print(address, "CONNECTED")
    except Exception as error:
        print(address, "refused:", type(error).__name__)
"""


def test_another_local_user_cannot_run_a_task_on_the_local_cluster() -> None:
    """`nobody` finds the scheduler's port (map prints it) and tries Dask's client: with no
    credentials, with a certificate of their own, over plain tcp; and the workers' and
    nannies' ports directly. None runs anything; the owner's own task runs (review: the
    cluster was plain tcp:// and `nobody`'s submit ran as rolecast's user)."""
    if os.geteuid() != 0 or shutil.which("runuser") is None:
        pytest.skip("needs root and runuser to act as another user (nobody)")
    python = _python_for_nobody()
    if python is None:
        pytest.skip("no Python with distributed that the user nobody can run")
    from compiler.base.cluster import dask_client

    with dask_client(workers=1) as client:
        assert client.submit(os.getuid, pure=False).result() == os.getuid()
        scheduler = client.scheduler.address
        info = client.scheduler_info()
        others = [*info["workers"], *(w.get("nanny") for w in info["workers"].values())]
        attack = subprocess.run([*python, "-c", ATTACK, scheduler, *filter(None, others)],
                                capture_output=True, text=True, cwd="/", timeout=300)
        assert client.submit(os.getuid, pure=False).result() == os.getuid()  # still serving
    assert attack.returncode == 0, attack.stderr
    lines = attack.stdout.splitlines()
    assert len(lines) == 3 + len([o for o in others if o]), attack.stdout
    assert all("refused:" in line for line in lines), attack.stdout
    assert scheduler.startswith("tls://127.0.0.1:")


def test_the_local_cluster_s_key_is_in_no_command_line_or_environment() -> None:
    """The temporary key reaches the worker processes through the pipe that starts them: no
    other user can read it from /proc (a command line is readable by all)."""
    from compiler.base.cluster import dask_client

    with dask_client(workers=1) as client:
        assert client.submit(os.getpid, pure=False).result() != os.getpid()
        leaks = []
        for pid in filter(str.isdigit, os.listdir("/proc")):
            for part in ("cmdline", "environ"):
                try:
                    data = Path(f"/proc/{pid}/{part}").read_bytes()
                except OSError:
                    continue
                if b"PRIVATE KEY" in data or b"BEGIN CERTIFICATE" in data:
                    leaks.append((pid, part))
    assert leaks == []


# --- a running scheduler ------------------------------------------------------------------

@pytest.fixture
def fake(request: pytest.FixtureRequest, tmp_path: Path) -> Iterator[tuple[str, Path]]:
    """A hostile server of the kind named by the test's parameter: (its tcp:// address, the
    file its pickle would create)."""
    kind = request.param
    marker = tmp_path / "MARKER"
    server = subprocess.Popen([sys.executable, str(FAKES), kind, str(marker)], cwd=ROOT,
                              stdout=subprocess.PIPE, text=True)
    try:
        assert server.stdout is not None
        port = server.stdout.readline().strip()
        assert port.isdigit(), f"the fake {kind} server did not start"
        yield f"tcp://127.0.0.1:{port}", marker
    finally:
        server.kill()
        server.wait(timeout=30)


@pytest.mark.parametrize("command", ["map", "layout"])
@pytest.mark.parametrize("fake", ["pickle"], indirect=True)
def test_a_plain_tcp_scheduler_is_refused_unless_the_user_opts_in(
        fake: tuple[str, Path], command: str, tmp_path: Path) -> None:
    """A fake scheduler whose answer pickles `touch MARKER`: before, `map` and `layout`
    connected and the pickle ran. Plain tcp:// is now refused before any connection."""
    address, marker = fake
    done = _rolecast(*_command(command, tmp_path), "--scheduler", address,
                     cache=tmp_path / "cache", timeout=HANG)
    assert done.returncode == 2, done.stdout + done.stderr
    assert done.stderr.splitlines() == [
        f"rolecast: error: refusing the Dask scheduler at {address}: plain tcp:// "
        "authenticates nobody, and whoever answers there runs code as you (Dask's protocol "
        "carries pickles); give a tls:// address with --tls-ca-file, --tls-cert and "
        "--tls-key (or Dask's distributed.comm.tls config), or --insecure-scheduler to trust "
        "a tcp:// one"]
    assert not marker.exists()


@pytest.mark.parametrize(("command", "fake", "said"), [
    ("map", "silent", "nothing answered as a Dask scheduler within 10 s"),
    ("map", "http", "its first message announces 3,543,824,036,068,086,856 bytes, not the few "
                    "bytes of a Dask handshake (it began 'HTTP/1.1')"),
    ("map", "huge", "its first message announces 4,611,686,018,427,387,904 bytes"),
    ("map", "stream", "its first message announces 2,684,354,560 bytes"),
    ("map", "garbage", "its first message is not a Dask handshake"),
    ("map", "mute", "it sent a Dask handshake, then did not answer the client within 10 s"),
    ("layout", "silent", "nothing answered as a Dask scheduler within 10 s"),
    ("layout", "huge", "its first message announces 4,611,686,018,427,387,904 bytes"),
], indirect=["fake"])
def test_what_is_no_dask_scheduler_is_one_line_in_seconds(
        fake: tuple[str, Path], command: str, said: str, tmp_path: Path) -> None:
    """Even with --insecure-scheduler: a silent server held both commands > 120 s (Dask's
    connect timeout stops at the TCP connection), an HTTP answer and a 2^62 frame length were
    exit 70, a 2.5 GiB stream was read into memory (2.7 GB)."""
    address, _ = fake
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    started = time.monotonic()
    done = _rolecast(*_command(command, tmp_path), "--scheduler", address,
                     "--insecure-scheduler", cache=tmp_path / "cache", timeout=HANG)
    assert done.returncode == 2, done.stdout + done.stderr
    lines = done.stderr.splitlines()
    assert len(lines) == 1, done.stderr
    assert lines[0].startswith(f"rolecast: error: cannot reach the Dask scheduler at {address}: ")
    assert said in lines[0]
    # A bound of memory, not of speed: the 2.5 GiB stream was held whole before.
    peak_kib = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    assert peak_kib < max(before, 1024 * 1024), f"{peak_kib} KiB"
    assert time.monotonic() - started < HANG


def _tls_files(folder: Path, name: str) -> tuple[object, list[str]]:
    """A temporary Dask Security and the flags that give rolecast its CA, certificate and key
    as files (Security.temporary's certificate is its own CA)."""
    from distributed.security import Security

    security = Security.temporary()
    files = {}
    for flag, text in (("--tls-ca-file", security.tls_ca_file),
                       ("--tls-cert", security.tls_client_cert),
                       ("--tls-key", security.tls_client_key)):
        path = folder / f"{name}{flag}.pem"
        path.write_text(str(text))
        files[flag] = str(path)
    return security, [item for pair in files.items() for item in pair]


def test_a_tls_scheduler_is_used_with_the_user_s_certificates_and_only_with_them(
        tmp_path: Path) -> None:
    """tls:// with the CA that signed the scheduler's certificate and a client certificate it
    accepts: the same map as a local build. With certificates of another CA: refused in one
    line, exit 2; without any: told what to give."""
    from distributed import LocalCluster

    security, flags = _tls_files(tmp_path, "cluster")
    _, strangers = _tls_files(tmp_path, "other")
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, protocol="tls://",
                      host="127.0.0.1", security=security, dashboard_address=None) as cluster:
        address = cluster.scheduler_address
        remote = _rolecast("map", "panda", "--region", REGION, "--chunk", "2", "--scheduler",
                           address, *flags, "-o", str(tmp_path / "remote.zarr"),
                           cache=tmp_path)
        refused = _rolecast("map", "panda", "--region", REGION, "--scheduler", address,
                            *strangers, "-o", str(tmp_path / "no.zarr"), cache=tmp_path,
                            timeout=HANG)
        bare = _rolecast("map", "panda", "--region", REGION, "--scheduler", address,
                         "-o", str(tmp_path / "no.zarr"), cache=tmp_path, timeout=HANG)
        # The same certificates from Dask's own configuration, not flags.
        given = dict(zip(flags[::2], flags[1::2], strict=True))
        config = {"DASK_DISTRIBUTED__COMM__TLS__CA_FILE": given["--tls-ca-file"],
                  "DASK_DISTRIBUTED__COMM__TLS__CLIENT__CERT": given["--tls-cert"],
                  "DASK_DISTRIBUTED__COMM__TLS__CLIENT__KEY": given["--tls-key"]}
        from_config = subprocess.run(
            [sys.executable, "-m", "compiler.cli", "map", "panda", "--region", REGION,
             "--chunk", "2", "--scheduler", address, "-o", str(tmp_path / "config.zarr")],
            cwd=ROOT, capture_output=True, text=True, timeout=600,
            env=dict(os.environ, ROLECAST_CACHE_DIR=str(tmp_path), **config))
    assert remote.returncode == 0, remote.stderr
    assert f"on 1 worker at {address}" in remote.stdout
    assert refused.returncode == 2 and len(refused.stderr.splitlines()) == 1, refused.stderr
    assert "its TLS certificate is not one the given CA signed" in refused.stderr
    assert bare.returncode == 2 and len(bare.stderr.splitlines()) == 1, bare.stderr
    assert "needs the CA that signed its certificate" in bare.stderr
    assert not (tmp_path / "no.zarr").exists()
    assert from_config.returncode == 0, from_config.stderr
    local = _rolecast("map", "panda", "--region", REGION, "--chunk", "2", "--workers", "1",
                      "-o", str(tmp_path / "local.zarr"), cache=tmp_path)
    assert local.returncode == 0, local.stderr
    assert "on 1 worker at tls://127.0.0.1:" in local.stdout
    assert _files(tmp_path / "remote.zarr") == _files(tmp_path / "local.zarr") \
        == _files(tmp_path / "config.zarr")


@pytest.mark.parametrize(("args", "said"), [
    (["--tls-cert", "x.pem"], "--tls-cert is for a --scheduler; none is given"),
    (["--insecure-scheduler"], "--insecure-scheduler is for a --scheduler; none is given"),
    (["--scheduler", "ws://127.0.0.1:8786"], "rolecast connects over tls:// (or tcp:// with "
                                            "--insecure-scheduler), not ws://"),
    (["--scheduler", "tls://127.0.0.1:8786", "--tls-ca-file", "/dev/zero", "--tls-cert",
      "/dev/zero"], "cannot read the TLS CA file /dev/zero: a character device, not a "
                    "regular file"),
])
def test_scheduler_flags_used_wrongly_are_one_line(args: list[str], said: str,
                                                   tmp_path: Path) -> None:
    done = _rolecast("map", "panda", "--region", REGION, *args, cache=tmp_path, timeout=HANG)
    assert done.returncode == 2, done.stderr
    assert done.stderr.splitlines() == [f"rolecast: error: {said}"] or \
        said in done.stderr.splitlines()[0], done.stderr


@pytest.mark.parametrize("command", ["map", "layout"])
def test_help_says_what_a_scheduler_address_means(command: str, tmp_path: Path) -> None:
    done = _rolecast(command, "--help", cache=tmp_path)
    text = " ".join(done.stdout.split())
    assert "A scheduler is code you run" in text
    assert "--insecure-scheduler" in text and "--tls-ca-file" in text


def _program(tmp_path: Path, main: str, before: str = "") -> subprocess.CompletedProcess[str]:
    """A program of its own (a local cluster spawns its workers from __main__): `before` at
    the top, `main` under the main guard; it must exit 0 and print what `main` prints."""
    script = tmp_path / "program.py"
    script.write_text("from compiler.base.cluster import dask_client\n" + before
                      + "if __name__ == '__main__':\n" + main)
    done = subprocess.run([sys.executable, str(script)], cwd=ROOT, capture_output=True,
                          text=True, timeout=300, env=dict(os.environ, PYTHONPATH=str(ROOT)))
    assert done.returncode == 0, done.stderr[-2000:]
    return done


def test_one_process_may_start_the_local_cluster_twice(tmp_path: Path) -> None:
    """A bench (or a program using compiler.base.cluster) starting a second local cluster in
    the same process: the first one's Dask settings, set before distributed was imported, took
    its defaults away when they were undone (KeyError: 'comm')."""
    done = _program(tmp_path, "    for _ in range(2):\n"
                              "        with dask_client(workers=1) as client:\n"
                              "            assert client.submit(sum, [1, 2]).result() == 3\n"
                              "    print('twice')\n")
    assert done.stdout == "twice\n", done.stderr[-2000:]


def test_a_heartbeat_that_meets_the_shutdown_is_no_traceback_other_worker_logs_stay(
        tmp_path: Path) -> None:
    """A worker's heartbeat in flight as the cluster closed printed 'Failed to communicate
    with scheduler during heartbeat' and a 40-line traceback after a `layout` that had
    succeeded (seen once under the suite's load: a one-line warning test failed). The worker
    processes drop that message; another error of a worker still reaches the terminal."""
    speak = ("import logging\n"
             "def speak():\n"
             "    log = logging.getLogger('distributed.worker')\n"
             "    try:\n"
             "        raise OSError('stream closed')\n"
             "    except OSError:\n"
             "        log.exception('Failed to communicate with scheduler during heartbeat.')\n"
             "    log.error('another worker error')\n")
    done = _program(tmp_path, "    with dask_client(workers=1) as client:\n"
                              "        client.run(speak)\n"
                              "    print('ran')\n", before=speak)
    assert done.stdout == "ran\n", done.stderr[-2000:]
    assert "another worker error" in done.stderr
    assert "during heartbeat" not in done.stderr and "Traceback" not in done.stderr, done.stderr
