"""Files someone else may have put there: no code runs from a cache, no import leaves its folders,
and no file (spec, import, URDF, plan, log, cache entry) is read unless it is a regular file of
bounded size. Each case is driven through the `rolecast` command, as a user meets it, with a
timeout: a FIFO or /dev/zero that hung or exhausted memory would fail the test, not stall it."""

from __future__ import annotations

import json
import os
import pickle
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

from compiler.andor.load import load_spec
from compiler.language.parse import parse_text

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "aluminium_frame.asm"


def rolecast(*args: str, cwd: Path = ROOT, env: dict[str, str] | None = None,
             cache: Path | None = None) -> subprocess.CompletedProcess[str]:
    environment = dict(os.environ if env is None else env)
    if cache is not None:
        environment["ROLECAST_CACHE_DIR"] = str(cache)
    return subprocess.run([sys.executable, "-m", "compiler.cli", *args], cwd=cwd,
                          env=environment, capture_output=True, text=True, timeout=120,
                          errors="replace")


def assert_clean_refusal(result: subprocess.CompletedProcess[str], *needles: str) -> None:
    """Exit 1, no traceback, no internal error, and the reason said."""
    assert result.returncode == 1, (result.returncode, result.stdout, result.stderr)
    assert "Traceback" not in result.stderr and "internal error" not in result.stderr
    for needle in needles:
        assert needle in result.stderr, result.stderr


# -- lark's grammar cache ---------------------------------------------------------------------


class _Planted:
    """A pickle that runs a shell command when it is loaded."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self) -> tuple[object, tuple[str]]:
        return (os.system, (f"touch {shlex.quote(str(self.marker))}",))


def test_a_pickle_planted_where_lark_caches_its_tables_is_never_loaded(tmp_path: Path) -> None:
    """Before: `Lark(..., cache=True)` unpickled `$TMPDIR/.lark_cache_*.tmp`, a name anyone
    can predict, before any check, so a file planted there ran code during `rolecast check`."""
    shared = tmp_path / "shared-tmp"
    shared.mkdir()
    env = dict(os.environ, TMPDIR=str(shared))
    # Let lark name the files: build the parsers exactly as the old parser did.
    code = ("from lark import Lark\n"
            "g = open('compiler/language/grammar.lark').read()\n"
            "Lark(g, parser='lalr', lexer='basic', cache=True)\n"
            "Lark(g, parser='lalr', lexer='contextual', propagate_positions=True, strict=True,"
            " lexer_callbacks={}, cache=True)\n")
    subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, check=True, timeout=120)
    planted = sorted(shared.glob(".lark*"))
    assert len(planted) == 2
    marker = tmp_path / "the planted pickle ran"
    for path in planted:
        path.write_bytes(b"0\n" + pickle.dumps(_Planted(marker)))
    before = sorted(p.name for p in shared.iterdir())
    result = rolecast("check", str(EXAMPLE.relative_to(ROOT)), env=env, cache=tmp_path / "c")
    assert result.returncode == 0, result.stderr
    assert not marker.exists(), "rolecast check loaded a pickle from the shared temporary folder"
    assert sorted(p.name for p in shared.iterdir()) == before, "nothing is written there either"


def test_the_shipped_parse_tables_are_this_grammars() -> None:
    """Edit grammar.lark, then run `python -m compiler.language.parse_tables` (else parsing is
    slower)."""
    from compiler import _parse_tables  # type: ignore[attr-defined]
    from compiler.language import parse_tables

    assert _parse_tables.FINGERPRINT == parse_tables.fingerprint(parse_tables.grammar()), (
        "grammar.lark (or lark) changed: run `.venv/bin/python -m compiler.language.parse_tables`")


def test_the_shipped_tables_parse_as_tables_built_here() -> None:
    from compiler.language import parse_tables

    built = parse_tables._build(parse_tables.grammar())
    shipped = parse_tables.load(lambda: (lambda token: token))
    files = [*ROOT.glob("specs/*.asm"), *ROOT.glob("examples/*.asm"),
             *ROOT.glob("tests/corpus/lib/*.asm")]
    for path in files:
        text = path.read_text(encoding="utf-8")
        assert shipped.parse(text) == built.parse(text), path.name
    parse_text(EXAMPLE.read_text(encoding="utf-8"), "example.asm")  # the real parser, too


# -- imports ------------------------------------------------------------------------------------

SECRET = "root:x:0:0:the secret first line:/root:/bin/bash"


def _project(tmp_path: Path) -> tuple[Path, Path]:
    """A spec folder with an importable module, and a secret file outside it."""
    project = tmp_path / "project"
    (project / "cells").mkdir(parents=True)
    outside = tmp_path / "elsewhere"
    outside.mkdir()
    (outside / "passwd").write_text(SECRET + "\n")
    (outside / "team.asm").write_text("\npose far = (0.5, 0, 0.1)\n")
    (project / "cells" / "bench.asm").write_text("\npose bench = (0.55, 0, 0.10)\n")
    return project, outside


def _spec(project: Path, *imports: str) -> Path:
    lines = [f'import "{name}"' for name in imports]
    spec = project / "main.asm"
    spec.write_text("\n" + "\n".join(lines) + "\npart A { mass 1 kg }\n")
    return spec


@pytest.mark.parametrize("how", ["symlink", "parent", "absolute"])
def test_an_import_outside_the_allowed_folders_is_refused_and_shows_nothing_of_it(
    tmp_path: Path, how: str
) -> None:
    """Before: `passwd.asm -> /etc/passwd` was read and its syntax error echoed root's line."""
    project, outside = _project(tmp_path)
    if how == "symlink":
        (project / "passwd.asm").symlink_to(outside / "passwd")
        name = "passwd.asm"
    elif how == "parent":
        (outside / "passwd.asm").symlink_to(outside / "passwd")
        name = "../elsewhere/passwd.asm"
    else:
        (outside / "passwd.asm").write_text(SECRET + "\n")
        name = str(outside / "passwd.asm")
    spec = _spec(project, name)
    result = rolecast("check", spec.name, cwd=project, cache=tmp_path / "c")
    assert_clean_refusal(result, "main.asm:2:8: error: cannot import",
                         "is outside the folders this spec may import from")
    assert "secret" not in result.stderr and "root:x" not in result.stderr


