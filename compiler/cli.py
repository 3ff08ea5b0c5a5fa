"""The `rolecast` command: parse arguments, run a pipeline stage, print, map errors to exit codes.

Exit status: 0 success, 1 the spec is invalid or has no feasible plan (or a file cannot be
written), 2 wrong command-line use, 70 a bug in rolecast (the traceback is shown with --debug).
A user's mistake is never reported as a traceback, and every error line starts the same way:
`FILE:LINE:COL: error:` when it has a place in a spec, `rolecast: error:` otherwise.

A spec argument `-` is standard input (diagnostics say `<stdin>:L:C`); `-o -` writes the plan to
standard output, and the tables then go to standard error.
"""

from __future__ import annotations

import argparse
import sys
import traceback
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NoReturn, cast

from compiler import __version__
from compiler.atomic import WriteError
from compiler.diagnostics import NotAnAssembly, SpecError, render_all

EXIT_OK, EXIT_INVALID, EXIT_USAGE, EXIT_BUG = 0, 1, 2, 70
STDIN = "-"


class UsageError(Exception):
    """A command-line mistake the user can fix (exit 2)."""


def _print_spec_error(error: SpecError) -> None:
    sources: dict[str, str] = {}
    from compiler import lower

    if lower._stdin:  # standard input has no file to quote the lines from
        sources[lower.STDIN_NAME] = lower._stdin[0].decode("utf-8", errors="replace")
    print(render_all(error, sources), file=sys.stderr)


def _print_warnings(spec: object) -> None:
    """A spec's warnings (bidirectional controls...), rendered as its errors would be."""
    from compiler.diagnostics import Diagnostic, render_warnings

    warnings = getattr(spec, "warnings", ())
    if warnings:
        found = [Diagnostic(w.span, w.message, w.hints, severity="warning") for w in warnings]
        print(render_warnings(found, {}), file=sys.stderr)


def check_spec_path(path: str) -> None:
    """A spec argument must be `-` or a file: say what it is otherwise (exit 2)."""
    if path == STDIN:
        return
    target = Path(path)
    if target.is_dir():
        raise UsageError(f"{path} is a directory, not a spec file")
    if not target.is_file():
        raise UsageError(f"no such spec file: {path}")


def _shown(path: str) -> str:
    return "<stdin>" if path == STDIN else path


def require_assembly(spec: object, path: str) -> None:
    from compiler.diagnostics import require_assembly as require
    from compiler.spec import Spec

    assert isinstance(spec, Spec)
    require(spec, _shown(path))


def _load(path: str, include: Sequence[str] = (), *,
          assembly: bool = False) -> tuple[object, object]:
    from compiler.graph import build_graph
    from compiler.lower import load_spec

    check_spec_path(path)
    spec = load_spec(path, include)
    _print_warnings(spec)
    if assembly:
        require_assembly(spec, path)
    return spec, build_graph(spec)


def cmd_check(args: argparse.Namespace) -> int:
    from compiler.graph import AndOrGraph
    from compiler.spec import Spec

    spec, graph = _load(args.spec, args.include)
    assert isinstance(spec, Spec) and isinstance(graph, AndOrGraph)
    if not spec.assembly.name:
        print(f"{spec.path}: ok (a module: no assembly of its own)")
        print(f"  agent types {len(spec.types):>3}  "
              + (", ".join(f"{t.name} ({t.kind})" for t in spec.types.values()) or "-"))
        print(f"  poses       {len(spec.poses):>3}  {', '.join(spec.poses) or '-'}")
        print(f"  parts       {len(spec.parts):>3}  {', '.join(spec.parts) or '-'}")
        return EXIT_OK
    from compiler.agents import load_agent_models

    loaded = load_agent_models(spec)
    agents = ", ".join(f"{a.name} ({a.type}, {a.kind})" for a in spec.agents.values())
    print(f"{spec.path}: ok")
    print(f"  parts      {len(spec.parts):>3}  {', '.join(spec.parts)}")
    print(f"  agents     {len(spec.agents):>3}  {agents}")
    for name, entry in loaded.items():
        how = "named in the spec" if entry.agent.tcp else "the default rule"
        print(f"  tcp             {name}: {', '.join(entry.tcps)} ({how})")
    print(f"  nodes      {len(graph.nodes):>3}  goal {graph.goal}")
    print(
        f"  OR nodes   {len(graph.or_nodes()):>3}  {', '.join(graph.or_nodes()) or '-'}"
        "  (nodes with alternatives)"
    )
    print(f"  hyperarcs  {len(graph.hyperarcs):>3}")
    print(f"  tasks      {len(graph.tasks):>3}")
    return EXIT_OK


