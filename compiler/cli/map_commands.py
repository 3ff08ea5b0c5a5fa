"""`rolecast map` (reachability maps built on a Dask cluster, compiler.reach.map_build) and
`rolecast layout` (candidate base placements compiled with them, compiler.layout).

This module declares the arguments and turns the user's words (a type or a spec, a region, a
resolution, a scheduler and what to trust it by) into map targets, and decides where each is
built: under its store's lock (compiler.base.lock), on what the store already holds
(compiler.reach.map_regrid). Dask, zarr and the pipeline are imported when a command runs.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import re
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from compiler.base.defaults import ExitCode
from compiler.base.text import shown
from compiler.cli.cluster_options import add_cluster_options, remote_scheduler
from compiler.cli.common import UsageError, positive_int, positive_seconds

if TYPE_CHECKING:
    from compiler.reach.map_grid import Grid
    from compiler.reach.map_targets import Box, MapTarget

RESOLUTION = 0.05
"""The default voxel size, m (5 cm: docs/performance.md for its agreement with exact D)."""

_LENGTH = re.compile(r"^\s*([0-9]*\.?[0-9]+(?:[eE][-+]?[0-9]+)?)\s*(mm|cm|m)?\s*$")


def length(text: str) -> float:
    """`5cm`, `50mm`, `0.05m` or `0.05` (m) as metres, more than zero."""
    match = _LENGTH.match(text)
    if match is None:
        raise argparse.ArgumentTypeError(f"expected a length such as 5cm, got {text!r}")
    value = float(match.group(1)) * {"mm": 0.001, "cm": 0.01, "m": 1.0}[match.group(2) or "m"]
    if not value > 0:
        raise argparse.ArgumentTypeError("must be more than zero")
    return value


MAX_CHUNK = 32
"""The largest --chunk: 32,768 voxels, hours of one core for a Panda (a stored chunk is at
least 8 a side; one of 100,000 a side was 1.8 PiB to lay out, an internal error)."""


def chunk_size(text: str) -> int:
    """`--chunk`: voxels a side of a unit of work, 1 to MAX_CHUNK."""
    value = positive_int(text)
    if value > MAX_CHUNK:
        raise argparse.ArgumentTypeError(f"at most {MAX_CHUNK} (voxels a side)")
    return value


def region(text: str) -> Box:
    """`x0:x1,y0:y1,z0:z1` in m, in the agent's own frame."""
    axes = text.split(",")
    if len(axes) != 3:
        raise argparse.ArgumentTypeError(f"expected x0:x1,y0:y1,z0:z1 (m), got {text!r}")
    low: list[float] = []
    high: list[float] = []
    for name, axis in zip("xyz", axes, strict=True):
        ends = axis.split(":")
        try:
            a, b = (float(v) for v in ends) if len(ends) == 2 else (None, None)
        except ValueError:
            a = b = None
        if a is None or b is None or not (math.isfinite(a) and math.isfinite(b)):
            raise argparse.ArgumentTypeError(f"{name}: expected LOW:HIGH in m, got {axis!r}")
        if b < a:
            raise argparse.ArgumentTypeError(f"{name}: {b:g} is below {a:g}")
        low.append(a)
        high.append(b)
    return (low[0], low[1], low[2]), (high[0], high[1], high[2])


_NEGATIVE = re.compile(r"^-\.?[0-9]")


def _take_negative_values(parser: argparse.ArgumentParser, options: tuple[str, ...]) -> None:
    """`--region -0.4:0.8,...`: argparse takes a word starting with a minus for an option
    unless it is a plain negative number, so the box of a region behind the agent was
    "expected one argument". The word after one of `options` that starts like a negative
    number is joined to it (`--region=-0.4:0.8,...`, which argparse reads as its value)
    before this subcommand's arguments are parsed."""
    parse = parser.parse_known_args

    def joined(args: Any = None, namespace: Any = None) -> Any:
        words = list(sys.argv[1:] if args is None else args)
        out: list[str] = []
        k = 0
        while k < len(words):
            if words[k] in options and k + 1 < len(words) and _NEGATIVE.match(words[k + 1]):
                out.append(f"{words[k]}={words[k + 1]}")
                k += 2
                continue
            if words[k] == "--":
                out.extend(words[k:])
                break
            out.append(words[k])
            k += 1
        return parse(out, namespace)

    parser.parse_known_args = joined  # type: ignore[method-assign]


