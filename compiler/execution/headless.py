"""`rolecast run --headless`: a plan carried out without the dashboard, for scripts and CI.

The same Session, log and resume as the dashboard (compiler/execution/), driven to the end with
the simulated worker instead of a clock: each event goes to standard output as one JSON line
(the line the log gets, with the agents a start puts to work and each agent's V where a task
ends: compiler.execution.stream), and the summary to standard error. Without a terminal this is
the only way `run` works: a full-screen app cannot draw into a pipe.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence
from pathlib import Path

from compiler.base.defaults import ExitCode
from compiler.execution.events import Event, WorkerSim
from compiler.execution.runlog import NO_LOG, RunLogError
from compiler.execution.start import RunTarget, read_plan_to_run
from compiler.execution.stream import stream_line
from compiler.plan.model import PlanFileError


def run_headless(target: str, *, log: str | None = None, resume: bool = False,
                 seed: int | None = None, include: Sequence[str] = (),
                 cycles: int | None = None, overwrite: bool = False) -> int:
    """0 when the run ended (or stopped where a person is needed), 1 for a plan or log problem,
    2 for a file that is not there. SpecError and WriteError reach the CLI's handlers."""
    if not Path(target).is_file():
        print(f"rolecast: error: no such file: {target}", file=sys.stderr)
        return ExitCode.USAGE
    run = RunTarget.of(target, log)
    try:
        run.check_log(resume, overwrite)
        if not run.is_spec:
            plan = read_plan_to_run(run.path)
        else:
            run.check_spec(target, include)
            plan = (run.resumed_plan(include) if resume and run.plan_path.is_file()
                    else run.compiled_plan(include))
        start = run.start(plan, resume=resume, sim=WorkerSim(), seed=seed, cycles=cycles,
                          overwrite=overwrite)
    except (PlanFileError, RunLogError) as error:
        print(f"rolecast: error: {error}", file=sys.stderr)
        return ExitCode.INVALID
    session = start.session

    def emit(event: Event) -> None:
        agents = {t: a for t, (a, _, _) in session.allocation.tasks.items()}
        fatigue = {a.name: session.fatigue(a.name, session.clock) for a in session.plan.agents}
        line = stream_line(event, agents, fatigue)
        sys.stdout.write(json.dumps(line, separators=(",", ":")) + "\n")
        sys.stdout.flush()

    session.on_event = emit
    try:
        session.run_to_end()
    finally:
        start.log.close()
    for note in start.notes:
        print(f"rolecast run: {note}", file=sys.stderr)
    done, total = session.done_count()
    state = "done" if session.finished else "stopped: a person is needed (run the dashboard)"
    shift = f"cycle {session.cycle} of {session.cycles}, " if session.cycles > 1 else ""
    kept = "no log" if start.log.path == Path(NO_LOG) else f"log {run.log_path}"
    print(f"rolecast run: {shift}{done}/{total} tasks, t = {session.clock:.1f} s, {state}; "
          f"{kept}", file=sys.stderr)
    return ExitCode.OK
