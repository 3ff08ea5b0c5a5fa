"""`rolecast shift`: one assembly repeated for a shift, the team's fatigue carried from cycle to
cycle (compiler.shift), printed as a per-cycle table, the moves and why, a summary and a chart of
V over the shift; `-o SHIFT.json` keeps every number (docs/shift.md), and SHIFT.html beside it
draws them (compiler.pictures.shift_html).
"""

from __future__ import annotations

import argparse
import difflib
import sys
from typing import TYPE_CHECKING, Any

from compiler.base.choices import ADAPT_MODES, AdaptMode
from compiler.base.defaults import ExitCode
from compiler.cli import common
from compiler.cli.common import STDIN, UsageError

if TYPE_CHECKING:
    from compiler.shift.simulate import ShiftRequest

ADAPT_METAVAR = "never|cycle|threshold V"
"""How `--adapt` reads in the usage and the help: its real grammar, one mode, V after
`threshold` only (argparse would say `MODE [MODE ...]`)."""


class _ShiftHelp(argparse.HelpFormatter):
    """The default layout, with `--adapt` shown as its grammar."""

    def _format_args(self, action: argparse.Action, default_metavar: str) -> str:
        if action.dest == "adapt":
            return ADAPT_METAVAR
        return super()._format_args(action, default_metavar)


def add_shift_command(sub: Any, cycles: Any, positive_float: Any,
                      compute_options: Any, include_option: Any) -> None:
    """Register `rolecast shift` (argparse only: the pipeline loads when the command runs)."""
    shift = sub.add_parser(
        "shift", help="simulate a shift of repeated cycles, fatigue carried between them",
        formatter_class=_ShiftHelp,
        description="Simulate N consecutive cycles of the spec's assembly. Each agent's joint "
        "fatigue (eq. 4) is carried from cycle to cycle and recovers while it waits, between "
        "cycles and during breaks. --adapt cycle solves every cycle again from the fatigue it "
        "starts with; threshold V only when some agent's V would pass V with the plan in "
        "force; never keeps the first cycle's plan. Adapting, the same shift with the first "
        "plan kept is run too, and the trade printed: cost, throughput, each agent's peak V.")
    shift.add_argument("spec", metavar="SPEC", help="a .asm spec, or - for standard input")
    shift.add_argument("--cycles", type=cycles, required=True, metavar="N",
                       help="cycles to simulate")
    shift.add_argument("--takt", metavar="T", default=None,
                       help="a cycle starts every T (180, 180 s, 3 min; default: back to back)")
    shift.add_argument("--breaks", metavar="TEXT", default=None,
                       help='breaks, e.g. "every 2 h for 15 min" or "at 4 h for 30 min"')
    shift.add_argument("--adapt", nargs="+", default=None,
                       help="never, cycle (default) or threshold V (0 < V < 1)")
    shift.add_argument("--min-saving", metavar="FRACTION", default=None,
                       help="adapting, adopt a solved plan only when it saves at least this "
                       "share of the cost of the plan in force, e.g. 5%% or 0.05 (default 0: "
                       "any cheaper plan); keeps a near tie from moving a task back and forth")
    shift.add_argument("-o", "--output", metavar="SHIFT.json", default=None,
                       help="write the shift file (every cycle, V along the shift, the summary) "
                       "and its plot beside it, SHIFT.html")
    shift.add_argument("--time-limit", type=positive_float, default=None,
                       help="seconds for each solve (default: the spec's setting)")
    compute_options(shift)
    include_option(shift)
    shift.set_defaults(run=cmd_shift)


def _adapt(words: list[str] | None) -> tuple[AdaptMode, float | None]:
    from compiler.base.defaults import SHIFT_ADAPT

    if not words:
        return SHIFT_ADAPT, None
    mode, rest = words[0], words[1:]
    if mode not in ADAPT_MODES:
        close = difflib.get_close_matches(mode, ADAPT_MODES, n=1, cutoff=0.6)
        raise UsageError(f"--adapt: expected one of {', '.join(ADAPT_MODES)}, got {mode!r}"
                         + (f"; did you mean '{close[0]}'?" if close else ""))
    if mode != "threshold":
        if rest:
            raise UsageError(f"--adapt {mode} takes no value, got {' '.join(rest)!r}")
        return mode, None
    if len(rest) != 1:
        raise UsageError("--adapt threshold needs one value V between 0 and 1, e.g. "
                         "--adapt threshold 0.6")
    value = _number(rest[0], "--adapt threshold")
    if not 0.0 < value < 1.0:
        raise UsageError(f"--adapt threshold: V is between 0 and 1 (not included), got "
                         f"{rest[0]}")
    return "threshold", value