def _targets(args: argparse.Namespace, folder: Path) -> tuple[str, list[MapTarget]]:
    """What to build: (what the user named, in words; the maps)."""
    from compiler.andor.load import load_spec
    from compiler.base.resources import specs_dir
    from compiler.bodies.agents import load_agent_models
    from compiler.reach.map_targets import spec_targets, type_spec

    target = Path(args.target)
    if target.is_file():
        spec_path, named, whole = target, f"spec {args.target}", False
    elif "/" not in args.target and (specs_dir() / f"{args.target}.asm").is_file():
        spec_path, named, whole = type_spec(args.target, folder), f"type {args.target}", True
    else:
        shipped = ", ".join(sorted(p.stem for p in specs_dir().glob("*.asm")))
        raise UsageError(f"{args.target} is neither a spec file nor a shipped agent type "
                         f"({shipped})")
    spec = load_spec(spec_path, args.include)
    if not spec.agents:
        raise UsageError(f"{args.target} declares no agent to map")
    if args.samples is not None:
        from compiler.base.defaults import MAX_SAMPLES

        if args.samples > MAX_SAMPLES:
            raise UsageError(f"--samples must be at most {MAX_SAMPLES:,} (as the setting)")
        spec = spec.model_copy(update={"settings": spec.settings.model_copy(
            update={"samples": args.samples})})
    loaded = load_agent_models(spec)
    placements = []
    if args.vary:
        from compiler.layout.vary import VaryError, parse_vary, placed

        if whole:
            raise UsageError("--vary maps a spec's poses from each placement: give a spec")
        try:
            vary = parse_vary(args.vary, spec)
        except VaryError as error:
            raise UsageError(str(error)) from None
        placements = [placed(spec, vary.agent, where) for where in vary.candidates()]
    targets = spec_targets(spec, loaded, args.resolution, region=args.region, reach=whole,
                           chunk=args.chunk, placements=placements)
    if not targets:
        raise UsageError(f"{args.target}: no pose of its tasks to map (give --region)")
    from compiler.reach.map_file import MAX_VOXELS

    for t in targets:
        if t.grid.size * len(t.model.tcps) > MAX_VOXELS:
            raise UsageError(f"a map of {t.model.type_name} at {args.resolution * 100:g} cm is "
                             f"{t.grid.shape} voxels, beyond the {MAX_VOXELS:,} a compile "
                             "reads: a coarser --resolution or a smaller --region")
    return named, targets


def _output(args: argparse.Namespace, target: MapTarget, names: list[str]) -> Path:
    """Where a map goes: -o FILE (for several, a folder of TYPE.zarr, or TYPE-AGENT.zarr where
    agents of one type have models of their own), else the cache."""
    if args.output is None:
        return target.cache_path
    out = Path(args.output)
    if len(names) == 1:
        return out
    name = target.model.type_name
    if names.count(name) > 1:
        name = f"{name}-{target.agents[0]}"
    return out / f"{name}.zarr"


def _lock_target(args: argparse.Namespace, target: MapTarget, path: Path) -> Path:
    """What a build locks (compiler.base.lock): its -o store; in the cache, every map of this
    model, sampling and resolution at once, since a build there may grow one into another."""
    if args.output is not None:
        return path
    return path.with_name(f"{target.model.type_name}-{target.identity.digest}-"
                          f"{target.grid.resolution * 1000:g}mm")


