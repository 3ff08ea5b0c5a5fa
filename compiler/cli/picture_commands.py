"""`rolecast report` and `rolecast view`: the pictures of compiler/pictures/ on the command line.

This module only declares the arguments (argparse, nothing heavier); each command imports what
it draws with when it runs, so `rolecast --help` and every other command never load plotly,
viser or the pipeline for it.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from compiler.base.defaults import ExitCode
from compiler.base.text import shown
from compiler.cli.common import UsageError

if TYPE_CHECKING:
    from compiler.plan.model import Plan


def default_report_path(plan: str) -> Path:
    """`NAME.report.html` beside `NAME.plan.json`."""
    path = Path(plan)
    return path.with_name(path.name.removesuffix(".json").removesuffix(".plan") + ".report.html")


def cmd_report(args: argparse.Namespace) -> int:
    from compiler.base.atomic import check_writable
    from compiler.plan import read_plan

    if args.plan == "-" or Path(args.plan).is_dir():
        raise UsageError(f"{args.plan} is not a plan file (report reads a .plan.json)")
    if not Path(args.plan).is_file():
        raise UsageError(f"no such plan file: {args.plan}")
    output = args.output or str(default_report_path(args.plan))
    check_writable(output)
    plan = read_plan(args.plan)
    from compiler.pictures.report_html import write_report
    from compiler.plan.verify import verify_plan

    violations = verify_plan(plan)
    for violation in violations[:10]:
        print(shown(f"{args.plan}: violation: {violation}"), file=sys.stderr)
    write_report(plan, output, violations=[str(v) for v in violations])
    status = "" if not violations else (
        f" (the plan does not verify: {len(violations)} violations, shown at the top)")
    print(shown(f"report of {args.plan} written to {output}{status}"))
    return ExitCode.OK


def _unverified(plan: Plan) -> list[str]:
    """A plan file is drawn as it states its postures: where it does not verify (edited by hand,
    tampered with), the scene and the terminal say so first, as the report does at its top."""
    from compiler.plan.verify import verify_plan

    violations = verify_plan(plan)
    if not violations:
        return []
    head = (f"the plan does not verify ({len(violations)} violation"
            f"{'s' if len(violations) != 1 else ''}; `rolecast verify` lists them): what is "
            "drawn is what the plan states, not what its models give")
    return [head] + [f"violation: {v}" for v in violations[:5]]


def cmd_view(args: argparse.Namespace) -> int:
    from compiler.bodies.urdf import ModelError
    from compiler.plan import PlanFileError

    target = args.target
    _check_view_target(target, args.include)
    from compiler.pictures.localhost import PortError, bind

    try:  # before the compile: a port that cannot be had is said in a second, not a minute
        sock = bind(args.port)
    except PortError as error:
        raise UsageError(str(error)) from None
    from compiler.pictures.cell import load_cell

    try:
        cell = load_cell(target, include=args.include, workers=args.workers,
                         use_cache=not args.no_cache)
    except (PlanFileError, ModelError, FileNotFoundError) as error:
        sock.close()
        print(f"rolecast: error: {shown(str(error))}", file=sys.stderr)
        return ExitCode.INVALID
    if Path(target).suffix != ".asm":
        cell.notes[:0] = _unverified(cell.plan)
    tasks = {t.name for t in cell.plan.tasks}
    if args.task is not None and args.task not in tasks:
        sock.close()
        raise UsageError(f"no task {args.task!r} in the plan; its tasks: "
                         + ", ".join(sorted(tasks)))
    from compiler.pictures.serve import start

    stopping = _on_signals()  # before the URL is out: whoever reads it may stop us at once
    server, _ = start(cell, sock, task=args.task)
    port = server.get_port()
    url = f"http://127.0.0.1:{port}"
    moved = f" (port {args.port} is taken)" if port != args.port else ""
    for note in list(cell.plan.solver.notes) + cell.notes:
        print(f"rolecast view: note: {shown(note)}", file=sys.stderr)
    print(f"rolecast view: the cell of {shown(target)} at {url}{moved}; Ctrl-C stops it",
          flush=True)
    if not args.no_browser:
        import webbrowser

        webbrowser.open(url)
    _serve_until_stopped(server, stopping)
    return ExitCode.OK


def _check_view_target(target: str, include: Sequence[str]) -> None:
    """UsageError for what is no spec or plan file; SpecError for a spec that is a module (it
    has no cell) or does not load."""
    if target == "-" or Path(target).is_dir():
        raise UsageError(f"{target} is not a spec or plan file")
    if not Path(target).is_file():
        what = "spec" if Path(target).suffix == ".asm" else "plan"
        raise UsageError(f"no such {what} file: {target}")
    if Path(target).suffix == ".asm":
        from compiler.andor.load import load_spec
        from compiler.language.spec import require_assembly

        require_assembly(load_spec(target, include), target)


def _serve_until_stopped(server: Any, stopping: list[int]) -> None:
    """Serve until a signal or Ctrl-C, then stop the server quietly."""
    try:
        while not stopping:
            time.sleep(0.2)
    except KeyboardInterrupt:
        pass
    import contextlib
    import io

    with contextlib.redirect_stdout(io.StringIO()):  # viser says it stopped, in its own words
        server.stop()
    print("rolecast view: stopped", flush=True)


def _on_signals() -> list[int]:
    """Ctrl-C (SIGINT) and SIGTERM stop the view cleanly: the returned list gets the signal.

    The handler only appends to a list, taking no lock: a handler that set a threading.Event
    could run while the main thread held that Event's own lock inside its wait, and wait for
    it forever (measured: about one stop in ten hung). Set here, after the spec is compiled,
    because CP-SAT's native SIGINT handler, installed while it solves, leaves SIGINT at the
    default action behind it (measured: the process died of the signal instead of stopping
    its server)."""
    import signal

    received: list[int] = []

    def handler(signum: int, frame: Any) -> None:
        received.append(signum)

    signal.signal(signal.SIGINT, handler)
    signal.signal(signal.SIGTERM, handler)
    return received


def add_picture_commands(sub: Any) -> None:
    """`report` and `view`, added to rolecast's subcommands."""
    from compiler.cli.parser import _add_compute_options, _add_include_option

    report = sub.add_parser(
        "report", help="write the plan as one self-contained HTML page (charts, tables, graph)",
        description="Write one HTML file that opens offline in any browser: the objective and "
        "what the solver proved, the timeline as a Gantt chart, the paper's Table II with the "
        "reason of every infinity, Figs. 4 and 5, the AND/OR graph with the chosen hyperarcs, "
        "and per task why its agent was chosen. Every number is the plan's own.")
    report.add_argument("plan", help="a .plan.json file")
    report.add_argument("-o", "--output", help="HTML file to write (default: NAME.report.html "
                        "beside the plan)")
    report.set_defaults(run=cmd_report)

    view = sub.add_parser(
        "view", help="show the cell in 3D in the browser (agents, poses, reach points, postures)",
        description="Serve a 3D scene of the cell on localhost: every agent's model at its "
        "base, every pose as a named frame with its reachability sphere's points (green "
        "reached, red not, grey where D was read from a map), and a task selector that puts "
        "every agent in the configuration its cost was computed at, the load at its TCP and the "
        "cost terms beside it. A spec is compiled first (the reachability cache is used); the "
        "plan file is not written. Only this machine's own pages may connect (a request must "
        "name 127.0.0.1:PORT or localhost:PORT, a websocket come from that page).")
    view.add_argument("target", metavar="SPEC_OR_PLAN",
                      help="a .asm spec (compiled first) or a .plan.json plan")
    view.add_argument("--port", type=_port, default=8080,
                      help="port on 127.0.0.1 (default 8080; if it is taken, the first free "
                      "one of the next 9; only this machine's own pages may connect)")
    view.add_argument("--no-browser", action="store_true", help="do not open a browser")
    view.add_argument("--task", help="the task shown first (default: every agent at rest)")
    _add_compute_options(view)
    _add_include_option(view)
    view.set_defaults(run=cmd_view)


def _port(text: str) -> int:
    if not text.isascii():
        raise argparse.ArgumentTypeError(f"expected a port number, got {text!r}: numbers are "
                                         "written with the digits 0-9")
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a port number, got {text!r}") from None
    if not 1 <= value <= 65535:
        raise argparse.ArgumentTypeError("must be between 1 and 65535")
    return value