def cmd_graph(args: argparse.Namespace) -> int:
    from compiler.graph import AndOrGraph
    from compiler.graph_view import FORMATS

    _, graph = _load(args.spec, args.include, assembly=True)
    assert isinstance(graph, AndOrGraph)
    print(FORMATS[args.format](graph, None))
    return EXIT_OK


def cmd_fmt(args: argparse.Namespace) -> int:
    from compiler.fmt import format_text
    from compiler.lower import STDIN_NAME, stdin_bytes
    from compiler.parse import _decode
    from compiler.safe_read import SPEC_LIMIT, ReadError, read_bytes

    check_spec_path(args.spec)
    if args.spec == STDIN and args.write:
        raise UsageError("fmt --write needs a file; standard input is formatted to standard "
                         "output")
    path = Path(args.spec)
    name = STDIN_NAME if args.spec == STDIN else args.spec
    if args.spec == STDIN:
        data = stdin_bytes()
    else:
        try:
            data = read_bytes(path, limit=SPEC_LIMIT, what="a spec")
        except ReadError as error:
            print(f"rolecast: error: {error}", file=sys.stderr)
            return EXIT_INVALID
    text = _decode(data, name)
    formatted = format_text(text, name)
    if args.check:
        if formatted != text:
            print(f"rolecast: error: {name} is not in canonical layout (run `rolecast fmt "
                  "--write`)", file=sys.stderr)
            return EXIT_INVALID
        return EXIT_OK
    if args.write:
        from compiler.atomic import write_text_atomic

        write_text_atomic(path, formatted)
        return EXIT_OK
    sys.stdout.write(formatted)
    return EXIT_OK


class _Progress:
    """A rich progress bar on a terminal; nothing when stdout is a pipe or a file."""

    def __init__(self) -> None:
        self._bar: object | None = None
        self._tasks: dict[str, object] = {}

    def __enter__(self) -> _Progress:
        if sys.stdout.isatty():
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeElapsedColumn

            bar = Progress(
                "[progress.description]{task.description}",
                BarColumn(),
                MofNCompleteColumn(),
                TimeElapsedColumn(),
                transient=True,
            )
            bar.start()
            self._bar = bar
        return self

    def __call__(self, stage: str, done: int, total: int) -> None:
        from rich.progress import Progress, TaskID

        bar = self._bar
        if not isinstance(bar, Progress):
            return
        if stage not in self._tasks:
            self._tasks[stage] = bar.add_task(stage, total=total)
        task = self._tasks[stage]
        assert isinstance(task, int)
        bar.update(TaskID(task), completed=done, total=total)

    def __exit__(self, *exc: object) -> None:
        from rich.progress import Progress

        if isinstance(self._bar, Progress):
            self._bar.stop()


def _analyse(args: argparse.Namespace) -> object:
    from compiler.lower import load_spec
    from compiler.pipeline import analyse

    check_spec_path(args.spec)
    require_assembly(load_spec(args.spec, args.include), args.spec)
    with _Progress() as progress:
        analysis = analyse(
            args.spec, workers=args.workers, use_cache=not args.no_cache, progress=progress,
            include=args.include,
        )
    _print_warnings(analysis.spec)
    return analysis


def _console() -> object:
    """A rich console; when output is not a terminal, wide enough for the tables (120)."""
    from rich.console import Console

    return Console() if sys.stdout.isatty() else Console(width=120)


def cmd_costs(args: argparse.Namespace) -> int:
    from rich.console import Console

    from compiler.pipeline import Analysis
    from compiler.report import fatigue_chart, reach_chart, table_two

    analysis = _analyse(args)
    assert isinstance(analysis, Analysis)
    console = _console()
    assert isinstance(console, Console)
    console.print(table_two(analysis.spec, analysis.graph, analysis.costs))
    for task, by_agent in analysis.costs.costs.items():
        for agent, cost in by_agent.items():
            if cost.reason:
                console.print(f"  {task} · {agent}: ∞ because {cost.reason}")
    if analysis.spec.settings.fatigue == "accumulated":
        console.print("  fatigue accumulated: each cost above is the task's with its agent "
                      "rested; `rolecast compile` recomputes them along each agent's tasks in "
                      "the plan, fatigue carried over (docs/language.md, Settings)")
    console.print()
    console.print(reach_chart(analysis.spec, analysis.graph, analysis.costs))
    console.print()
    console.print(fatigue_chart(analysis.spec, analysis.graph, analysis.costs))
    return EXIT_OK