def _reuse(args: argparse.Namespace, target: MapTarget, path: Path
           ) -> tuple[MapTarget, Path]:
    """What to build and where, keeping what is stored (compiler.reach.map_regrid): the store
    of this very grid; else a stored map of this model and sampling on another grid that holds
    every voxel needed, built on; else one grown to hold both. Only the chunks the store
    lacks are computed then."""
    from dataclasses import replace

    from compiler.reach.map_regrid import chunks_in, covers, existing, grow, merged, same_but_grid

    if args.output is not None:
        candidates = [path]
    else:
        family = _lock_target(args, target, path).name
        candidates = [path, *sorted(p for p in path.parent.glob(f"{family}-*.zarr")
                                    if p != path)]
    stored: list[tuple[Path, Grid]] = []
    for candidate in candidates:
        have = existing(candidate)
        old = same_but_grid(have, target.identity, target.grid, target.model) \
            if have is not None else None
        if old is None:
            continue
        if old == target.grid:
            return target, candidate
        stored.append((candidate, old))
    for candidate, old in stored:
        if covers(old, target.grid):
            return replace(target, grid=old,
                           chunks=chunks_in(old, target.grid, target.chunks)), candidate
    if not stored:
        return target, path
    candidate, old = stored[0]
    grid = merged(old, target.grid)
    from compiler.reach.map_file import MAX_VOXELS, MapError

    if grid.size * len(target.model.tcps) > MAX_VOXELS:
        raise MapError(f"{candidate} holds a map of another grid; grown to hold this one too "
                       f"it would be {grid.shape} voxels, beyond the {MAX_VOXELS:,} a compile "
                       "reads: write to another file")
    grown = replace(target, grid=grid, chunks=chunks_in(grid, target.grid, target.chunks))
    destination = path if args.output is not None else grown.cache_path
    grow(candidate, destination, target.identity, old, grid, target.model)
    return grown, destination


def cmd_map(args: argparse.Namespace) -> int:
    from compiler.base.cluster import ClusterError, dask_client, describe
    from compiler.base.lock import LockError, exclusive
    from compiler.reach.map_build import build_map, storage_chunk
    from compiler.reach.map_file import MapError, prepare_store
    from compiler.report.progress import ProgressBar

    scheduler = remote_scheduler(args)
    with tempfile.TemporaryDirectory(prefix="rolecast-map-") as folder:
        named, targets = _targets(args, Path(folder))
    names = [t.model.type_name for t in targets]
    outputs = [_output(args, t, names) for t in targets]
    for path in outputs:
        path.parent.mkdir(parents=True, exist_ok=True)

    def waiting(path: Path) -> Callable[[str], None]:
        return lambda who: print(f"rolecast: {path} is being built by {who}: waiting for it to "
                                 "finish", file=sys.stderr, flush=True)

    try:
        with contextlib.ExitStack() as locks:
            # Every store locked before any is touched, in one order: two runs never wait on
            # each other's second lock.
            held = {_lock_target(args, t, p): p for t, p in zip(targets, outputs, strict=True)}
            for lock in sorted(held):
                locks.enter_context(exclusive(lock, waiting(held[lock])))
            plans = [_reuse(args, t, p) for t, p in zip(targets, outputs, strict=True)]
            for target, path in plans:
                prepare_store(path, target.identity, target.grid, target.model.type_name,
                              target.model.source, storage_chunk(target.grid))
            with dask_client(scheduler, args.workers) as client:
                print(f"mapping {named} on {describe(client)}", flush=True)
                for target, path in plans:
                    _build(target, path, client, build_map, ProgressBar)
    except ClusterError as error:
        raise UsageError(str(error)) from None
    except (MapError, LockError) as error:
        print(f"rolecast: error: {shown(str(error))}", file=sys.stderr)
        return ExitCode.INVALID
    return ExitCode.OK


def _build(target: MapTarget, path: Path, client: Any, build_map: Any, bar_type: Any) -> None:
    label = f"map {target.model.type_name}"
    with bar_type() as bar:
        def progress(done: int, total: int, voxels: int) -> None:
            bar(label, done, total)

        summary = build_map(path, target.model, target.identity, target.grid, client, progress,
                            target.chunks)
    resumed = f", {summary.resumed} of them found built" if summary.resumed else ""
    print(f"{label}: {summary.voxels} voxels in {summary.chunks} chunks{resumed} "
          f"({target.grid.resolution * 100:g} cm grid {target.grid.shape}, "
          f"{summary.seconds:.1f} s, {summary.rate:.1f} voxels/s) written to {path}", flush=True)