def test_imports_from_the_specs_folder_the_shipped_specs_and_include_are_read(
    tmp_path: Path
) -> None:
    project, outside = _project(tmp_path)
    (project / "link.asm").symlink_to(project / "cells" / "bench.asm")  # inside: fine
    spec = _spec(project, "panda", "cells/bench", "link.asm", "../elsewhere/team")
    refused = rolecast("check", spec.name, cwd=project, cache=tmp_path / "c")
    assert_clean_refusal(refused, "main.asm:5:8", "team.asm is outside")
    assert refused.stderr.count("error:") == 1
    allowed = rolecast("check", spec.name, "--include", "../elsewhere", cwd=project,
                       cache=tmp_path / "c")
    assert allowed.returncode == 0, allowed.stderr
    assert load_spec(spec, include=[outside]).poses.keys() == {"bench", "far"}


# -- regular files only, of bounded size --------------------------------------------------------


@pytest.mark.parametrize("kind", ["fifo", "dev-zero", "dev-urandom", "link-loop", "directory"])
def test_an_import_that_is_not_a_regular_file_is_a_diagnostic(tmp_path: Path, kind: str) -> None:
    project, _ = _project(tmp_path)
    target = project / "odd.asm"
    if kind == "fifo":
        os.mkfifo(target)
    elif kind == "link-loop":
        target.symlink_to(target)
    elif kind == "directory":
        target.mkdir()
    else:
        target.symlink_to("/dev/" + kind.split("-")[1])
    spec = _spec(project, "odd.asm")
    result = rolecast("check", spec.name, cwd=project, cache=tmp_path / "c")
    if kind.startswith("dev-"):  # a device is never below the spec's folder
        assert_clean_refusal(result, "main.asm:2:8: error: cannot import 'odd.asm': /dev/",
                             "is outside the folders")
        return
    reason = {"fifo": "a FIFO (named pipe), not a regular file",
              "link-loop": "a loop of symbolic links", "directory": "a directory"}[kind]
    assert_clean_refusal(result, "main.asm:2:8: error: cannot read 'odd.asm'", reason)


def test_a_huge_spec_is_refused_by_its_size(tmp_path: Path) -> None:
    spec = tmp_path / "huge.asm"
    with open(spec, "wb") as handle:
        handle.write(b"\n# a comment\n")
        handle.truncate(5 * 1024 * 1024)  # sparse: 5 MiB of NUL bytes after the comment
    result = rolecast("check", str(spec), cwd=tmp_path, cache=tmp_path / "c")
    assert_clean_refusal(result, "larger than the 4.0 MiB a spec may be")


