"""The run log: an append-only JSON-lines record of an execution, so a killed run loses nothing.

Line 1 is a header naming the plan by the hash of its content; every later line is one event of
the Session, written (flushed and fsynced) *before* the Session applies it. A run killed at any
instant therefore leaves a log whose complete lines are events that happened, in order, followed
at worst by one torn line; `--resume` keeps the valid prefix, cuts the tear off, replays the prefix
and carries on. A log is never overwritten: creating one where a log exists is refused, and a log
whose header names another plan is refused before a byte of it changes.

The hash is over a canonical form of the plan's JSON (sorted keys, no spaces), not over the file's
bytes: re-indenting a plan file does not orphan its log, changing one number does.

One writer per log: a run holds an exclusive lock (flock) on its log from the moment it opens it
until it ends, and a second `rolecast run` on the same log is refused with one line. A damaged
line in the middle of a log (a disk error, a hand edit) does not cost the events after it: when
the later lines carry on the numbering, the bad line is skipped with a warning naming it; when
an event is missing (the later lines cannot be replayed without it) the resume is refused,
nothing changed, with how to repair. A log of 0 bytes (a run killed before its first line) holds
no run and is taken over by the next one.
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import os
import stat
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

from compiler.base.atomic import WriteError, fsync_directory
from compiler.base.defaults import MAX_CYCLES
from compiler.base.formats import FormatError, VersionedJSON
from compiler.base.safe_read import LOG_LIMIT, JSONError, ReadError, load_json, read_bytes
from compiler.execution.allocation import Replan
from compiler.execution.events import Event, ReplayError, WorkerSim
from compiler.execution.session import Session
from compiler.plan.model import Plan

LOG_FORMAT = "rolecast-run-log"
LOG_VERSION = 1
LOG_FILE = VersionedJSON(
    LOG_FORMAT, LOG_VERSION, not_json="not a rolecast run log (header: {error})",
    not_this=f"not a rolecast run log (no '{LOG_FORMAT}' header)",
    other_version=f"run log version {{found!r}}; this rolecast reads {LOG_VERSION}")


class RunLogError(Exception):
    """A problem with a run log that the user can fix (wrong log, log in the way): exit 1."""


class LogMismatch(RunLogError):
    """The log belongs to another plan (or to another version of this one)."""


class LogExists(RunLogError):
    """A fresh run would overwrite an existing log."""


class LogInUse(RunLogError):
    """Another run holds the log."""


def log_in_the_way(path: str | os.PathLike[str]) -> bool:
    """True when a fresh run may not start at `path`: something is there that is not an empty
    log (a 0-byte file is what a run killed before its first line leaves, and holds no run)."""
    try:
        info = os.stat(path)
    except FileNotFoundError:
        return os.path.lexists(path)  # a dangling link: in the way too
    except OSError:
        return True
    return not (stat.S_ISREG(info.st_mode) and info.st_size == 0)


def exists_message(target: Path) -> str:
    return (f"{target} exists: pass --resume to continue that run, --overwrite to start a new "
            "one in its place, or --log - to keep no log")


def _lock(handle: IO[bytes], target: Path) -> None:
    """Hold the log for this run alone; released when the file is closed (or the run dies)."""
    try:
        fcntl.flock(handle.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        handle.close()
        raise LogInUse(f"{target} is in use by another run (one run writes a log at a time); "
                       "wait for it to end, or pass --log to use another file") from None
    except OSError as error:
        handle.close()
        raise RunLogError(f"{target}: cannot lock the run log ({error.strerror})") from None


def _open_regular(target: Path) -> IO[bytes]:
    """The log opened for reading and writing, refused unless it is a regular file."""
    try:
        info = os.stat(target)
    except FileNotFoundError:
        raise RunLogError(f"{target}: no run log to resume (run without --resume to start)"
                          ) from None
    except OSError as error:
        raise RunLogError(f"{target}: cannot open the run log ({error.strerror})") from None
    if not stat.S_ISREG(info.st_mode):
        raise RunLogError(f"{target}: not a regular file, so not a run log")
    try:
        handle = open(target, "r+b")
    except OSError as error:
        raise RunLogError(f"{target}: cannot open the run log ({error.strerror})") from None
    if not stat.S_ISREG(os.fstat(handle.fileno()).st_mode):
        handle.close()
        raise RunLogError(f"{target}: not a regular file, so not a run log")
    return handle


def plan_hash(plan: Plan) -> str:
    """sha256 of the plan's canonical JSON: the identity a log is bound to (the same for the plan
    in memory and for the file it was written to)."""
    data = json.loads(plan.model_dump_json(by_alias=True))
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
    """What a log file holds: its events, and what was wrong with the lines that are not."""

    header: dict[str, Any]
    events: list[Event]
    valid_bytes: int
    """Where the last event line ends: what a resume keeps (a damaged tail is cut off)."""
    damage: str | None = None
    """What was wrong after the last event (None: the file ends cleanly)."""
    dropped_bytes: int = 0
    skipped: list[str] = field(default_factory=list)
    """Damaged lines between events, kept in the file and passed over: `line 7 is ...`."""
    gap: str | None = None
    """An event is missing before later ones: the log cannot be replayed as it is."""

    def header_lines_before_gap(self) -> int:
        """Lines up to the last event before the gap (the header and the events kept)."""
        return 1 + len(self.events) + len(self.skipped)


def _event_or_why(line: bytes, expected: int) -> tuple[Event | None, str, int | None]:
    """(event, '', n) for the next event; (None, why, n or None) for anything else."""
    try:
        event = load_json(line)
    except JSONError:
        return None, "is not valid JSON", None
    if not isinstance(event, dict) or "type" not in event:
        return None, "is not an event", None
    number = event.get("n")
    if type(number) is not int:
        return None, "is not a numbered event", None
    if number != expected:
        return None, f"is not event number {expected}", number
    return event, "", number


def parse_log(raw: bytes, path: str | os.PathLike[str]) -> LogContents:
    """The events of a log's bytes; damaged lines skipped when the numbering carries on."""
    newline = raw.find(b"\n")
    if newline < 0:
        raise RunLogError(f"{path}: not a rolecast run log (no complete header line)")
    try:
        header = LOG_FILE.load(raw[:newline])
    except FormatError as error:
        raise RunLogError(f"{path}: {error}") from None
    events: list[Event] = []
    offset = valid = newline + 1
    line_no = 1
    pending: list[str] = []  # damaged lines since the last event
    skipped: list[str] = []
    gap: str | None = None
    torn: str | None = None
    while offset < len(raw):
        line_no += 1
        end = raw.find(b"\n", offset)
        if end < 0:
            torn = f"line {line_no} is incomplete (the run was killed while writing it)"
            break
        event, why, number = _event_or_why(raw[offset:end], len(events))
        if event is not None:
            skipped.extend(pending)
            pending = []
            events.append(event)
            valid = end + 1
        else:
            pending.append(f"line {line_no} {why}")
            if number is not None and number > len(events) and gap is None:
                first = int(pending[0].split()[1])
                where = "" if first == line_no else f" (line {first} is damaged)"
                gap = (f"line {line_no} holds event number {number} where event number "
                       f"{len(events)} belongs{where}: an event is missing")
        offset = end + 1
    damage = None
    if pending or torn:
        damage = "; ".join([*pending, *([torn] if torn else [])])
    return LogContents(header, events, valid, damage, len(raw) - valid if damage else 0,
                       skipped, gap)