def cmd_compile(args: argparse.Namespace) -> int:
    from rich.console import Console

    from compiler.atomic import check_writable
    from compiler.lower import load_spec
    from compiler.pipeline import compile_spec, default_plan_path
    from compiler.plan import write_plan
    from compiler.report import hyperarc_table, solver_summary, table_two, timeline

    check_spec_path(args.spec)
    output = args.output or (STDIN if args.spec == STDIN else str(default_plan_path(args.spec)))
    if output != STDIN:
        check_writable(output)
    require_assembly(load_spec(args.spec, args.include), args.spec)
    with _Progress() as progress:
        analysis, solution, plan = compile_spec(
            args.spec, workers=args.workers, use_cache=not args.no_cache, solver=args.solver,
            time_limit=args.time_limit, progress=progress, include=args.include)
    _print_warnings(analysis.spec)
    if output == STDIN:
        sys.stdout.write(plan.to_json())
        sys.stdout.flush()
        console = Console(stderr=True, width=120)
    else:
        write_plan(plan, output)
        found = _console()
        assert isinstance(found, Console)
        console = found
    assigned = {t.name: t.agent for t in plan.tasks if t.agent is not None}
    order = [t.name for t in sorted(plan.tasks, key=lambda t: (t.start is None, t.start or 0.0))]
    console.print(table_two(analysis.spec, analysis.graph, solution.costs, order, assigned))
    console.print(hyperarc_table(plan))
    console.print(timeline(plan))
    for line in solver_summary(plan):
        console.print(line, highlight=False)
    console.print("plan written to standard output" if output == STDIN else
                  f"plan written to {output}")
    return EXIT_OK


def cmd_verify(args: argparse.Namespace) -> int:
    from compiler.plan import PlanFileError, read_plan
    from compiler.verify import verify_plan

    if Path(args.plan).is_dir():
        raise UsageError(f"{args.plan} is a directory, not a plan file")
    try:
        plan = read_plan(args.plan)
    except PlanFileError as error:
        print(f"rolecast: error: {error}", file=sys.stderr)
        return EXIT_INVALID
    violations = verify_plan(plan)
    if args.spec and not violations:
        from compiler.verify_costs import against_spec

        if not Path(args.spec).is_file():
            raise UsageError(f"no such spec file: {args.spec}")
        against = against_spec(plan, args.spec, include=args.include, workers=args.workers,
                               use_cache=not args.no_cache)
        for note in against.notes:
            print(f"{args.plan}: note: {note}", file=sys.stderr)
        violations = against.violations
    for violation in violations:
        print(f"{args.plan}: violation: {violation}", file=sys.stderr)
    if violations:
        count = f"{len(violations)} violation{'s' if len(violations) != 1 else ''}"
        print(f"rolecast: error: {args.plan}: {count}", file=sys.stderr)
        return EXIT_INVALID
    spec_too = " and its costs are the spec's" if args.spec else ""
    print(f"{args.plan}: ok (every constraint holds{spec_too}; objective cost "
          f"{plan.objective.cost:.4f}, makespan {plan.objective.makespan:.1f} s)")
    return EXIT_OK


def cmd_schema(args: argparse.Namespace) -> int:
    import json

    from compiler.plan import plan_json_schema

    print(json.dumps(plan_json_schema(), indent=2))
    return EXIT_OK


