"""The `rolecast` command line: every subcommand and its arguments, and the one error prefix.

Each subcommand's function lives with its group (spec_commands, compile_commands,
plan_commands, tool_commands); none is imported before it runs, so `rolecast --help` loads
nothing of the pipeline.
"""

from __future__ import annotations

import argparse
import difflib
import re
import sys
from typing import Any, NoReturn

from compiler.base.choices import SOLVERS
from compiler.base.defaults import BODY_HEIGHT, BODY_MASS, ExitCode
from compiler.base.version import __version__
from compiler.cli.common import positive_int, positive_seconds, whole_number
from compiler.cli.compile_commands import cmd_compile, cmd_costs
from compiler.cli.plan_commands import cmd_run, cmd_schema, cmd_verify
from compiler.cli.spec_commands import cmd_check, cmd_fmt, cmd_graph
from compiler.cli.tool_commands import cmd_cache_clear, cmd_model_human


def _add_compute_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--workers",
        type=positive_int,
        default=None,
        help="processes for the reachability indices (default: number of cores)",
    )
    parser.add_argument(
        "--no-cache",
        action="store_true",
        help="compute every reachability index afresh, without the disk cache",
    )


def _add_include_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--include", action="append", default=[], metavar="DIR",
        help="a folder the spec's imports may come from, besides the spec's own folder (and "
        "below) and the shipped specs; may be given more than once",
    )


def cycles(text: str) -> int:
    """A number of cycles of a shift: 1 to MAX_CYCLES."""
    from compiler.base.defaults import MAX_CYCLES

    value = positive_int(text)
    if value > MAX_CYCLES:
        raise argparse.ArgumentTypeError(f"at most {MAX_CYCLES} cycles")
    return value


def add_run_arguments(run: argparse.ArgumentParser) -> None:
    """The arguments of `rolecast run` (and of `python -m tui`, which is the same command)."""
    run.add_argument("target", metavar="SPEC_OR_PLAN",
                     help="a .asm spec (compiled first) or a .plan.json plan")
    run.add_argument("--speed", type=positive_seconds, default=1.0,
                     help="simulated seconds per real second (default 1)")
    run.add_argument("--manual", action="store_true",
                     help="no simulated worker: every gesture is a key press")
    run.add_argument("--log", metavar="LOG",
                     help="run log (default: NAME.plan.log beside the plan); a device or a pipe "
                     "(/dev/null, /dev/stdout) gets it as a stream; '-' keeps no log (with "
                     "--headless, whose events are on standard output already)")
    run.add_argument("--resume", action="store_true", help="continue a run from its log")
    run.add_argument("--overwrite", action="store_true",
                     help="start a new run in place of the log that is there (it is replaced)")
    run.add_argument("--seed", type=whole_number, default=None,
                     help="seed of the simulated worker's gestures")
    run.add_argument("--shift", type=cycles, default=None, metavar="N",
                     help="run N cycles of the plan one after the other, fatigue carried between "
                     "them (a shift; default 1)")
    _add_include_option(run)
    run.add_argument("--headless", action="store_true",
                     help="no dashboard: run to the end with the simulated worker, each event "
                     "to standard output as a JSON line (also where there is no terminal)")


class _Parser(argparse.ArgumentParser):
    """argparse with the one error prefix: `rolecast: error:` whichever subcommand erred, and
    subcommands (at every depth: `model human`, `cache clear`) that take --debug too."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.register("action", "parsers", _SubParsers)

    def error(self, message: str) -> NoReturn:
        self.print_usage(sys.stderr)
        self.exit(ExitCode.USAGE, f"rolecast: error: {message}{_did_you_mean(message)}\n")


def _did_you_mean(message: str) -> str:
    """`; did you mean 'compile'?` after argparse's refusal of a mistyped command or choice."""
    found = re.search(r"invalid choice: '([^']*)' \(choose from (.*)\)$", message)
    if found is None:
        return ""
    choices = re.findall(r"'([^']*)'|([\w-]+)", found.group(2))
    names = [a or b for a, b in choices]
    close = difflib.get_close_matches(found.group(1), names, n=1, cutoff=0.6)
    return f"; did you mean '{close[0]}'?" if close else ""


