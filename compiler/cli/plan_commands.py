"""The commands that start from a plan: `verify`, `schema` and `run` (the dashboard, or
`--headless` for scripts).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from compiler.base.defaults import ExitCode
from compiler.base.text import shown
from compiler.cli.common import STDIN, UsageError


def cmd_verify(args: argparse.Namespace) -> int:
    from compiler.plan.read import read_plan
    from compiler.plan.verify import verify_plan

    if Path(args.plan).is_dir():
        raise UsageError(f"{args.plan} is a directory, not a plan file")
    plan = read_plan(args.plan)
    violations = verify_plan(plan)
    if args.spec and not violations:
        from compiler.plan.against_spec import against_spec

        if not Path(args.spec).is_file():
            raise UsageError(f"no such spec file: {args.spec}")
        against = against_spec(plan, args.spec, include=args.include, workers=args.workers,
                               use_cache=not args.no_cache)
        for note in against.notes:
            print(shown(f"{args.plan}: note: {note}"), file=sys.stderr)
        violations = against.violations
    for violation in violations:
        print(shown(f"{args.plan}: violation: {violation}"), file=sys.stderr)
    if violations:
        count = f"{len(violations)} violation{'s' if len(violations) != 1 else ''}"
        print(shown(f"rolecast: error: {args.plan}: {count}"), file=sys.stderr)
        return ExitCode.INVALID
    spec_too = " and its costs are the spec's" if args.spec else ""
    unchecked = ""
    if not args.spec:
        from compiler.plan.verify_physics import physics_gaps

        gaps = physics_gaps(plan)
        for gap in gaps:
            print(shown(f"{args.plan}: note: physics not checked: {gap}"), file=sys.stderr)
        unchecked = "; physics NOT checked, see the notes" if gaps else ""
    print(f"{args.plan}: ok (every constraint holds{spec_too}{unchecked}; objective cost "
          f"{plan.objective.cost:.4f}, makespan {plan.objective.makespan:.1f} s)")
    return ExitCode.OK


def cmd_schema(args: argparse.Namespace) -> int:
    import json

    if getattr(args, "shift", False):
        from compiler.shift.model import shift_json_schema

        print(json.dumps(shift_json_schema(), indent=2))
        return ExitCode.OK
    if getattr(args, "events", False):
        from compiler.execution.stream import events_json_schema

        print(json.dumps(events_json_schema(), indent=2))
        return ExitCode.OK
    from compiler.plan.read import plan_json_schema

    print(json.dumps(plan_json_schema(), indent=2))
    return ExitCode.OK


def cmd_run(args: argparse.Namespace) -> int:
    if args.target == STDIN:
        raise UsageError("run needs a spec or plan file: the dashboard reads the keyboard, so "
                         "standard input cannot also be the spec")
    if Path(args.target).is_dir():
        raise UsageError(f"{args.target} is a directory, not a spec or plan file")
    if args.resume and args.overwrite:
        raise UsageError("--resume continues the run in the log and --overwrite replaces it: "
                         "give one of them")
    if args.headless:
        if args.manual:
            raise UsageError("--manual needs the dashboard (a person acknowledges with keys); "
                             "--headless runs the simulated worker")
        from compiler.execution.headless import run_headless

        return int(run_headless(args.target, log=args.log, resume=args.resume, seed=args.seed,
                                include=args.include, cycles=args.shift,
                                overwrite=args.overwrite))
    if args.log == "-":
        raise UsageError("--log - keeps no log, which only a headless run may do (its events "
                         "are on standard output); the dashboard needs a log file")
    if not (sys.stdout.isatty() and sys.stdin.isatty()):
        print("rolecast: error: run needs a terminal for its dashboard (standard input or "
              "output is not one); pass --headless to run the plan without it, events to "
              "standard output as JSON lines", file=sys.stderr)
        return ExitCode.USAGE
    # The dashboard lives in tui/, imported here only: the compiler never imports textual.
    from tui.run import run_command

    return int(run_command(args.target, speed=args.speed, manual=args.manual, log=args.log,
                           resume=args.resume, seed=args.seed, include=args.include,
                           cycles=args.shift, overwrite=args.overwrite))