def cmd_run(args: argparse.Namespace) -> int:
    if args.target == STDIN:
        raise UsageError("run needs a spec or plan file: the dashboard reads the keyboard, so "
                         "standard input cannot also be the spec")
    if Path(args.target).is_dir():
        raise UsageError(f"{args.target} is a directory, not a spec or plan file")
    if args.headless:
        if args.manual:
            raise UsageError("--manual needs the dashboard (a person acknowledges with keys); "
                             "--headless runs the simulated worker")
        from compiler.headless import run_headless

        return int(run_headless(args.target, log=args.log, resume=args.resume, seed=args.seed,
                                include=args.include))
    if not (sys.stdout.isatty() and sys.stdin.isatty()):
        print("rolecast: error: run needs a terminal for its dashboard (standard input or "
              "output is not one); pass --headless to run the plan without it, events to "
              "standard output as JSON lines", file=sys.stderr)
        return EXIT_USAGE
    # The dashboard lives in tui/, imported here only: the compiler never imports textual.
    from tui.app import run_command

    return int(run_command(args.target, speed=args.speed, manual=args.manual, log=args.log,
                           resume=args.resume, seed=args.seed, include=args.include))


def cmd_cache_clear(args: argparse.Namespace) -> int:
    from compiler.reach_cache import ReachCache

    cache = ReachCache()
    removed = cache.clear()
    print(
        f"removed {removed} cached reachability result{'s' if removed != 1 else ''} "
        f"from {cache.directory}"
    )
    return EXIT_OK


def _add_compute_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--workers",
        type=_positive_int,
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


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds, got {text!r}") from None
    if not value > 0:
        raise argparse.ArgumentTypeError("must be more than zero")
    return value


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError("must be at least 1")
    return value


def cmd_model_human(args: argparse.Namespace) -> int:
    from compiler.human_model import model_human_command

    return model_human_command(args.height, args.mass, args.output)