class _SubParsers(argparse._SubParsersAction):
    """Every subcommand also takes --debug (after its name, where people type it)."""

    def add_parser(self, name: str, **kwargs: Any) -> argparse.ArgumentParser:
        parser = super().add_parser(name, **kwargs)
        parser.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                            help="show tracebacks of internal errors")
        return parser


def _add_spec(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("spec", metavar="SPEC", help="a .asm spec, or - for standard input")


def _spec_commands(sub: Any) -> None:
    """Check, graph and fmt: what reads a spec and nothing else."""
    check = sub.add_parser(
        "check", help="check a spec and print a summary",
        description="Parse and check a spec and its agents' models (URDFs, the human model, "
        "TCP frames): every error with its file, line and column, or a summary of the team, "
        "the poses, the parts and the assembly, with each agent's tcp frame.")
    _add_spec(check)
    _add_include_option(check)
    check.set_defaults(run=cmd_check)

    graph = sub.add_parser(
        "graph", help="print the AND/OR graph",
        description="The spec's AND/OR graph: its nodes (parts and subassemblies) and "
        "hyperarcs (the ways to make each node, with their tasks), as text, Graphviz DOT or "
        "Mermaid.")
    _add_spec(graph)
    graph.add_argument("--format", choices=("text", "dot", "mermaid"), default="text",
                       help="text (default), dot (Graphviz) or mermaid")
    _add_include_option(graph)
    graph.set_defaults(run=cmd_graph)

    fmt = sub.add_parser(
        "fmt", help="print the spec in its canonical layout",
        description="The spec in its canonical layout (indentation, spacing, one declaration "
        "a line; comments kept), to standard output, or checked (--check) or rewritten in "
        "place (--write).")
    _add_spec(fmt)
    mode = fmt.add_mutually_exclusive_group()
    mode.add_argument("--check", action="store_true", help="exit 1 if not in canonical layout")
    mode.add_argument("--write", action="store_true", help="rewrite the file in place")
    fmt.set_defaults(run=cmd_fmt)


def _model_command(sub: Any) -> None:
    """Model human: the human model as a URDF."""
    model = sub.add_parser(
        "model", help="generate agent models",
        description="Write an agent model rolecast builds itself: `model human` is the 31-DOF "
        "human model scaled to a stature and a body mass, as a URDF.")
    model_sub = model.add_subparsers(dest="model", metavar="MODEL", required=True,
                                     help="the model to write")
    human = model_sub.add_parser("human", help="write the 31-DOF human model as a URDF")
    human.add_argument("--height", type=float, default=BODY_HEIGHT,
                       help=f"stature in m (default {BODY_HEIGHT:g})")
    human.add_argument("--mass", type=float, default=BODY_MASS,
                       help=f"body mass in kg (default {BODY_MASS:g})")
    human.add_argument("-o", "--output", help="URDF file to write (default: standard output)")
    human.set_defaults(run=cmd_model_human)


def _compile_commands(sub: Any) -> None:
    """Costs and compile: the pipeline."""
    costs = sub.add_parser(
        "costs", help="print the cost of every task for every agent",
        description="The paper's Table II for this spec: c(w, task) of eq. (7) for every agent "
        "and task, with T, D and V behind each and the reason of every infinity, and Figs. 4 "
        "and 5 as bar charts. No allocation is solved.")
    _add_spec(costs)
    _add_compute_options(costs)
    _add_include_option(costs)
    costs.set_defaults(run=cmd_costs)

    compile_ = sub.add_parser(
        "compile", help="compile a spec into an allocation plan",
        description="The whole pipeline: parse, check, build the AND/OR graph, compute every "
        "cost of eq. (7) (reachability by IK, effort by the fatigue model), and solve the "
        "allocation and schedule (CP-SAT); writes the plan file and prints Table II, the "
        "hyperarcs, a timeline and what the solver proved.")
    _add_spec(compile_)
    compile_.add_argument("-o", "--output", help="plan file, `-` for standard output (default: "
                          "NAME.plan.json beside the spec; standard output for a spec from `-`)")
    compile_.add_argument("--solver", choices=SOLVERS, default=None,
                          help="cpsat (default: the spec's setting) or the paper's A* reference")
    compile_.add_argument("--time-limit", type=positive_seconds, default=None,
                          help="seconds for the solver (default: the spec's setting, 30 s)")
    _add_compute_options(compile_)
    _add_include_option(compile_)
    compile_.set_defaults(run=cmd_compile)


def _plan_commands(sub: Any) -> None:
    """Verify, schema and run: what reads a plan."""
    verify = sub.add_parser(
        "verify", help="check every constraint of a plan, without a solver",
        description="Check a plan file on its own: every number is one, every constraint "
        "holds (one alternative per needed node, stage and child order, together groups, one "
        "task at a time per agent, durations) and the costs and the objective add up; where "
        "the plan carries the agents' models, every configuration, torque and fatigue is "
        "recomputed from them (a plan without them says `physics NOT checked`). "
        "What only the spec knows is out of reach of a plan-only check: whether each cost is "
        "the one the spec and the agents' models give (another agent's cost lowered, a pose's "
        "reachability raised, a skill added), whether the graph is the spec's. --spec SPEC "
        "recomputes those from the spec and compares.",
    )
    verify.add_argument("plan", metavar="PLAN", help="a .plan.json file")
    verify.add_argument("--spec", help="recompute the team, the graph and every cost from this "
                        "spec and compare them with the plan's (uses the reachability cache)")
    _add_compute_options(verify)
    _add_include_option(verify)
    verify.set_defaults(run=cmd_verify)

    schema = sub.add_parser(
        "schema", help="print the JSON Schema of the plan file",
        description="The JSON Schema (draft 2020-12) of the plan file, of the shift file "
        "(--shift) or of one line of `rolecast run --headless` (--events): the contracts other "
        "tools read.")
    which = schema.add_mutually_exclusive_group()
    which.add_argument("--shift", action="store_true",
                       help="the shift file's schema instead (rolecast shift -o)")
    which.add_argument("--events", action="store_true",
                       help="the schema of one line of `rolecast run --headless` instead")
    schema.set_defaults(run=cmd_schema)

    run = sub.add_parser(
        "run", help="execute a plan step by step in the terminal dashboard",
        description="Carry a plan out in simulated time in the terminal dashboard, the worker's "
        "gestures simulated (or keys, with --manual), every event in an append-only run log "
        "that --resume continues; --headless runs it to its end with no dashboard, each event "
        "to standard output as a JSON line (docs/run.md).")
    add_run_arguments(run)
    run.set_defaults(run=cmd_run)


def _cache_command(sub: Any) -> None:
    """Cache clear."""
    cache = sub.add_parser(
        "cache", help="manage the reachability cache",
        description="The cache of reachability indices and maps in the user cache directory "
        "($ROLECAST_CACHE_DIR overrides it): `cache clear` forgets every entry.")
    cache_sub = cache.add_subparsers(dest="cache", metavar="ACTION", required=True,
                                     help="what to do with the cache")
    clear = cache_sub.add_parser("clear", help="delete every cached reachability index and map")
    clear.set_defaults(run=cmd_cache_clear)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="rolecast",
        description="Compile a collaborative assembly spec (.asm) into a capability-aware "
        "role allocation plan for a human-robot team. A spec may be `-`, standard input.",
        epilog="exit status: 0 success; 1 an invalid spec, no feasible plan or a file that "
        "cannot be written; 2 wrong command-line use; 70 a bug in rolecast",
    )
    parser.add_argument("--version", action="version", version=f"rolecast {__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks of internal errors")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    _spec_commands(sub)
    _model_command(sub)
    _compile_commands(sub)
    _plan_commands(sub)
    _cache_command(sub)

    from compiler.cli.shift_commands import add_shift_command

    add_shift_command(sub, cycles, positive_seconds, _add_compute_options,
                      _add_include_option)

    # Pictures of a plan: argparse only here, plotly and viser when a command runs.
    from compiler.cli.picture_commands import add_picture_commands

    add_picture_commands(sub)
    from compiler.cli.map_commands import add_map_commands

    add_map_commands(sub)
    return parser