@pytest.mark.parametrize("kind", ["link-loop", "fifo", "dev-zero"])
def test_a_urdf_that_is_not_a_regular_file_is_an_error_at_the_spec_line(
    tmp_path: Path, kind: str
) -> None:
    """Before: a URDF symlink loop was `internal error: RuntimeError: Symlink loop`."""
    urdf = tmp_path / "arm.urdf"
    if kind == "link-loop":
        urdf.symlink_to(urdf)
    elif kind == "fifo":
        os.mkfifo(urdf)
    else:
        urdf.symlink_to("/dev/zero")
    spec = tmp_path / "frame.asm"
    text = EXAMPLE.read_text()
    old = "agent cobot    : panda  { base (0, 0, 0) }"
    assert old in text
    spec.write_text(text.replace(old, old[:-1] + ' urdf "arm.urdf" }'))
    result = rolecast("check", spec.name, cwd=tmp_path, cache=tmp_path / "c")
    reason = {"link-loop": "a loop of symbolic links", "fifo": "a FIFO",
              "dev-zero": "a character device"}[kind]
    assert_clean_refusal(result, "frame.asm:", "cannot read URDF file", reason)


def test_cache_entries_that_are_fifos_or_devices_are_misses(tmp_path: Path) -> None:
    """Before: a FIFO in the cache hung `compile`; a link to /dev/zero read until memory ran
    out. Now each is a miss: recomputed, replaced, the same plan."""
    cache = tmp_path / "cache"
    first = rolecast("compile", str(EXAMPLE), "-o", str(tmp_path / "a.plan.json"), cache=cache)
    assert first.returncode == 0, first.stderr
    entries = sorted((cache / "reach").glob("*.json"))
    assert len(entries) >= 4
    for index, entry in enumerate(entries):
        entry.unlink()
        if index % 3 == 0:
            os.mkfifo(entry)
        elif index % 3 == 1:
            entry.symlink_to("/dev/zero")
        else:
            entry.symlink_to("/dev/urandom")
    again = rolecast("compile", str(EXAMPLE), "-o", str(tmp_path / "b.plan.json"), cache=cache)
    assert again.returncode == 0, again.stderr

    def stable(path: Path) -> dict[str, object]:
        plan = json.loads(path.read_text())
        plan["solver"].pop("wall_s")
        return dict(plan)

    assert stable(tmp_path / "a.plan.json") == stable(tmp_path / "b.plan.json")
    assert all(e.is_file() and not e.is_symlink() for e in entries), "replaced by real entries"


@pytest.mark.parametrize("kind", ["fifo", "dev-zero", "dev-urandom", "huge", "link-loop"])
@pytest.mark.parametrize("command", ["verify", "run"])
def test_a_plan_that_is_not_a_regular_file_is_refused_in_one_line(
    tmp_path: Path, kind: str, command: str
) -> None:
    """Before: verify and run read /dev/zero until memory ran out and hung on a FIFO."""
    plan = tmp_path / "x.plan.json"
    if kind == "fifo":
        os.mkfifo(plan)
    elif kind == "huge":
        with open(plan, "wb") as handle:
            handle.write(b'{"format": "rolecast-plan", ')
            handle.truncate(80 * 1024 * 1024)
    elif kind == "link-loop":
        plan.symlink_to(plan)
    else:
        plan.symlink_to("/dev/" + kind.split("-")[1])
    # without a terminal `run` refuses to open its dashboard: --headless reads the plan the
    # same way (compiler.execution.start.read_plan_to_run) and runs it without one
    args = [command, str(plan)] + (["--headless", "--log", str(tmp_path / "x.log")]
                                   if command == "run" else [])
    result = rolecast(*args, cwd=tmp_path, cache=tmp_path / "c")
    if command == "run" and kind in ("fifo", "dev-zero", "dev-urandom", "link-loop"):
        # `rolecast run` says a path that is not a regular file is no plan file to run
        assert result.returncode in (1, 2), result.stderr
        assert "Traceback" not in result.stderr
    else:
        reason = {"fifo": "FIFO", "dev-zero": "character device",
                  "dev-urandom": "character device", "huge": "larger than the 64.0 MiB",
                  "link-loop": "loop of symbolic links"}[kind]
        assert_clean_refusal(result, reason)
    assert len(result.stderr.strip().splitlines()) == 1, result.stderr


@pytest.mark.parametrize("kind", ["fifo", "dev-zero"])
def test_a_run_log_that_is_not_a_regular_file_is_refused(
    tmp_path: Path, kind: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    from compiler.pipeline import compile_spec
    from compiler.plan import write_plan

    monkeypatch.setenv("ROLECAST_CACHE_DIR", str(tmp_path / "c"))
    _, _, built = compile_spec(EXAMPLE)
    plan = tmp_path / "frame.plan.json"
    write_plan(built, plan)
    log = tmp_path / "frame.plan.log"
    if kind == "fifo":
        os.mkfifo(log)
    else:
        log.symlink_to("/dev/zero")
    result = rolecast("run", str(plan), "--headless", "--resume", cwd=tmp_path,
                      cache=tmp_path / "c")
    assert_clean_refusal(result, "not a regular file")
