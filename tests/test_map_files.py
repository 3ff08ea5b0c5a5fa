"""Map files as inputs (issue 25): a map in the cache is read as every other input is, regular
files only and bounded (its chunks decoded into exactly their declared size), a damaged one
passed over in one line; one build per store at a time; a store that cannot be built on is one
message before any work; a map names its model by file name, not by a folder of this machine.
And `rolecast map` at its edges (issue 22): a region that starts with a minus, `--vary` into a
folder that has the spec's maps, an absurd `--chunk`.

Maps here are tiny (36 voxels at 5 cm, or the voxels around the paper's example's poses) and
built on a real LocalCluster of one or two workers; every command runs as a user runs it.
"""

from __future__ import annotations

import json
import os
import resource
import shutil
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
FRAME = ROOT / "examples" / "aluminium_frame.asm"
REGION = "0.45:0.6,-0.05:0.05,0.05:0.15"
"""A box around the paper's bench (0.55, 0, 0.1): 4 x 3 x 3 voxels at 5 cm, one stored chunk."""
BUILD = ["map", "panda", "--region", REGION, "--chunk", "2", "--workers", "1"]
HANG = 300
"""Seconds after which a command is taken to hang (a FIFO in a map held every compile for good)."""
MEMORY = 3 * 1024**3
"""The address space a command here may take: a guard, so a regression fails instead of taking
the machine's memory (a bomb chunk took 1.1 to 3 GB)."""


def _limited() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY, MEMORY))


def _rolecast(*args: str, cache: Path, timeout: float = HANG) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, ROLECAST_CACHE_DIR=str(cache))
    return subprocess.run([sys.executable, "-m", "compiler.cli", *args], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=timeout,
                          preexec_fn=_limited)


def _files(store: Path) -> dict[str, bytes]:
    return {str(p.relative_to(store)): p.read_bytes() for p in sorted(store.rglob("*"))
            if p.is_file()}