def add_map_commands(sub: Any) -> None:
    """Register `map` and `layout` with the subcommands."""
    map_ = sub.add_parser(
        "map", help="build reachability maps (D of eq. 2 on a voxel grid) on a Dask cluster",
        description="Compute D of eq. (2) at every voxel centre of a grid in an agent's own "
        "frame, exactly as the compile computes it at a pose, and store it as a Zarr map: a "
        "compile reads D from the maps its spec names (`settings { map ... }`), `rolecast "
        "layout` from those in the cache too. For a shipped agent type the default region is "
        "its whole reach; for a spec, around the poses its tasks use. A killed build continues "
        "where it stopped when run again.")
    map_.add_argument("target", metavar="AGENT_TYPE_OR_SPEC",
                      help="a shipped agent type (panda, worker) or a .asm spec")
    map_.add_argument("--region", type=region, default=None, metavar="x0:x1,y0:y1,z0:z1",
                      help="the box to map, m, in the agent's frame (default: see above); it "
                      "may start with a minus: --region -0.4:0.8,-0.3:0.3,0:0.5")
    _take_negative_values(map_, ("--region",))
    map_.add_argument("--resolution", type=length, default=RESOLUTION,
                      help="voxel size, e.g. 5cm (default 5cm)")
    map_.add_argument("--samples", type=positive_int, default=None,
                      help="N of eq. (2) (default: the spec's `samples` setting)")
    map_.add_argument("--chunk", type=chunk_size, default=8,
                      help="voxels along each axis of a chunk, the unit of work and of "
                      "resuming (default 8)")
    map_.add_argument("-o", "--output", default=None, metavar="FILE",
                      help="the map (a .zarr folder; for a spec with several models, a folder "
                      "of TYPE.zarr maps); default: the cache, where `rolecast layout` finds "
                      "it (a compile reads the maps its spec names with `settings { map ... }`)")
    map_.add_argument("--vary", nargs="+", default=None, metavar="AGENT.base COORD=FROM:TO:STEP",
                      help="for a spec: also the voxels around its poses from each of these "
                      "placements (as `rolecast layout --vary` takes them)")
    add_cluster_options(map_)
    map_.add_argument("--include", action="append", default=[], metavar="DIR",
                      help="a folder the spec's imports may come from")
    map_.set_defaults(run=cmd_map)
    add_layout_command(sub)


def cmd_layout(args: argparse.Namespace) -> int:
    from compiler.base.cluster import ClusterError, dask_client, describe
    from compiler.cli.common import console, load_checked
    from compiler.layout.heatmap import heat_table, write_png
    from compiler.layout.search import layout_maps, ranked, search
    from compiler.layout.vary import VaryError, parse_vary
    from compiler.report.progress import ProgressBar

    scheduler = remote_scheduler(args)
    if args.output is not None:
        from compiler.base.atomic import check_writable

        check_writable(args.output)
    loaded = load_checked(args.spec, args.include, assembly=True)
    spec, graph = loaded.spec, loaded.graph
    try:
        vary = parse_vary(args.vary, spec)
    except VaryError as error:
        raise UsageError(str(error)) from None
    maps = layout_maps(spec, use_cache=not args.no_cache)
    out = console()
    try:
        with dask_client(scheduler, args.workers) as client:
            count = len(vary.candidates())
            print(f"placing {vary.agent}: {count} placement{'s' if count != 1 else ''} on "
                  f"{describe(client)}, D from {len(maps)} map{'s' if len(maps) != 1 else ''}",
                  flush=True)
            with ProgressBar() as bar:
                outcomes = search(spec, graph, vary, maps, client, time_limit=args.time_limit,
                                  progress=lambda done, total: bar("placements", done, total))
    except ClusterError as error:
        raise UsageError(str(error)) from None
    best = ranked(outcomes, spec.settings.objective)
    _print_best(out, spec, vary, best, args.top)
    out.print(heat_table(vary, outcomes))
    _print_why(out, outcomes)
    if args.output is not None:
        write_png(vary, outcomes, args.output)
        out.print(f"heat map written to {args.output}")
    return ExitCode.OK if any(o.feasible for o in outcomes) else ExitCode.INVALID


