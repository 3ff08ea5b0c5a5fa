"""Which reachability maps a compile reads: the spec's own (`settings { map "..." }`) and the
cache's (`rolecast map` without `-o` puts them there).

A map the spec names is checked against the spec's agents before any IK runs: one that cannot be
read, or that fits no agent's model and sampling, is an error at its `map` setting, saying what
differs. A map in the cache is used where it fits and ignored where it does not (it may be of
another model or other settings); one that cannot be read is passed over as an unreadable cache
entry is.
"""

from __future__ import annotations

import shutil
from collections.abc import Mapping
from pathlib import Path

from compiler.base.diagnostics import Collector
from compiler.bodies.agents import LoadedAgent
from compiler.bodies.ik_settings import LoopSettings, Tolerances
from compiler.language.spec import Spec
from compiler.reach.cache import default_directory
from compiler.reach.map_file import MapError, ReachMap, mismatch, read_attributes, read_map
from compiler.reach.map_grid import MapIdentity

MAPS = "maps"
"""The cache's folder of maps, beside its reachability entries."""


def maps_directory(root: str | Path | None = None) -> Path:
    return (Path(root) if root is not None else default_directory()) / MAPS


def agent_identities(spec: Spec, loaded: Mapping[str, LoadedAgent]) -> dict[str, MapIdentity]:
    """The identity each agent's map must have: its model, TCPs and the spec's sampling."""
    s = spec.settings
    return {name: MapIdentity.of(entry.agent.kind, entry.urdf, entry.tcps, s.reach_radius,
                                 s.samples, s.step, s.seed, Tolerances(), LoopSettings())
            for name, entry in loaded.items()}


def spec_maps(spec: Spec, loaded: Mapping[str, LoadedAgent]) -> list[ReachMap]:
    """The maps the spec names, each read and fitted to an agent, or a SpecError at its line."""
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
            found.append(reach_map)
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


def cached_maps(identities: Mapping[str, MapIdentity],
                directory: str | Path | None = None) -> list[ReachMap]:
    """Every readable map in the cache's folder of maps that fits one of these identities, by
    name (only their metadata is read to choose)."""
    folder = Path(directory) if directory is not None else maps_directory()
    if not folder.is_dir():
        return []
    found: list[ReachMap] = []
    for path in sorted(folder.glob("*.zarr")):
        try:
            have = MapIdentity.model_validate(read_attributes(path).get("identity"))
            if all(mismatch(have, want) is not None for want in identities.values()):
                continue
            found.append(read_map(path))
        except (MapError, ValueError):
            continue  # a damaged or foreign entry of the cache: not used, as a bad cache entry
    return found
