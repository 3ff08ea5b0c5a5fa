"""The run log: an append-only JSON-lines record of an execution, so a killed run loses nothing.

Line 1 is a header naming the plan by the hash of its content; every later line is one event of
the Session, written (flushed and fsynced) *before* the Session applies it. A run killed at any
instant therefore leaves a log whose complete lines are events that happened, in order, followed
at worst by one torn line; `--resume` keeps the valid prefix, cuts the tear off, replays the prefix
and carries on. A log is never overwritten: creating one where a log exists is refused, and a log
whose header names another plan is refused before a byte of it changes.

The hash is over a canonical form of the plan's JSON (sorted keys, no spaces), not over the file's
bytes: re-indenting a plan file does not orphan its log, changing one number does.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

from compiler.execute import Event, Replan, ReplayError, Session, WorkerSim
from compiler.plan_view import view_from_dict

LOG_FORMAT = "rolecast-run-log"
LOG_VERSION = 1


class RunLogError(Exception):
    """A problem with a run log that the user can fix (wrong log, log in the way): exit 1."""


class LogMismatch(RunLogError):
    """The log belongs to another plan (or to another version of this one)."""


class LogExists(RunLogError):
    """A fresh run would overwrite an existing log."""


def plan_hash(data: Mapping[str, Any]) -> str:
    """sha256 of the plan's canonical JSON: the identity a log is bound to."""
    text = json.dumps(data, sort_keys=True, separators=(",", ":"), ensure_ascii=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def default_log_path(plan_path: str | os.PathLike[str]) -> Path:
    """`NAME.plan.log` beside `NAME.plan.json` (a spec `NAME.asm` gets `NAME.plan.log` too)."""
    path = Path(plan_path)
    name = path.name
    for suffix in (".plan.json", ".json", ".asm"):
        if name.endswith(suffix):
            return path.with_name(name[: -len(suffix)] + ".plan.log")
    return path.with_name(name + ".plan.log")


def _encode(record: Mapping[str, Any]) -> bytes:
    return (json.dumps(record, separators=(",", ":"), allow_nan=False) + "\n").encode("utf-8")


@dataclass
class LogContents:
    """What a log file holds, up to its first damaged line."""

    header: dict[str, Any]
    events: list[Event]
    valid_bytes: int
    """Length of the valid prefix (header and whole, well-formed event lines)."""
    damage: str | None = None
    """What was wrong after the valid prefix (None: the file ends cleanly)."""
    dropped_bytes: int = 0


def read_log(path: str | os.PathLike[str]) -> LogContents:
    """Parse a log, stopping at the first line that is torn, not JSON, or out of sequence."""
    raw = Path(path).read_bytes()
    newline = raw.find(b"\n")
    if newline < 0:
        raise RunLogError(f"{path}: not a rolecast run log (no complete header line)")
    try:
        header = json.loads(raw[:newline])
    except ValueError as error:
        raise RunLogError(f"{path}: not a rolecast run log (header: {error})") from None
    if not isinstance(header, dict) or header.get("format") != LOG_FORMAT:
        raise RunLogError(f"{path}: not a rolecast run log (no '{LOG_FORMAT}' header)")
    if header.get("version") != LOG_VERSION:
        raise RunLogError(
            f"{path}: run log version {header.get('version')!r}; this rolecast reads {LOG_VERSION}"
        )
    events: list[Event] = []
    offset = newline + 1
    damage: str | None = None
    while offset < len(raw):
        end = raw.find(b"\n", offset)
        line_no = len(events) + 2
        if end < 0:
            damage = f"line {line_no} is incomplete (the run was killed while writing it)"
            break
        try:
            event = json.loads(raw[offset:end])
        except ValueError:
            damage = f"line {line_no} is not valid JSON"
            break
        if not isinstance(event, dict) or event.get("n") != len(events) or "type" not in event:
            damage = f"line {line_no} is not event number {len(events)}"
            break
        events.append(event)
        offset = end + 1
    return LogContents(header, events, offset, damage, len(raw) - offset if damage else 0)


def check_log(path: str | os.PathLike[str], digest: str) -> LogContents:
    """Read the log of the run to resume and make sure it is this plan's; changes nothing."""
    target = Path(path)
    if not target.is_file():
        raise RunLogError(f"{target}: no run log to resume (run without --resume to start)")
    contents = read_log(target)
    found = contents.header.get("plan_sha256")
    if found != digest:
        raise LogMismatch(
            f"{target} belongs to another plan (its plan hash is {str(found)[:12]}…, "
            f"this plan's is {digest[:12]}…); nothing was changed. Pass --log to use "
            "another file, or remove this one to start again"
        )
    return contents


@dataclass
class RunLog:
    """An open log, positioned at its end; every `append` is on disk when it returns."""

    path: Path
    _file: IO[bytes] = field(repr=False)

    @classmethod
    def create(cls, path: str | os.PathLike[str], header: Mapping[str, Any]) -> RunLog:
        """A new log; refuses (LogExists) when the file is there, whatever it holds."""
        target = Path(path)
        if target.is_dir():
            raise RunLogError(f"cannot write {target}: it is a directory")
        try:
            handle = open(target, "xb")
        except FileExistsError:
            raise LogExists(
                f"{target} exists: pass --resume to continue that run, "
                "or remove the file to start again"
            ) from None
        except OSError as error:  # a folder missing or not writable: the user's to fix
            raise RunLogError(f"cannot write {target}: "
                              f"{(error.strerror or str(error)).lower()}") from None
        log = cls(target, handle)
        log._write(_encode({"format": LOG_FORMAT, "version": LOG_VERSION, **header}))
        _fsync_dir(target.parent)
        return log

    @classmethod
    def reopen(cls, path: str | os.PathLike[str], contents: LogContents) -> RunLog:
        """The log of a killed run, cut back to its valid prefix, open for appending.

        Call it only once `check_log` has accepted the file and the prefix has replayed: until
        then the file is left exactly as it was found.
        """
        target = Path(path)
        handle = open(target, "r+b")
        if contents.damage is not None:
            handle.truncate(contents.valid_bytes)
            os.fsync(handle.fileno())
        handle.seek(0, os.SEEK_END)
        return cls(target, handle)

    def append(self, event: Mapping[str, Any]) -> None:
        self._write(_encode(event))

    def _write(self, data: bytes) -> None:
        self._file.write(data)
        self._file.flush()
        os.fsync(self._file.fileno())

    def close(self) -> None:
        if not self._file.closed:
            self._file.close()


def _fsync_dir(directory: Path) -> None:
    """Make the new file's directory entry durable too (a no-op where that is not possible)."""
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


@dataclass
class RunStart:
    """A Session ready to drive, its log open, and what the user should be told about it."""

    session: Session
    log: RunLog
    notes: list[str]


def open_run(
    data: Mapping[str, Any],
    *,
    plan_path: str,
    log_path: str | os.PathLike[str],
    resume: bool,
    sim: WorkerSim,
    seed: int | None,
    replan: Replan | None,
    name: str | None = None,
) -> RunStart:
    """Start a run, or continue a killed one from its log with nothing lost and nothing twice.

    A resumed run takes its seed and worker simulation from the log's header, not from the
    command line: they decide the events, and the rest of the run must be the one that was cut.
    """
    digest = plan_hash(data)
    view = view_from_dict(data, name or Path(plan_path).name)
    target = Path(log_path)
    if not resume:
        log = RunLog.create(target, {"plan_sha256": digest, "plan": plan_path,
                                     "seed": 0 if seed is None else seed, "sim": sim.to_dict()})
        session = Session(view, sim=sim, seed=0 if seed is None else seed, replan=replan, log=log)
        return RunStart(session, log, [])
    contents = check_log(target, digest)
    header = contents.header
    logged_seed = int(header.get("seed", 0))
    notes: list[str] = []
    if seed is not None and seed != logged_seed:
        notes.append(f"resuming with the log's seed {logged_seed} (not {seed})")
    logged_sim = WorkerSim.from_dict(header.get("sim", {}))
    if logged_sim != sim:
        how = "simulated worker" if logged_sim.enabled else "manual acknowledgements"
        notes.append(f"resuming with the log's {how} and its settings")
    session = Session(view, sim=logged_sim, seed=logged_seed, replan=replan)
    try:
        session.replay(contents.events)
    except (ReplayError, KeyError, TypeError, ValueError) as error:
        raise RunLogError(f"{target}: the log does not fit the plan ({error}); nothing was "
                          "changed") from None
    if contents.damage is not None:
        notes.append(f"{target}: {contents.damage}; kept the {len(contents.events)} events "
                     f"before it and dropped {contents.dropped_bytes} bytes")
    log = RunLog.reopen(target, contents)
    session.log = log
    notes.append(f"resumed from {target}: {len(contents.events)} events replayed, "
                 f"simulated time {session.clock:.1f} s")
    return RunStart(session, log, notes)