class _Parser(argparse.ArgumentParser):
    """argparse with the one error prefix: `rolecast: error:` whichever subcommand erred, and
    subcommands (at every depth: `model human`, `cache clear`) that take --debug too."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.register("action", "parsers", _SubParsers)

    def error(self, message: str) -> NoReturn:
        self.print_usage(sys.stderr)
        self.exit(EXIT_USAGE, f"rolecast: error: {message}\n")


class _SubParsers(argparse._SubParsersAction):
    """Every subcommand also takes --debug (after its name, where people type it)."""

    def add_parser(self, name: str, **kwargs: Any) -> argparse.ArgumentParser:
        parser = super().add_parser(name, **kwargs)
        parser.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                            help="show tracebacks of internal errors")
        return parser


def _parser() -> argparse.ArgumentParser:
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

    check = sub.add_parser("check", help="check a spec and print a summary")
    check.add_argument("spec")
    _add_include_option(check)
    check.set_defaults(run=cmd_check)

    graph = sub.add_parser("graph", help="print the AND/OR graph")
    graph.add_argument("spec")
    graph.add_argument("--format", choices=("text", "dot", "mermaid"), default="text")
    _add_include_option(graph)
    graph.set_defaults(run=cmd_graph)

    fmt = sub.add_parser("fmt", help="print the spec in its canonical layout")
    fmt.add_argument("spec")
    mode = fmt.add_mutually_exclusive_group()
    mode.add_argument("--check", action="store_true", help="exit 1 if not in canonical layout")
    mode.add_argument("--write", action="store_true", help="rewrite the file in place")
    fmt.set_defaults(run=cmd_fmt)

    model = sub.add_parser("model", help="generate agent models")
    model_sub = model.add_subparsers(dest="model", metavar="MODEL", required=True)
    human = model_sub.add_parser("human", help="write the 31-DOF human model as a URDF")
    human.add_argument("--height", type=float, default=1.75, help="stature in m (default 1.75)")
    human.add_argument("--mass", type=float, default=75.0, help="body mass in kg (default 75)")
    human.add_argument("-o", "--output", help="URDF file to write (default: standard output)")
    human.set_defaults(run=cmd_model_human)

    costs = sub.add_parser("costs", help="print the cost of every task for every agent")
    costs.add_argument("spec")
    _add_compute_options(costs)
    _add_include_option(costs)
    costs.set_defaults(run=cmd_costs)

    compile_ = sub.add_parser("compile", help="compile a spec into an allocation plan")
    compile_.add_argument("spec")
    compile_.add_argument("-o", "--output", help="plan file, `-` for standard output (default: "
                          "NAME.plan.json beside the spec; standard output for a spec from `-`)")
    compile_.add_argument("--solver", choices=("cpsat", "astar"), default=None,
                          help="cpsat (default: the spec's setting) or the paper's A* reference")
    compile_.add_argument("--time-limit", type=_positive_float, default=None,
                          help="seconds for the solver (default: the spec's setting, 30 s)")
    _add_compute_options(compile_)
    _add_include_option(compile_)
    compile_.set_defaults(run=cmd_compile)

    verify = sub.add_parser(
        "verify", help="check every constraint of a plan, without a solver",
        description="Check a plan file on its own: every number is one, every constraint "
        "holds (one alternative per needed node, stage and child order, together groups, one "
        "task at a time per agent, durations) and the costs and the objective add up. "
        "What only the spec knows is out of reach of a plan-only check: whether each cost is "
        "the one the spec and the agents' models give (another agent's cost lowered, a pose's "
        "reachability raised, a skill added), whether the graph is the spec's. --spec SPEC "
        "recomputes those from the spec and compares.",
    )
    verify.add_argument("plan")
    verify.add_argument("--spec", help="recompute the team, the graph and every cost from this "
                        "spec and compare them with the plan's (uses the reachability cache)")
    _add_compute_options(verify)
    _add_include_option(verify)
    verify.set_defaults(run=cmd_verify)

    schema = sub.add_parser("schema", help="print the JSON Schema of the plan file")
    schema.set_defaults(run=cmd_schema)

    run = sub.add_parser("run", help="execute a plan step by step in the terminal dashboard")
    run.add_argument("target", metavar="SPEC_OR_PLAN",
                     help="a .asm spec (compiled first) or a .plan.json plan")
    run.add_argument("--speed", type=_positive_float, default=1.0,
                     help="simulated seconds per real second (default 1)")
    run.add_argument("--manual", action="store_true",
                     help="no simulated worker: every gesture is a key press")
    run.add_argument("--log", help="run log (default: NAME.plan.log beside the plan)")
    run.add_argument("--resume", action="store_true", help="continue a run from its log")
    run.add_argument("--seed", type=int, default=None,
                     help="seed of the simulated worker's gestures")
    _add_include_option(run)
    run.add_argument("--headless", action="store_true",
                     help="no dashboard: run to the end with the simulated worker, each event "
                     "to standard output as a JSON line (also where there is no terminal)")
    run.set_defaults(run=cmd_run)

    cache = sub.add_parser("cache", help="manage the reachability cache")
    cache_sub = cache.add_subparsers(dest="cache", metavar="ACTION", required=True)
    clear = cache_sub.add_parser("clear", help="delete every cached reachability index")
    clear.set_defaults(run=cmd_cache_clear)

    # Pictures of a plan: argparse only here, plotly and viser when a command runs.
    from compiler.pictures.commands import add_picture_commands

    add_picture_commands(sub)
    for extra in _EXTRA_COMMANDS:
        extra(cast("argparse._SubParsersAction[argparse.ArgumentParser]", sub))
    return parser


_EXTRA_COMMANDS: list[Callable[[argparse._SubParsersAction[argparse.ArgumentParser]], None]] = []


def main(argv: Sequence[str] | None = None) -> int:
    parser = _parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:
        return int(exc.code) if isinstance(exc.code, int) else EXIT_USAGE
    if not getattr(args, "run", None):
        parser.print_help(sys.stderr)
        return EXIT_USAGE
    try:
        return int(args.run(args))
    except SpecError as error:
        _print_spec_error(error)
        return EXIT_INVALID
    except NotAnAssembly as error:
        print(error, file=sys.stderr)
        return EXIT_INVALID
    except UsageError as error:
        print(f"rolecast: error: {error}", file=sys.stderr)
        return EXIT_USAGE
    except WriteError as error:
        print(f"rolecast: error: {error}", file=sys.stderr)
        return EXIT_INVALID
    except KeyboardInterrupt:
        print("rolecast: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return EXIT_OK
    except Exception as error:  # noqa: BLE001 - the last line of defence against tracebacks
        if type(error).__name__ == "SearchLimit":
            # The A* reference gave up on an instance too large for it: a limit, not a bug.
            print(f"rolecast: error: {error} (use --solver cpsat)", file=sys.stderr)
            return EXIT_INVALID
        if getattr(args, "debug", False):
            traceback.print_exc()
        print(
            f"rolecast: internal error: {type(error).__name__}: {error}\n"
            "This is a bug in rolecast, not in your spec; run again with --debug for details.",
            file=sys.stderr,
        )
        return EXIT_BUG


if __name__ == "__main__":
    sys.exit(main())