def read_log(path: str | os.PathLike[str]) -> LogContents:
    """Read and parse a log (a regular file of at most LOG_LIMIT bytes)."""
    try:
        raw = read_bytes(path, limit=LOG_LIMIT, what="a run log")
    except ReadError as error:
        raise RunLogError(f"{path}: cannot read the run log: {error.reason}") from None
    return parse_log(raw, path)


def check_log(path: str | os.PathLike[str], digest: str) -> LogContents:
    """Read the log of the run to resume and make sure it is this plan's; changes nothing."""
    target = Path(path)
    if not target.is_file():
        raise RunLogError(f"{target}: no run log to resume (run without --resume to start)")
    return _checked(read_log(target), target, digest)


def _checked(contents: LogContents, target: Path, digest: str) -> LogContents:
    found = contents.header.get("plan_sha256")
    if found != digest:
        raise LogMismatch(
            f"{target} belongs to another plan (its plan hash is {str(found)[:12]}…, "
            f"this plan's is {digest[:12]}…); nothing was changed. Pass --log to use "
            "another file, or remove this one to start again"
        )
    if contents.gap is not None:
        keep = contents.header_lines_before_gap()
        raise RunLogError(
            f"{target}: {contents.gap}; the events after it cannot be replayed without it, so "
            f"nothing was changed. Restore the damaged line from a copy, or keep the "
            f"{len(contents.events)} events before it (and lose the rest) with: head -n {keep} "
            f"{target} > {target}.kept && mv {target}.kept {target}"
        )
    return contents


NO_LOG = "-"
"""`--log -`: no log file (a headless run's events are on standard output already)."""


def is_stream(path: str | os.PathLike[str]) -> bool:
    """A character device or a FIFO (`--log /dev/null`, a pipe a script reads): written as a
    stream, with no lock and nothing to resume."""
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return False
    return stat.S_ISCHR(mode) or stat.S_ISFIFO(mode)


