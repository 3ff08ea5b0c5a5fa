"""Benchmarks of reachability maps (docs/performance.md, "Reachability maps").

    .venv/bin/python bench/bench_maps.py throughput [--region x0:x1,y0:y1,z0:z1]
    .venv/bin/python bench/bench_maps.py agreement [--poses 200] [--resolution 0.05 0.025]
        [--box x0:x1,y0:y1,z0:z1]
    .venv/bin/python bench/bench_maps.py prepare-compile --cache DIR
    .venv/bin/python bench/bench_maps.py reach-stage --cache DIR [--repeats 5]

`throughput`: one Panda region (default: 8 x 7 x 5 voxels at 5 cm around the paper's bench,
all but a few inside its reach) built three times in one run: the serial loop in this process
(compiler.reach.map_build.serial_chunks), then on a dask.distributed LocalCluster of 1 and of 2
worker processes (the cluster's start is timed apart). Prints indices per second and the
ratios; every build's R is checked equal to the serial one.

`agreement`: 200 random poses (seeded) in a box of the Panda's workspace in front of it; a map of
only the voxels around them (the chunks of one voxel each that the lookups read) at each
resolution, on a LocalCluster; exact D at every pose by the same computation; the mean and max
|D(map) - D(exact)| for the nearest voxel and for trilinear interpolation, over all poses and
over those the Panda reaches (exact D > 0); and the time of one lookup.

`reach-stage --cache DIR`: the reachability stage of that spec in one process, from the maps
in DIR against exact (the part of a compile that maps replace).

`prepare-compile --cache DIR`: the maps of bench/ten_poses.asm's poses into DIR/maps/TYPE.zarr
and DIR/ten_poses.asm, the spec naming them (a compile reads the maps its spec names and no
other), for timing `rolecast compile DIR/ten_poses.asm` against the exact compile of
bench/ten_poses.asm as whole commands.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from compiler.andor.load import load_spec  # noqa: E402
from compiler.base.cluster import dask_client  # noqa: E402
from compiler.bodies.agents import load_agent_models  # noqa: E402
from compiler.reach.map_build import ChunkTask, build_map, compute_chunk, serial_chunks  # noqa: E402
from compiler.reach.map_file import read_map  # noqa: E402
from compiler.reach.map_grid import Grid, rounded  # noqa: E402
from compiler.reach.map_lookup import at_edge  # noqa: E402
from compiler.reach.map_targets import MapTarget, around, spec_targets  # noqa: E402

FRAME = ROOT / "examples" / "aluminium_frame.asm"
BOX = ((0.25, -0.35, 0.0), (0.65, 0.35, 0.4))
"""Where the agreement's random poses are drawn (Panda frame, m): in front of the arm, over the
bench, where D goes from 0 to 1."""


def _panda_target(region: tuple[tuple[float, float, float], tuple[float, float, float]],
                  resolution: float, chunk: int) -> MapTarget:
    spec = load_spec(FRAME)
    loaded = load_agent_models(spec)
    return spec_targets(spec, {"cobot": loaded["cobot"]}, resolution, region=region,
                        chunk=chunk)[0]


def _serial(target: MapTarget) -> tuple[np.ndarray, float]:
    values = np.full((len(target.model.tcps), *target.grid.shape), -1, dtype=np.int16)
    started = time.perf_counter()
    for index, r in serial_chunks(target.model, target.identity, target.grid):
        where = target.grid.slices(index)
        values[(slice(None), *where)] = r.reshape((r.shape[0],
                                                   *(s.stop - s.start for s in where)))
    return values, time.perf_counter() - started


def throughput(args: argparse.Namespace) -> None:
    low, high = args.region
    target = _panda_target((low, high), 0.05, 2)
    voxels = target.grid.size
    print(f"Panda, {target.grid.shape} = {voxels} voxels at 5 cm, chunks of 2 x 2 x 2, "
          f"N = {target.identity.samples}")
    compute_chunk(ChunkTask(target.model, target.identity, target.grid.centres((0, 0, 0))[:1]))
    reference, serial_s = _serial(target)
    print(f"serial loop:           {serial_s:7.2f} s  {voxels / serial_s:6.1f} indices/s")
    rates = {"serial": voxels / serial_s}
    for workers in (1, 2):
        started = time.perf_counter()
        with tempfile.TemporaryDirectory() as folder, dask_client(workers=workers) as client:
            up = time.perf_counter() - started
            # Each worker imports placo and loads the model once, on its first task (about a
            # second): done here, as the serial loop above did it in this process before.
            warm = ChunkTask(target.model, target.identity, target.grid.centres((0, 0, 0))[:1])
            client.run(compute_chunk, warm)
            summary = build_map(Path(folder) / "m.zarr", target.model, target.identity,
                                target.grid, client)
            built = read_map(Path(folder) / "m.zarr").R
        assert np.array_equal(built, reference), "a cluster build differs from the serial one"
        rates[str(workers)] = voxels / summary.seconds
        label = f"LocalCluster {workers} worker{'s' if workers > 1 else ' '}:"
        print(f"{label} {summary.seconds:7.2f} s  {rates[str(workers)]:6.1f} indices/s  "
              f"(cluster start {up:.1f} s, then each worker warmed with one voxel)")
    print(f"ratio 1 worker / serial: {rates['1'] / rates['serial']:.2f}; 2 workers / 1 worker: "
          f"{rates['2'] / rates['1']:.2f}; 2 workers / serial: "
          f"{rates['2'] / rates['serial']:.2f}")


def agreement(args: argparse.Namespace) -> None:
    rng = np.random.default_rng(args.seed)
    box = args.box
    low, high = np.array(box[0]), np.array(box[1])
    poses = [tuple(rounded(v) for v in low + rng.random(3) * (high - low))
             for _ in range(args.poses)]
    target0 = _panda_target(box, 0.05, 1)
    model, identity = target0.model, target0.identity
    with dask_client(workers=args.workers) as client:
        started = time.perf_counter()
        exact_r = client.gather(client.map(
            compute_chunk, [ChunkTask(model, identity, np.array([p])) for p in poses],
            pure=False))
        exact = np.array([float(r[0, 0]) / identity.samples for r in exact_r])
        print(f"{args.poses} random poses in {box} (Panda frame), exact D in "
              f"{time.perf_counter() - started:.1f} s; {int(np.sum(exact > 0))} reached, "
              f"mean exact D {exact.mean():.3f}")
        for resolution in args.resolution:
            grid = Grid.of_region(box[0], box[1], resolution, 1)
            chunks = around(grid, poses)
            with tempfile.TemporaryDirectory() as folder:
                path = Path(folder) / "m.zarr"
                summary = build_map(path, model, identity, grid, client, chunks=chunks)
                reach_map = read_map(path)
            tcp = model.tcps[0]
            edge = np.array([at_edge(reach_map, (tcp,), p) is not None for p in poses])
            for method in ("nearest", "trilinear", "compiled"):
                # compiled: as a compile reads D, trilinear but exact in a cell at the reach
                # edge (compiler.reach.map_lookup.at_edge)
                got = np.array([reach_map.d_at(tcp, p, "trilinear" if method == "compiled"
                                               else method) for p in poses], dtype=float)
                if method == "compiled":
                    got[edge] = exact[edge]
                diff = np.abs(got - exact)
                inside = exact > 0
                timings = []
                for _ in range(5):
                    t0 = time.perf_counter()
                    for p in poses:
                        reach_map.d_at(tcp, p, "trilinear" if method == "compiled" else method)
                    timings.append((time.perf_counter() - t0) / len(poses))
                if method == "compiled":
                    print(f"  {int(edge.sum())} of {len(poses)} poses at the reach edge "
                          "(computed exactly)")
                print(f"{resolution * 100:g} cm ({summary.voxels} voxels built), {method:9s}: "
                      f"|D - exact| mean {diff.mean():.3f} max {diff.max():.3f}; where reached "
                      f"mean {diff[inside].mean():.3f} max {diff[inside].max():.3f}; lookup "
                      f"{statistics.median(timings) * 1e6:.1f} us/pose")


SPEC = ROOT / "bench" / "ten_poses.asm"
MAP_NAMES = ("panda", "ur5", "worker")


def prepare_compile(args: argparse.Namespace) -> None:
    import os

    env = dict(os.environ, ROLECAST_CACHE_DIR=str(args.cache))
    subprocess.run([sys.executable, "-m", "compiler.cli", "map", str(SPEC), "--chunk", "1",
                    "-o", str(args.cache / "maps")], cwd=ROOT, env=env, check=True)
    names = ", ".join(f'"maps/{name}.zarr"' for name in MAP_NAMES)
    (args.cache / SPEC.name).write_text(SPEC.read_text() + f"\nsettings {{ map {names} }}\n")


def reach_stage(args: argparse.Namespace) -> None:
    """The reachability stage of bench/ten_poses.asm in this process, one worker, no disk
    cache: D read from the maps in DIR (and the postures at the poses computed) against every
    D computed exactly. Median of the repeats, after one warm-up that loads the models."""
    import os

    os.environ["ROLECAST_CACHE_DIR"] = str(args.cache)
    from compiler.andor.load import load
    from compiler.reach.map_catalog import spec_maps
    from compiler.reach.pool import reachability
    from compiler.reach.problem import reach_problems

    loaded = load(args.cache / SPEC.name)
    agents = load_agent_models(loaded.spec)
    problems = reach_problems(loaded.spec, agents)
    read: list[float] = []
    with_maps: list[float] = []
    exact: list[float] = []
    for k in range(args.repeats + 1):
        t0 = time.perf_counter()
        maps = spec_maps(loaded.spec, agents)  # read and checked, as a compile does
        t1 = time.perf_counter()
        results = reachability(problems, workers=1, maps=maps)
        t2 = time.perf_counter()
        reachability(problems, workers=1)
        t3 = time.perf_counter()
        if k:
            read.append(t1 - t0)
            with_maps.append(t2 - t0)
            exact.append(t3 - t2)
    sources = [r.source for r in results.values()]
    edge = sum(1 for s in sources if s.note and s.note.startswith("at the reach edge"))
    read_d = sum(s.source == "map" for s in sources)
    print(f"D from the maps at {read_d}, computed exactly at the reach edge at {edge}, "
          f"otherwise exact at {len(sources) - edge - read_d}")
    print(f"{len(problems)} (agent, pose), {len(maps)} maps: reading the maps "
          f"{statistics.median(read):.3f} s, the stage from maps (reading included) "
          f"{statistics.median(with_maps):.3f} s, exact {statistics.median(exact):.3f} s; "
          f"ratio {statistics.median(with_maps) / statistics.median(exact):.2f}")


def _region(text: str) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    from compiler.cli.map_commands import region

    return region(text)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="what", required=True)
    one = sub.add_parser("throughput")
    one.add_argument("--region", type=_region, default=((0.35, -0.15, 0.0), (0.7, 0.15, 0.2)))
    one.set_defaults(run=throughput)
    two = sub.add_parser("agreement")
    two.add_argument("--poses", type=int, default=200)
    two.add_argument("--seed", type=int, default=15)
    two.add_argument("--box", type=_region, default=BOX, metavar="x0:x1,y0:y1,z0:z1",
                     help="where the poses are drawn (Panda frame, m)")
    two.add_argument("--workers", type=int, default=None)
    two.add_argument("--resolution", type=float, nargs="+", default=[0.05, 0.025])
    two.set_defaults(run=agreement)
    three = sub.add_parser("prepare-compile")
    three.add_argument("--cache", type=Path, required=True)
    three.set_defaults(run=prepare_compile)
    four = sub.add_parser("reach-stage")
    four.add_argument("--cache", type=Path, required=True)
    four.add_argument("--repeats", type=int, default=5)
    four.set_defaults(run=reach_stage)
    args = parser.parse_args()
    args.run(args)


if __name__ == "__main__":
    main()