def _number(text: str, option: str) -> float:
    """A number as the language writes one: the digits 0-9 only (float() also takes '٣')."""
    try:
        if not text.isascii():
            raise ValueError
        return float(text)
    except ValueError:
        raise UsageError(f"{option}: expected a number (digits 0-9), got {text!r}") from None


def _min_saving(text: str | None) -> float:
    """`--min-saving 5%`, `5 %` or `0.05`: a fraction from 0 up to 1 (not included)."""
    if text is None:
        return 0.0
    body = text.strip()
    percent = body.endswith("%")
    value = _number(body.removesuffix("%").strip(), "--min-saving")
    fraction = value / 100.0 if percent else value
    if not 0.0 <= fraction < 1.0:
        raise UsageError(f"--min-saving: a share of the cost from 0 up to 100 % (not "
                         f"included), got {text!r}")
    return fraction


def request_of(args: argparse.Namespace) -> ShiftRequest:
    """The shift asked for on the command line; a bad --takt or --breaks text is a SpecError at
    its column in the argument."""
    from compiler.shift.breaks import parse_breaks, parse_duration
    from compiler.shift.simulate import ShiftRequest

    adapt, threshold = _adapt(args.adapt)
    takt = None if args.takt is None else parse_duration(args.takt)
    breaks = () if args.breaks is None else parse_breaks(args.breaks)
    min_saving = _min_saving(args.min_saving)
    if min_saving and adapt == "never":
        raise UsageError("--min-saving goes with --adapt cycle or threshold: with never no "
                         "plan is solved after the first")
    return ShiftRequest(cycles=args.cycles, takt=takt, breaks=breaks, breaks_text=args.breaks,
                        adapt=adapt, threshold=threshold, time_limit=args.time_limit,
                        min_saving=min_saving)


def cmd_shift(args: argparse.Namespace) -> int:
    from compiler.base.atomic import check_writable, is_stream
    from compiler.base.diagnostics import SpecError, render_all
    from compiler.cli.compile_commands import _analyse
    from compiler.report.progress import ProgressBar
    from compiler.report.shift import cycle_table, fatigue_chart, moves_text, summary_lines
    from compiler.shift.files import write_shift
    from compiler.shift.simulate import run_shift

    try:
        request = request_of(args)
    except SpecError as error:  # a --takt or --breaks text: its own excerpt, exit 2
        print(render_all(error), file=sys.stderr)
        return ExitCode.USAGE
    if args.output == STDIN:
        raise UsageError("shift writes its file with -o SHIFT.json (a file: the tables go to "
                         "standard output)")
    # `-o /dev/null` or a pipe: the file goes there, and no plot beside it (/dev/null.html)
    plot = args.output is not None and not is_stream(args.output)
    if args.output is not None:
        from compiler.pictures.shift_html import plot_path

        check_writable(args.output)
        if plot:
            check_writable(plot_path(args.output))
    analysis = _analyse(args)
    with ProgressBar() as bar:
        shift = run_shift(analysis, request,
                          progress=lambda done, total: bar("cycles", done, total))
    console = common.console()
    console.print(cycle_table(shift))
    console.print(moves_text(shift), end="")
    console.print()
    for line in summary_lines(shift):
        console.print(line, highlight=False)
    console.print()
    console.print(fatigue_chart(shift))
    if args.output is not None:
        from compiler.pictures.shift_html import plot_path, write_shift_html

        write_shift(shift, args.output)
        if plot:
            write_shift_html(shift, plot_path(args.output))
            console.print(f"shift written to {args.output}, its plot to "
                          f"{plot_path(args.output)}", highlight=False, soft_wrap=True)
        else:
            console.print(f"shift written to {args.output} (a device or a pipe: no plot "
                          "beside it)", highlight=False, soft_wrap=True)
    return ExitCode.INVALID if shift.summary.stopped else ExitCode.OK
