"""The on-disk cache of reachability indices: computed once per model, TCP, pose and sampling.

Section III.B of the paper: computing reachability "is considerably expensive and the best
approach would be to compute the map offline once, then save the values for future use". An entry
is one JSON file named by the hash of everything that changes its answer (compiler/reach/problem.py
builds the key). A file that cannot be read, parsed or matched to its key is a miss: it is rebuilt
and replaced, never trusted and never fatal; an entry is read as any input is
(compiler.base.safe_read: a regular file of bounded size), so a FIFO or a link to /dev/zero planted
in its place costs a recomputation, never a hang. Entries are written atomically
(compiler.base.atomic), so a killed process leaves either the old entry or the new one.
"""

from __future__ import annotations

import contextlib
import json
import os
import warnings
from pathlib import Path
from typing import Any

import platformdirs

from compiler.base.atomic import WriteError, write_text_atomic
from compiler.base.safe_read import CACHE_LIMIT, JSONError, ReadError, load_json, read_bytes

ENV_DIR = "ROLECAST_CACHE_DIR"
"""Overrides the cache directory (tests and CI point it at a temporary one)."""

FORMAT = 1
"""Version of the entry layout below; a different one is a miss."""


class CacheWarning(UserWarning):
    """The cache cannot be written: nothing is lost but time (every run computes afresh), so a
    warning, once per cache, never an error (the `rolecast` command prints it in one line)."""


def default_directory() -> Path:
    """$ROLECAST_CACHE_DIR, else the user cache directory ($XDG_CACHE_HOME/rolecast on Linux)."""
    override = os.environ.get(ENV_DIR)
    if override:
        return Path(override).expanduser()
    return Path(platformdirs.user_cache_dir("rolecast", appauthor=False))


class ReachCache:
    """Reachability entries under `directory/reach/`, one `<key>.json` each."""

    def __init__(self, directory: str | Path | None = None) -> None:
        root = Path(directory) if directory is not None else default_directory()
        self.directory = root / "reach"
        self._warned = False

    def path(self, key: str) -> Path:
        return self.directory / f"{key}.json"

    def get(self, key: str) -> dict[str, Any] | None:
        """The stored value for `key`, or None when absent, unreadable, truncated or not its own."""
        try:
            entry = load_json(read_bytes(self.path(key), limit=CACHE_LIMIT, what="a cache entry"))
        except (ReadError, JSONError):
            return None  # absent, a FIFO, a device, a link loop, too big, not JSON: a miss
        if (not isinstance(entry, dict) or entry.get("format") != FORMAT
                or entry.get("key") != key or not isinstance(entry.get("value"), dict)):
            return None
        value: dict[str, Any] = entry["value"]
        return value

    def put(self, key: str, value: dict[str, Any]) -> bool:
        """Store atomically (compiler.base.atomic); False (and nothing raised) when the
        directory is not writable."""
        text = json.dumps({"format": FORMAT, "key": key, "value": value}, sort_keys=True)
        try:
            # Owner-only: what another user could put here would be read as our results.
            self.directory.mkdir(mode=0o700, parents=True, exist_ok=True)
            write_text_atomic(self.path(key), text, private=True)
            return True
        except OSError as error:  # WriteError, or a directory that cannot be made
            if not self._warned:
                self._warned = True
                reason = (error.strerror or str(error)).lower() if not isinstance(
                    error, WriteError) else error.reason
                warnings.warn(CacheWarning(
                    f"the reachability cache {self.directory} cannot be written ({reason}): "
                    f"every run computes afresh; set {ENV_DIR} to a folder you can write"),
                    stacklevel=2)
            return False

    def clear(self) -> int:
        """Remove every entry (and stray temporary file); the number of entries removed."""
        removed = 0
        if not self.directory.is_dir():
            return 0
        for file in self.directory.glob("*.json"):
            with contextlib.suppress(OSError):
                file.unlink()
                removed += not file.name.startswith(".tmp-")
        for file in [*self.directory.glob(".tmp-*"), *self.directory.glob(".*.json.*.tmp")]:
            with contextlib.suppress(OSError):
                file.unlink()
        return removed

    def __len__(self) -> int:
        if not self.directory.is_dir():
            return 0
        return sum(1 for f in self.directory.glob("*.json") if not f.name.startswith(".tmp-"))
