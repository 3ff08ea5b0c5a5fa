"""Which reachability maps are read: a compile reads the spec's own (`settings { map "..." }`)
and no other; `rolecast layout` reads the cache's too (`rolecast map` without `-o` puts them
there).

Why a compile never reads the cache's maps: D read from a map is interpolated, not the exact D,
so a compile that read whatever the cache held gave other numbers after a `rolecast map` than
before it (issue 22: 3.704, then 3.711 for the same spec, and `verify --spec --no-cache`
reported 10 violations). The spec names the maps its numbers come from; the same spec and the
same map files give the same plan whatever the cache holds. A layout search is a use of maps by
its nature (compiler.layout.search), so it reads both.

A map the spec names is checked against the spec's agents before any IK runs: one that cannot be
read, or that fits no agent's model and sampling, is an error at its `map` setting, saying what
differs. Every map that fits is then checked against the exact computation at a few of its voxel
centres (compiler.reach.map_check): for a map the spec names a disagreement is an error at its
setting as well, a map in the cache that disagrees is not used, with a one-line warning. A map
in the cache is used where it fits and ignored where it does not (it may be of another model or
other settings); one that cannot be read (damaged, or a FIFO, a device, a bomb among its files:
compiler.reach.zarr_bounded) is passed over as an unreadable cache entry is, with a warning.

What a plan records of a map (`reach_sources[].map`, its `label`): the name as the spec's `map`
setting writes it (relative to the spec's folder), or `<cache>/maps/NAME.zarr` for a map of the
cache's folder of maps (NAME carries the map's identity digest), never an absolute path of the
machine that compiled it.
"""

from __future__ import annotations

import shutil
import warnings
from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path

from compiler.base.diagnostics import Collector
from compiler.bodies.agents import LoadedAgent
from compiler.bodies.ik_settings import LoopSettings, Tolerances
from compiler.language.spec import Spec
from compiler.reach.cache import ReachCache, default_directory
from compiler.reach.map_check import Disagreement, MapWarning, disagreement, warn_refused
from compiler.reach.map_file import MapError, ReachMap, mismatch, read_attributes, read_map
from compiler.reach.map_grid import MapIdentity
from compiler.reach.problem import in_agent_frame, reach_problems

MAPS = "maps"
"""The cache's folder of maps, beside its reachability entries."""

CACHE_LABEL = "<cache>/" + MAPS
"""How a plan names the cache's folder of maps (its absolute path is the user's home)."""


def maps_directory(root: str | Path | None = None) -> Path:
    return (Path(root) if root is not None else default_directory()) / MAPS


def agent_identities(spec: Spec, loaded: Mapping[str, LoadedAgent]) -> dict[str, MapIdentity]:
    """The identity each agent's map must have: its model, TCPs and the spec's sampling."""
    s = spec.settings
    return {name: MapIdentity.of(entry.agent.kind, entry.urdf, entry.tcps, s.reach_radius,
                                 s.samples, s.step, s.seed, Tolerances(), LoopSettings())
            for name, entry in loaded.items()}


def spec_maps(spec: Spec, loaded: Mapping[str, LoadedAgent],
              cache: ReachCache | None = None) -> list[ReachMap]:
    """The maps the spec names, each read, fitted to an agent and checked against the exact
    computation (`cache`: where the checks' samples are kept), or a SpecError at its line.
    Each is labelled with its name as the spec writes it."""
    if not spec.settings.maps:
        return []
    errors = Collector()
    wanted = agent_identities(spec, loaded)
    found: list[ReachMap] = []
    for name, span in zip(spec.settings.maps, spec.settings.map_spans, strict=True):
        path = resolve(name, span.file)
        try:
            reach_map = read_map(path)
        except MapError as error:
            errors.error(span, f"cannot use map '{name}': {error}",
                         "build one with `rolecast map SPEC -o FILE`")
            continue
        reasons = {agent: mismatch(reach_map.identity, identity)
                   for agent, identity in wanted.items()}
        if any(reason is None for reason in reasons.values()):
            fits = [a for a, reason in reasons.items() if reason is None]
            wrong = _check(reach_map, spec, loaded, fits, cache)
            if wrong is None:
                found.append(replace(reach_map, path=name))
            else:
                errors.error(span, f"cannot use map '{name}': {wrong.reason()}",
                             "build it again: `rolecast map SPEC -o FILE`")
            continue
        same_model = [a for a, i in wanted.items()
                      if i.model_sha256 == reach_map.identity.model_sha256]
        agent = same_model[0] if same_model else next(iter(reasons), None)
        why = reasons[agent] if agent is not None else "the spec has no agents"
        errors.error(span, f"map '{name}' does not fit agent '{agent}': {why}",
                     "build it again for this spec: `rolecast map SPEC -o FILE`")
    errors.raise_if_any()
    return found


def clear_cached_maps(directory: str | Path | None = None) -> tuple[int, Path]:
    """Remove every map of the cache's folder of maps (`rolecast cache clear`): how many, and
    the folder."""
    folder = Path(directory) if directory is not None else maps_directory()
    removed = 0
    if folder.is_dir():
        for store in sorted(folder.iterdir()):
            if store.is_dir():
                shutil.rmtree(store, ignore_errors=True)
                removed += store.suffix == ".zarr"
    return removed, folder


def resolve(name: str, spec_file: str) -> Path:
    """A map's path as written, relative to the folder of the spec that names it."""
    path = Path(name).expanduser()
    if path.is_absolute() or spec_file.startswith("<"):
        return path
    return Path(spec_file).resolve().parent / path


def cached_maps(spec: Spec, loaded: Mapping[str, LoadedAgent],
                cache: ReachCache | None = None,
                directory: str | Path | None = None) -> list[ReachMap]:
    """Every readable map in the cache's folder of maps that fits one of the spec's agents, by
    name (only their metadata is read to choose), and agrees with the exact computation (one
    that does not is said in a warning and passed over). Each is labelled
    `<cache>/maps/NAME.zarr`. Read by `rolecast layout`, never by a compile."""
    folder = Path(directory) if directory is not None else maps_directory()
    if not folder.is_dir():
        return []
    identities = agent_identities(spec, loaded)
    found: list[ReachMap] = []
    for path in sorted(folder.glob("*.zarr")):
        try:
            have = MapIdentity.model_validate(read_attributes(path).get("identity"))
            fits = [a for a, want in identities.items() if mismatch(have, want) is None]
            if not fits:
                continue
            reach_map = read_map(path)
        except (MapError, ValueError) as error:
            # A damaged entry of the cache: not used, as a bad cache entry, and said in a line.
            warnings.warn(MapWarning(f"map '{CACHE_LABEL}/{path.name}' not used: "
                                     f"{str(error).splitlines()[0]}"), stacklevel=2)
            continue
        label = f"{CACHE_LABEL}/{path.name}"
        wrong = _check(reach_map, spec, loaded, fits, cache)
        if wrong is not None:
            warn_refused(label, wrong)
            continue
        found.append(replace(reach_map, path=label))
    return found


def _check(reach_map: ReachMap, spec: Spec, loaded: Mapping[str, LoadedAgent],
           agents: list[str], cache: ReachCache | None) -> Disagreement | None:
    """compiler.reach.map_check.disagreement of a map with the agents it fits, sampled at the
    cells of their poses (in each agent's frame) first."""
    served = {name: loaded[name] for name in agents}
    centres = [in_agent_frame(p)[0] for p in reach_problems(spec, served) if p.rpy is None]
    return disagreement(reach_map, served[agents[0]], centres, cache)
