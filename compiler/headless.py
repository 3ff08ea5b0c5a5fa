"""`rolecast run --headless`: a plan carried out without the dashboard, for scripts and CI.

The same Session, log and resume as the dashboard (compiler/execute.py, compiler/runlog.py), driven
to the end with the simulated worker instead of a clock: each event goes to standard output as one
JSON line (the line the log gets), and the summary to standard error. Without a terminal this is
the only way `run` works: a full-screen app cannot draw into a pipe.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from compiler.execute import Event, WorkerSim
from compiler.plan_view import PlanDataError, SolverReplan, read_plan_data, solver_notes
from compiler.runlog import LogExists, RunLogError, default_log_path, log_in_the_way, open_run


def _plan_data(path: Path, plan_path: Path, resume: bool,
               include: Sequence[str] = ()) -> dict[str, Any]:
    """The plan to run: read, or compiled from the spec first (written beside it)."""
    if path.suffix != ".asm":
        return read_plan_data(path)
    from compiler.andor.load import load_spec

    if resume and plan_path.is_file():
        data = read_plan_data(plan_path)
        if load_spec(path, include).sha256 != data.get("spec", {}).get("sha256"):
            raise RunLogError(f"{path} changed since {plan_path} was compiled for this run; the "
                              "run cannot resume")
        return data
    from compiler.pipeline import compile_spec
    from compiler.plan.read import write_plan

    _, _, plan = compile_spec(path, include=include)
    write_plan(plan, plan_path)
    loaded: dict[str, Any] = json.loads(plan.to_json())
    return loaded


def run_headless(target: str, *, log: str | None = None, resume: bool = False,
                 seed: int | None = None, include: Sequence[str] = ()) -> int:
    """0 when the run ended (or stopped where a person is needed), 1 for a plan or log problem,
    2 for a file that is not there. SpecError and WriteError reach the CLI's handlers."""
    path = Path(target)
    if not path.is_file():
        print(f"rolecast: error: no such file: {target}", file=sys.stderr)
        return 2
    is_spec = path.suffix == ".asm"
    plan_path = path.with_name(path.name.removesuffix(".asm") + ".plan.json") if is_spec else path
    log_path = Path(log) if log else default_log_path(plan_path)
    try:
        if log_path.is_dir():
            raise RunLogError(f"cannot write {log_path}: it is a directory")
        if not resume and log_in_the_way(log_path):
            raise LogExists(f"{log_path} exists: pass --resume to continue that run, "
                            "or remove the file to start again")
        if is_spec:
            from compiler.andor.load import load_spec
            from compiler.language.spec import require_assembly

            require_assembly(load_spec(path, include), target)
        data = _plan_data(path, plan_path, resume, include)
        start = open_run(data, plan_path=str(plan_path), log_path=log_path, resume=resume,
                         sim=WorkerSim(), seed=seed, replan=SolverReplan(data))
    except (PlanDataError, RunLogError) as error:
        print(f"rolecast: error: {error}", file=sys.stderr)
        return 1
    start.notes.extend(solver_notes(data))
    session = start.session

    def emit(event: Event) -> None:
        sys.stdout.write(json.dumps(event, separators=(",", ":")) + "\n")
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
    print(f"rolecast run: {done}/{total} tasks, t = {session.clock:.1f} s, {state}; "
          f"log {log_path}", file=sys.stderr)
    return 0