@pytest.fixture(scope="module")
def built(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A cache holding a map of the Panda around the bench, and the reachability entries of the
    example's poses (so a compile or a layout here computes only what a map no longer gives)."""
    cache = tmp_path_factory.mktemp("built") / "cache"
    done = _rolecast(*BUILD, cache=cache)
    assert done.returncode == 0, done.stderr
    done = _rolecast("compile", str(FRAME), "-o", str(cache.parent / "x.plan.json"),
                     cache=cache)
    assert done.returncode == 0, done.stderr
    return cache


def _copy(built: Path, tmp_path: Path) -> tuple[Path, Path]:
    """A copy of the built cache, and its map's store."""
    cache = tmp_path / "cache"
    shutil.copytree(built, cache, symlinks=True)
    (store,) = (cache / "maps").glob("*.zarr")
    return cache, store


def _rle_zstd(size: int, declared: int | None) -> bytes:
    """A zstd frame of `size` zero bytes in RLE blocks (4 bytes per 128 KiB: 1.5 GB in 45 KB),
    declaring `declared` as its decoded size (None: no size)."""
    blocks = []
    left = size
    while left > 0:
        block = min(left, 1 << 17)
        left -= block
        blocks.append(((block << 3) | (1 << 1) | int(left == 0)).to_bytes(3, "little") + b"\0")
    header = bytes([0xE0]) + declared.to_bytes(8, "little") if declared is not None \
        else bytes([0x00, 0x50])
    return b"\x28\xb5\x2f\xfd" + header + b"".join(blocks)


CHUNK = "R/c/0/0/0/0"
"""The one stored chunk of R in the built map (a chunk of 1 x 8 x 8 x 8 int16: 1,024 bytes)."""


def _fifo(path: Path) -> None:
    path.unlink()
    os.mkfifo(path)


def _link(target: str) -> Callable[[Path], None]:
    def damage(path: Path) -> None:
        path.unlink()
        path.symlink_to(target)
    return damage


def _write(data: bytes) -> Callable[[Path], None]:
    return lambda path: path.write_bytes(data)


def _sparse(path: Path) -> None:
    with path.open("r+b") as file:
        file.truncate(2 * 1024**3)


DAMAGE = {
    "fifo-chunk": (CHUNK, _fifo, "a FIFO (named pipe), not a regular file"),
    "fifo-zarr.json": ("zarr.json", _fifo, "a FIFO (named pipe), not a regular file"),
    "fifo-array-zarr.json": ("R/zarr.json", _fifo, "a FIFO (named pipe), not a regular file"),
    "dev-zero-chunk": (CHUNK, _link("/dev/zero"), "a character device, not a regular file"),
    "zstd-bomb": (CHUNK, _write(_rle_zstd(1_500_000_000, 1_500_000_000)),
                  "44.7 KiB, larger than the 1.1 KiB a map's chunk may be"),
    "zstd-small-bomb": (CHUNK, _write(_rle_zstd(250 << 17, 250 << 17)),
                        "a chunk declaring 32768000 decoded size, not its 1,024 bytes"),
    "zstd-lying-size": (CHUNK, _write(_rle_zstd(1024, 1024) + _rle_zstd(200 << 17, 200 << 17)),
                        "a damaged zstd chunk"),
    "zstd-no-size": (CHUNK, _write(_rle_zstd(1024, None)),
                     "a chunk declaring no decoded size"),
    "zstd-short": (CHUNK, _write(_rle_zstd(100, 100)), "a chunk declaring 100 decoded size"),
    "sparse-2GiB-chunk": (CHUNK, _sparse, "larger than the"),
}


def _naming(spec: Path, store: Path) -> Path:
    spec.write_text(FRAME.read_text() + f'\nsettings {{\n  map "{store}"\n}}\n')
    return spec


@pytest.mark.parametrize("kind", sorted(DAMAGE))
def test_a_hostile_file_in_a_map_the_spec_names_is_one_error_at_its_setting(
        built: Path, tmp_path: Path, kind: str) -> None:
    """Before: a FIFO hung the compile, a chunk linked to /dev/zero took 3 GB, a 45 KB zstd
    chunk of 1.5 GB zeros 1.1 GB, a 2 GiB sparse chunk 2.2 GB. Now each is the map's error at
    its `map` setting, in the spec's one diagnostic, saying which file and why."""
    cache, store = _copy(built, tmp_path)
    name, damage, said = DAMAGE[kind]
    damage(store / name)
    spec = _naming(tmp_path / "frame.asm", store)
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    done = _rolecast("compile", str(spec), "-o", str(tmp_path / "x.plan.json"), cache=cache)
    assert done.returncode == 1, done.stderr
    first = done.stderr.splitlines()[0]
    assert first.startswith(f"{spec}:") and f"error: cannot use map '{store}': " in first, first
    assert said in first, first
    assert done.stderr.count("error:") == 1 and "Traceback" not in done.stderr
    peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    assert peak <= max(before, 1024 * 1024), f"{peak} KiB"  # under 1 GiB


@pytest.mark.parametrize("kind", ["fifo-chunk", "zstd-bomb", "dev-zero-chunk", "zstd-short"])
def test_a_hostile_file_in_a_cached_map_is_passed_over_in_one_line(
        built: Path, tmp_path: Path, kind: str) -> None:
    """The cache's maps are read by `rolecast layout`: a damaged one is not used, said in one
    line (a short chunk was passed over without a word, a FIFO hung it), D computed exactly."""
    cache, store = _copy(built, tmp_path)
    name, damage, said = DAMAGE[kind]
    damage(store / name)
    done = _rolecast("layout", str(FRAME), "--vary", "operator.base", "x=1.1:1.1:0.1",
                     "--workers", "1", cache=cache)
    assert done.returncode == 0, done.stderr
    # Standard error holds the progress line of the placements, and the one warning.
    lines = [line for line in done.stderr.splitlines() if not line.startswith("layout: ")]
    assert len(lines) == 1, done.stderr
    assert lines[0].startswith(f"rolecast: warning: map '<cache>/maps/{store.name}' not used: ")
    assert said in lines[0], lines[0]
    assert "D from 0 maps" in " ".join(done.stdout.split())


def test_a_build_resumed_on_a_hostile_chunk_builds_it_again(built: Path, tmp_path: Path) -> None:
    """`rolecast map` continuing a store read its chunks with zarr: a FIFO hung it. The chunk
    is now removed and computed again, and the map ends as it was."""
    cache, store = _copy(built, tmp_path)
    whole = _files(store)
    _fifo(store / CHUNK)
    done = _rolecast(*BUILD, cache=cache)
    assert done.returncode == 0, done.stderr
    assert "36 voxels in 8 chunks" in done.stdout and "found built" not in done.stdout
    assert _files(store) == whole


def test_a_broken_chunk_shape_is_one_message_before_any_work(built: Path,
                                                             tmp_path: Path) -> None:
    """A store whose R is laid out in other chunks than its grid's: the build failed writing its
    first answer, exit 70 (and asyncio's lines after it)."""
    cache, store = _copy(built, tmp_path)
    meta = store / "R" / "zarr.json"
    data = json.loads(meta.read_text())
    data["chunk_grid"]["configuration"]["chunk_shape"] = [1, 3, 3, 3]
    meta.write_text(json.dumps(data))
    (store / CHUNK).unlink()  # so that the build has chunks to compute
    done = _rolecast(*BUILD, cache=cache)
    assert done.returncode == 1, done.stdout + done.stderr
    assert done.stderr.splitlines() == [
        f"rolecast: error: {store} cannot be built on ({meta}: chunks of [1, 3, 3, 3] voxels, "
        "this grid's are [1, 8, 8, 8]): remove it or write to another file"]
    assert "mapping" not in done.stdout  # refused before the cluster started


# --- one build per store ------------------------------------------------------------------

def test_a_build_waits_for_the_one_holding_its_store(tmp_path: Path) -> None:
    """A second build of a store while the first holds it says so in one line and waits; it
    then finds the store and finishes it."""
    from compiler.base.lock import exclusive

    out = tmp_path / "x.zarr"
    env = dict(os.environ, ROLECAST_CACHE_DIR=str(tmp_path / "cache"))
    with exclusive(out):
        second = subprocess.Popen([sys.executable, "-m", "compiler.cli", *BUILD, "-o", str(out)],
                                  cwd=ROOT, env=env, stdout=subprocess.PIPE,
                                  stderr=subprocess.PIPE, text=True, preexec_fn=_limited)
        assert second.stderr is not None
        line = second.stderr.readline()  # blocks until the build has something to say
        assert line == f"rolecast: {out} is being built by process {os.getpid()}: waiting for " \
                       "it to finish\n"
        time.sleep(1)
        assert second.poll() is None and not out.exists()
    stdout, stderr = second.communicate(timeout=HANG)
    assert second.returncode == 0, stderr
    assert stderr == "" and "map panda: 36 voxels" in stdout
    assert sorted(p.name for p in tmp_path.iterdir() if p.name != "cache") == ["x.zarr"]


def test_two_builds_of_one_store_at_once_both_succeed_and_leave_no_temporary(
        tmp_path: Path) -> None:
    """Before, 2 of 4 tries: exit 70 (ENOTEMPTY renaming the laid-out store) and a stray
    `.x.zarr.PID.new` folder."""
    out = tmp_path / "out" / "x.zarr"
    out.parent.mkdir()
    env = dict(os.environ, ROLECAST_CACHE_DIR=str(tmp_path / "cache"))
    runs = [subprocess.Popen([sys.executable, "-m", "compiler.cli", *BUILD, "-o", str(out)],
                             cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True, preexec_fn=_limited) for _ in range(2)]
    results = [run.communicate(timeout=HANG) for run in runs]
    for run, (stdout, stderr) in zip(runs, results, strict=True):
        assert run.returncode == 0, stderr
        assert "map panda: 36 voxels" in stdout
    assert sorted(p.name for p in out.parent.iterdir()) == ["x.zarr"]
    single = tmp_path / "single.zarr"
    done = _rolecast(*BUILD, "-o", str(single), cache=tmp_path / "cache")
    assert done.returncode == 0, done.stderr
    assert _files(out) == _files(single)


def test_a_killed_build_s_temporary_folder_is_removed_by_the_next(tmp_path: Path) -> None:
    out = tmp_path / "x.zarr"
    stray = tmp_path / ".x.zarr.4242.new"
    (stray / "R").mkdir(parents=True)
    (stray / "zarr.json").write_text("{}")
    done = _rolecast(*BUILD, "-o", str(out), cache=tmp_path / "cache")
    assert done.returncode == 0, done.stderr
    assert sorted(p.name for p in tmp_path.iterdir() if p.name != "cache") == ["x.zarr"]


# --- what a map holds ---------------------------------------------------------------------

def test_a_map_names_its_model_by_file_name_and_holds_no_path_of_this_machine(
        built: Path) -> None:
    """A map's metadata held its URDF's absolute path: a shared map told where the builder's
    home directory is."""
    (store,) = (built / "maps").glob("*.zarr")
    data = json.loads((store / "zarr.json").read_text())["attributes"]["rolecast_map"]
    assert data["model"] == "panda.urdf"
    assert len(data["identity"]["model_sha256"]) == 64
    for meta in store.rglob("zarr.json"):
        text = meta.read_text()
        assert str(ROOT) not in text and os.path.expanduser("~") + "/" not in text, meta


# --- rolecast map at its edges (issue 22) -------------------------------------------------

def test_a_region_that_starts_with_a_minus_is_taken() -> None:
    """`--region -0.4:0.8,...` was "expected one argument": argparse read the minus as an
    option's."""
    from compiler.cli.parser import build_parser

    args = build_parser().parse_args(["map", "panda", "--region", "-0.4:0.8,-0.3:0.3,0:0.5"])
    assert args.region == ((-0.4, -0.3, 0.0), (0.8, 0.3, 0.5))
    args = build_parser().parse_args(["map", "--region", "-.4:.8,-.3:.3,0:.5", "panda"])
    assert args.region == ((-0.4, -0.3, 0.0), (0.8, 0.3, 0.5)) and args.target == "panda"


def test_a_map_of_a_region_behind_the_agent_is_built(tmp_path: Path) -> None:
    done = _rolecast("map", "panda", "--region", "-0.35:-0.3,-0.05:0,0.3:0.35", "--chunk", "2",
                     "--workers", "1", "-o", str(tmp_path / "x.zarr"), cache=tmp_path / "cache")
    assert done.returncode == 0, done.stderr
    assert "map panda: 8 voxels in 1 chunks" in done.stdout


def test_map_vary_into_a_folder_of_the_spec_s_maps_builds_only_what_is_missing(
        tmp_path: Path) -> None:
    """`map SPEC -o DIR`, then `map SPEC --vary ... -o DIR`: the moved worker's store was
    refused ("another map"), and the cobot, which did not move, had to be built again once the
    folder was removed. Now the cobot's map is found whole and the worker's grows, keeping its
    voxels: both end as a build made with --vary from nothing."""
    cache = tmp_path / "cache"
    folder = tmp_path / "maps"
    first = _rolecast("map", str(FRAME), "--chunk", "1", "-o", str(folder), cache=cache)
    assert first.returncode == 0, first.stderr
    vary = ["--vary", "operator.base", "x=1.0:1.1:0.1"]
    again = _rolecast("map", str(FRAME), "--chunk", "1", *vary, "-o", str(folder), cache=cache)
    assert again.returncode == 0, again.stderr
    out = " ".join(again.stdout.split())
    assert "map panda: 30 voxels in 30 chunks, 30 of them found built" in out
    assert "map worker: 58 voxels in 58 chunks, 30 of them found built" in out
    fresh = _rolecast("map", str(FRAME), "--chunk", "1", *vary, "-o", str(tmp_path / "fresh"),
                      cache=cache)
    assert fresh.returncode == 0, fresh.stderr
    for name in ("panda.zarr", "worker.zarr"):
        assert _files(folder / name) == _files(tmp_path / "fresh" / name), name
    assert sorted(p.name for p in folder.iterdir()) == ["panda.zarr", "worker.zarr"]


def test_an_absurd_chunk_is_a_usage_error(tmp_path: Path) -> None:
    """`--chunk 100000` laid out a 1.8 PiB chunk: exit 70."""
    done = _rolecast("map", "panda", "--region", REGION, "--chunk", "100000", "-o",
                     str(tmp_path / "x.zarr"), cache=tmp_path / "cache")
    assert done.returncode == 2, done.stderr
    assert "argument --chunk: at most 32 (voxels a side)" in done.stderr


def test_a_link_at_a_store_s_lock_is_refused_not_followed(tmp_path: Path) -> None:
    """The lock file is written (the holder's process number): a link planted at its name is
    never followed, so nothing it points at is truncated."""
    victim = tmp_path / "victim.txt"
    victim.write_text("keep me\n")
    (tmp_path / ".x.zarr.lock").symlink_to(victim)
    done = _rolecast(*BUILD, "-o", str(tmp_path / "x.zarr"), cache=tmp_path / "cache")
    assert done.returncode == 1, done.stderr
    assert done.stderr.splitlines() == [
        f"rolecast: error: cannot write {tmp_path / 'x.zarr'}: its lock file .x.zarr.lock is a "
        "symbolic link"]
    assert victim.read_text() == "keep me\n" and not (tmp_path / "x.zarr").exists()
