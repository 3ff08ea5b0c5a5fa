"""The `rolecast` command: parse arguments, run a pipeline stage, print, map errors to exit codes.

Exit status (compiler.base.defaults.ExitCode): 0 success, 1 the spec is invalid or has no
feasible plan (or a file cannot be written), 2 wrong command-line use, 70 a bug in rolecast (the
traceback is shown with --debug). A user's mistake is never reported as a traceback, and every
error line starts the same way: `FILE:LINE:COL: error:` when it has a place in a spec,
`rolecast: error:` otherwise.

A spec argument `-` is standard input (diagnostics say `<stdin>:L:C`); `-o -` writes the plan to
standard output, and the tables then go to standard error.
"""

from __future__ import annotations

import sys
import traceback
import warnings
from collections.abc import Sequence

from compiler.base.atomic import WriteError
from compiler.base.defaults import ExitCode
from compiler.base.diagnostics import NotAnAssembly, SpecError, render_all
from compiler.base.text import shown
from compiler.cli.common import UsageError
from compiler.cli.parser import build_parser


def _print_spec_error(error: SpecError) -> None:
    sources: dict[str, str] = {}
    from compiler.language.imports import STDIN_NAME, stdin_text

    text = stdin_text()
    if text is not None:  # standard input has no file to quote the lines from
        sources[STDIN_NAME] = text
    print(render_all(error, sources), file=sys.stderr)


def _show_warning(message: Warning | str, category: type[Warning], filename: str, lineno: int,
                  file: object = None, line: str | None = None) -> None:
    """rolecast's own warnings (a cache that cannot be written) as one line; others as Python
    shows them."""
    if getattr(category, "__module__", "").startswith("compiler."):
        print(f"rolecast: warning: {shown(str(message))}", file=sys.stderr)
    else:
        _python_warning(message, category, filename, lineno, file, line)  # type: ignore[arg-type]


_python_warning = warnings.showwarning


def main(argv: Sequence[str] | None = None) -> int:
    warnings.showwarning = _show_warning
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:
        return int(exc.code) if isinstance(exc.code, int) else ExitCode.USAGE
    if not getattr(args, "run", None):
        parser.print_help(sys.stderr)
        return ExitCode.USAGE
    try:
        return int(args.run(args))
    except SpecError as error:
        _print_spec_error(error)
        return ExitCode.INVALID
    except NotAnAssembly as error:
        print(shown(str(error)), file=sys.stderr)
        return ExitCode.INVALID
    except UsageError as error:
        print(f"rolecast: error: {shown(str(error))}", file=sys.stderr)
        return ExitCode.USAGE
    except WriteError as error:
        print(f"rolecast: error: {shown(str(error))}", file=sys.stderr)
        return ExitCode.INVALID
    except KeyboardInterrupt:
        print("rolecast: interrupted", file=sys.stderr)
        return ExitCode.INTERRUPTED
    except BrokenPipeError:
        return ExitCode.OK
    except Exception as error:  # noqa: BLE001 - the last line of defence against tracebacks
        from compiler.plan.model import PlanFileError
        from compiler.solve.errors import SearchLimit

        if isinstance(error, PlanFileError):
            # A plan file that cannot be read: its path and what is wrong with it, in one line.
            print(f"rolecast: error: {shown(str(error))}", file=sys.stderr)
            return ExitCode.INVALID
        if isinstance(error, SearchLimit):
            # The A* reference gave up on an instance too large for it: a limit, not a bug.
            print(f"rolecast: error: {shown(str(error))} (use --solver cpsat)", file=sys.stderr)
            return ExitCode.INVALID
        if getattr(args, "debug", False):
            traceback.print_exc()
        print(
            f"rolecast: internal error: {type(error).__name__}: {shown(str(error))}\n"
            "This is a bug in rolecast, not in your spec; run again with --debug for details.",
            file=sys.stderr,
        )
        return ExitCode.BUG
