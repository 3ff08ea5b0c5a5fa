"""`rolecast run SPEC_OR_PLAN` on the dashboard: the checks before it starts, the compile it may
need first (in the app's thread worker), and what is said when it ends.

What to run and the checks are compiler.execution.start's, shared with `--headless`; this
module only adds the dashboard around them.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path

from compiler.base.defaults import ExitCode
from compiler.base.progress import Progress
from compiler.execution.events import WorkerSim
from compiler.execution.runlog import RunLogError, RunStart
from compiler.execution.start import RunTarget
from compiler.plan.model import PlanFileError
from tui.app import RolecastApp, make_app
from tui.screens import Job


def _compile_job(run: RunTarget, resume: bool, sim: WorkerSim, seed: int | None,
                 include: tuple[str, ...] = (), cycles: int | None = None,
                 overwrite: bool = False) -> Job:
    def job(progress: Progress) -> RunStart:
        from compiler.base.atomic import WriteError
        from compiler.base.diagnostics import SpecError, render_all

        try:
            plan = run.compiled_plan(include, progress)
        except SpecError as error:
            raise RunLogError(render_all(error)) from None
        except WriteError as error:
            raise RunLogError(str(error)) from None
        return run.start(plan, resume=resume, sim=sim, seed=seed, cycles=cycles,
                         overwrite=overwrite)

    return job


def run_command(target: str, *, speed: float = 1.0, manual: bool = False, log: str | None = None,
                resume: bool = False, seed: int | None = None,
                include: Sequence[str] = (), cycles: int | None = None,
                overwrite: bool = False) -> int:
    """`rolecast run SPEC_OR_PLAN`: 0 when the dashboard is quit, 1 for a spec, plan or log
    problem, 2 for a file that is not there. Errors are printed to stderr as `rolecast: error:`
    lines (a spec's as `FILE:L:C: error:`), never as a traceback."""
    path = Path(target)
    if path.is_dir():
        print(f"rolecast: error: {target} is a directory, not a spec or plan file",
              file=sys.stderr)
        return ExitCode.USAGE
    if not path.is_file():
        print(f"rolecast: error: no such file: {target}", file=sys.stderr)
        return ExitCode.USAGE
    run = RunTarget.of(target, log)
    sim = WorkerSim(enabled=not manual)
    try:
        run.check_log(resume, overwrite)
        if run.is_spec:
            _check_spec(run, target, tuple(include))
        if run.is_spec and not (resume and run.plan_path.is_file()):
            app = make_app(job=_compile_job(run, resume, sim, seed, tuple(include), cycles,
                                            overwrite), target=target, speed=speed)
        else:
            from compiler.execution.start import read_plan_to_run

            plan = (run.resumed_plan(tuple(include), f" (remove {run.log_path} to start again)")
                    if run.is_spec else read_plan_to_run(run.plan_path))
            start = run.start(plan, resume=resume, sim=sim, seed=seed, cycles=cycles,
                              overwrite=overwrite)
            app = make_app(start=start, speed=speed, target=target)
    except (PlanFileError, RunLogError) as error:
        print(f"rolecast: error: {error}", file=sys.stderr)
        return ExitCode.INVALID
    except _SpecProblem as problem:
        print(problem, file=sys.stderr)
        return ExitCode.INVALID
    _quit_on_signals(app)
    try:
        app.run()
    finally:
        app.stop_session()  # an exit by a signal: the clock is logged all the same
        if app.start is not None:
            app.start.log.close()
    for note in app.notes:
        print(f"rolecast run: {note}", file=sys.stderr)
    session = app.session
    if session is not None:
        done, total = session.done_count()
        state = "done" if session.finished else "stopped (continue with --resume)"
        shift = f"cycle {session.cycle} of {session.cycles}, " if session.cycles > 1 else ""
        print(f"rolecast run: {shift}{done}/{total} tasks, t = {session.clock:.1f} s, {state}; "
              f"log {run.log_path}")
    return app.return_code or ExitCode.OK


class _SpecProblem(Exception):
    """A spec that cannot run, with its message already in the CLI's words."""


def _check_spec(run: RunTarget, target: str, include: tuple[str, ...] = ()) -> None:
    """Before the dashboard starts: the spec parses and has an assembly of its own."""
    from compiler.base.diagnostics import NotAnAssembly, SpecError, render_all

    try:
        run.check_spec(target, include)
    except SpecError as error:
        raise _SpecProblem(render_all(error)) from None
    except NotAnAssembly as error:
        raise _SpecProblem(str(error)) from None


def _quit_on_signals(app: RolecastApp) -> None:
    """SIGTERM and SIGHUP (a closed terminal) quit the dashboard as `q` does, clock logged."""
    import signal

    def quit_app(signum: int, frame: object) -> None:
        app.call_later(app.exit)

    for name in ("SIGTERM", "SIGHUP"):
        number = getattr(signal, name, None)
        if number is not None:
            signal.signal(number, quit_app)