@dataclass
class RunLog:
    """An open log, positioned at its end; every `append` is on disk when it returns (on a
    stream, written through; with no log at all, nowhere)."""

    path: Path
    _file: IO[bytes] | None = field(repr=False)
    durable: bool = True
    """A regular file: each line fsynced before the event applies, so a resume loses nothing."""

    @classmethod
    def nowhere(cls) -> RunLog:
        """`--log -`: a run that keeps no log (it cannot be resumed)."""
        return cls(Path(NO_LOG), None, durable=False)

    @classmethod
    def create(cls, path: str | os.PathLike[str], header: Mapping[str, Any], *,
               overwrite: bool = False) -> RunLog:
        """A new log, locked; refuses (LogExists) when a file is there, unless it is an empty
        log (0 bytes: a run killed before its first line), which is taken over, or `overwrite`
        (`--overwrite`: the run there is replaced, once this run holds the lock). A device or a
        FIFO is written as a stream."""
        target = Path(path)
        if target.is_dir():
            raise RunLogError(f"cannot write {target}: it is a directory")
        if is_stream(target):
            return cls._stream(target, header)
        handle: IO[bytes]
        try:
            handle = open(target, "xb")
        except FileExistsError:
            if log_in_the_way(target) and not overwrite:
                raise LogExists(exists_message(target)) from None
            handle = _open_regular(target)
        except OSError as error:  # a folder missing or not writable: the user's to fix
            raise RunLogError(f"cannot write {target}: "
                              f"{(error.strerror or str(error)).lower()}") from None
        _lock(handle, target)
        if os.fstat(handle.fileno()).st_size:
            if not overwrite:  # filled by another run before our lock
                handle.close()
                raise LogExists(exists_message(target))
            handle.truncate(0)
        log = cls(target, handle)
        log._write(_encode({"format": LOG_FORMAT, "version": LOG_VERSION, **header}))
        fsync_directory(target.parent)
        return log

    @classmethod
    def _stream(cls, target: Path, header: Mapping[str, Any]) -> RunLog:
        try:
            fd = os.open(target, os.O_WRONLY | os.O_NOCTTY)
        except OSError as error:
            raise RunLogError(f"cannot write {target}: "
                              f"{(error.strerror or str(error)).lower()}") from None
        log = cls(target, os.fdopen(fd, "wb"), durable=False)
        log._write(_encode({"format": LOG_FORMAT, "version": LOG_VERSION, **header}))
        return log

    @classmethod
    def reopen(cls, path: str | os.PathLike[str], contents: LogContents,
               handle: IO[bytes] | None = None) -> RunLog:
        """The log of a killed run, cut back to its last event, open for appending.

        Call it only once the file has been accepted and its events have replayed: until then
        the file is left exactly as it was found. `handle`: the log, already open and locked.
        """
        target = Path(path)
        if handle is None:
            handle = _open_regular(target)
            _lock(handle, target)
        if contents.damage is not None:
            handle.truncate(contents.valid_bytes)
            os.fsync(handle.fileno())
        handle.seek(0, os.SEEK_END)
        return cls(target, handle)

    def append(self, event: Mapping[str, Any]) -> None:
        self._write(_encode(event))

    def _write(self, data: bytes) -> None:
        """One line on disk, or WriteError: a full disk or a file that takes no writes (a
        device) is the user's to fix, said as one line, not an internal error."""
        if self._file is None:
            return
        try:
            self._file.write(data)
            self._file.flush()
            if self.durable:
                os.fsync(self._file.fileno())
        except OSError as error:
            raise WriteError(self.path, (error.strerror or str(error)).lower()) from None

    def close(self) -> None:
        if self._file is not None and not self._file.closed:
            self._file.close()


@dataclass
class RunStart:
    """A Session ready to drive, its log open, and what the user should be told about it."""

    session: Session
    log: RunLog
    notes: list[str]