def _where(where: dict[str, float]) -> str:
    return " ".join(f"{k}={v:g}" for k, v in where.items())


def _print_best(out: Any, spec: Any, vary: Any, best: Any, top: int) -> None:
    from rich.table import Table

    from compiler.layout.vary import spec_value

    own = {a.name: spec_value(spec, vary.agent, a.name) for a in vary.axes}
    table = Table(title=f"best placements of {vary.agent}.base (the spec's: {_where(own)})")
    for name in ("", *(a.name for a in vary.axes), "cost", "makespan (s)", "D from maps",
                 "solver"):
        table.add_column(name, justify="right")
    for rank, outcome in enumerate(best[:top], 1):
        # A placement's plan less than OPTIMAL says so: its cost may rank it above a better one.
        table.add_row(str(rank), *(f"{outcome.where[a.name]:g}" for a in vary.axes),
                      f"{outcome.cost:.3f}", f"{outcome.makespan:.1f}",
                      f"{outcome.from_map} of {outcome.from_map + outcome.exact}",
                      "optimal" if outcome.status == "OPTIMAL" else
                      f"{outcome.status} (degraded)" if outcome.status == "HEURISTIC" else
                      f"{outcome.status} (not proven optimal)")
    if best:
        out.print(table)
    else:
        out.print(f"no placement of {vary.agent}.base has a feasible plan")


def _print_why(out: Any, outcomes: Any) -> None:
    """Why each infeasible placement is (grouped where the reasons are the same), and where D
    was computed because no map answered."""
    grouped: dict[tuple[str, ...], list[str]] = {}
    for outcome in outcomes:
        if not outcome.feasible:
            grouped.setdefault(outcome.why, []).append(_where(outcome.where))
    for why, places in grouped.items():
        out.print(f"infeasible at {', '.join(places)}:", highlight=False)
        for line in why:
            out.print(f"  {line}", highlight=False)
    exact = sorted({n for o in outcomes for n in o.outside})
    if exact:
        out.print(f"D computed exactly where no map answers ({len(exact)} cases, e.g. "
                  f"{exact[0]}); `rolecast map SPEC --region ...` maps them", highlight=False)


def add_layout_command(sub: Any) -> None:
    layout = sub.add_parser(
        "layout", help="the plan's cost for each candidate base placement of an agent, on a "
        "Dask cluster",
        description="Compile the spec once per placement of AGENT's base (every combination "
        "of the ranges), each placement a task on a Dask cluster; print the best placements, a "
        "heat map of the cost over the varied coordinates, and why the infeasible ones are. No "
        "map is needed: D is read from the reachability maps where one answers (the spec's "
        "`map` setting and the cache's; `rolecast map SPEC --vary ...` builds them) and "
        "computed exactly elsewhere, as a compile computes it.")
    layout.add_argument("spec", metavar="SPEC", help="a .asm spec")
    layout.add_argument("--vary", nargs="+", required=True,
                        metavar="AGENT.base COORD=FROM:TO:STEP",
                        help="the agent and the ranges of x, y, z (m, world frame) and yaw "
                        "(deg), e.g. --vary operator.base x=0.8:1.4:0.05 yaw=150:210:30")
    layout.add_argument("-o", "--output", default=None, metavar="FILE.png",
                        help="also write the heat map as a PNG")
    layout.add_argument("--top", type=positive_int, default=5,
                        help="best placements listed (default 5)")
    layout.add_argument("--time-limit", type=positive_seconds, default=None,
                        help="seconds for the solver per placement (default: the spec's)")
    layout.add_argument("--no-cache", action="store_true",
                        help="read only the maps the spec names (not the cache's)")
    add_cluster_options(layout)
    layout.add_argument("--include", action="append", default=[], metavar="DIR",
                        help="a folder the spec's imports may come from")
    layout.set_defaults(run=cmd_layout)