def open_run(
    plan: Plan,
    *,
    plan_path: str,
    log_path: str | os.PathLike[str],
    resume: bool,
    sim: WorkerSim,
    seed: int | None,
    replan: Replan | None,
    name: str | None = None,
    cycles: int | None = None,
    overwrite: bool = False,
) -> RunStart:
    """Start a run, or continue a killed one from its log with nothing lost and nothing twice.

    A resumed run takes its seed, worker simulation and cycles (a shift's, `--shift N`) from the
    log's header, not from the command line: they decide the events, and the rest of the run
    must be the one that was cut. A run of one cycle writes no `cycles` into its header.
    `log_path` "-" keeps no log; a device or a FIFO gets the log as a stream; `overwrite`
    replaces a log that is there with this new run's.
    """
    digest = plan_hash(plan)
    shown = name or Path(plan_path).name
    target = Path(log_path)
    header: dict[str, Any] = {"plan_sha256": digest, "plan": plan_path,
                              "seed": 0 if seed is None else seed, "sim": sim.to_dict()}
    if cycles is not None and cycles > 1:
        header["cycles"] = cycles
    if str(log_path) == NO_LOG:
        if resume:
            raise RunLogError("--resume needs a log to resume from, and --log - keeps none")
        session = Session(plan, sim=sim, seed=0 if seed is None else seed, replan=replan,
                          log=None, name=shown, cycles=cycles or 1)
        return RunStart(session, RunLog.nowhere(), [])
    if resume and is_stream(target):
        raise RunLogError(f"{target} is a device or a pipe, not a regular file: there is no "
                          "run in it to resume")
    if not resume or (target.is_file() and not log_in_the_way(target)):
        log = RunLog.create(target, header, overwrite=overwrite)
        notes = [f"{target} was empty (a run killed before its first line): started a new run "
                 "in it"] if resume else []
        session = Session(plan, sim=sim, seed=0 if seed is None else seed, replan=replan, log=log,
                          name=shown, cycles=cycles or 1)
        return RunStart(session, log, notes)
    return _resumed(plan, shown, target, digest, sim, seed, replan, cycles)


def _resumed(plan: Plan, shown: str, target: Path, digest: str, sim: WorkerSim,
             seed: int | None, replan: Replan | None, cycles: int | None) -> RunStart:
    """A killed run continued from its log, locked before it is read: nothing may write
    between the read and the resume."""
    handle = _open_regular(target)
    _lock(handle, target)
    try:
        try:
            raw = read_bytes(target, limit=LOG_LIMIT, what="a run log")
        except ReadError as error:
            raise RunLogError(f"{target}: cannot read the run log: {error.reason}") from None
        contents = _checked(parse_log(raw, target), target, digest)
        session, notes = _replayed(plan, shown, contents, target, sim, seed, replan, cycles)
    except BaseException:
        handle.close()
        raise
    log = RunLog.reopen(target, contents, handle)
    session.log = log
    notes.append(f"resumed from {target}: {len(contents.events)} events replayed, "
                 f"simulated time {session.clock:.1f} s")
    return RunStart(session, log, notes)


def _replayed(plan: Plan, name: str, contents: LogContents, target: Path, sim: WorkerSim,
              seed: int | None, replan: Replan | None, cycles: int | None = None
              ) -> tuple[Session, list[str]]:
    """A Session with the log's events applied, and what the user should be told."""
    header = contents.header
    logged_seed = header.get("seed", 0)
    if type(logged_seed) is not int:
        raise RunLogError(f"{target}: the log's seed {logged_seed!r} is not a whole number")
    notes: list[str] = []
    if seed is not None and seed != logged_seed:
        notes.append(f"resuming with the log's seed {logged_seed} (not {seed})")
    try:
        logged_sim = WorkerSim.from_dict(header.get("sim", {}))
    except (KeyError, TypeError, ValueError) as error:
        raise RunLogError(f"{target}: the log's worker simulation is not readable ({error})"
                          ) from None
    if logged_sim != sim:
        how = "simulated worker" if logged_sim.enabled else "manual acknowledgements"
        notes.append(f"resuming with the log's {how} and its settings")
    logged_cycles = header.get("cycles", 1)
    if type(logged_cycles) is not int or not 1 <= logged_cycles <= MAX_CYCLES:
        raise RunLogError(f"{target}: the log's cycles {logged_cycles!r} is not a whole number "
                          f"from 1 to {MAX_CYCLES}")
    if cycles is not None and cycles != logged_cycles:
        notes.append(f"resuming with the log's shift of {logged_cycles} cycle"
                     f"{'s' if logged_cycles != 1 else ''} (not {cycles})")
    elif logged_cycles > 1:  # what decides how long the run goes on is never silent
        notes.append(f"resuming a shift of {logged_cycles} cycles, as the log's header says")
    session = Session(plan, sim=logged_sim, seed=logged_seed, replan=replan, name=name,
                      cycles=logged_cycles)
    try:
        session.replay(contents.events)
    except (ReplayError, KeyError, TypeError, ValueError, AttributeError, IndexError,
            OverflowError) as error:  # any event a hand may have edited into anything
        raise RunLogError(f"{target}: the log does not fit the plan ({error}); nothing was "
                          "changed") from None
    for skipped in contents.skipped:
        notes.append(f"{target}: warning: {skipped}; skipped it and kept the events after it")
    if contents.damage is not None:
        notes.append(f"{target}: {contents.damage}; kept the {len(contents.events)} events "
                     f"before it and dropped {contents.dropped_bytes} bytes")
    return session, notes
