"""Starting a run, the same way for the dashboard and `rolecast run --headless`: what to run
(a plan, or a spec compiled first), which log, and the checks made before anything is written.

A run starts only on a plan that verifies (compiler.plan.verify): a plan edited by hand or by
another tool reaches the Session whole and consistent, never as a traceback in the dashboard,
a half log or a run that waits forever (two tasks of a `together` on one agent).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from compiler.base.progress import Progress
from compiler.execution.events import WorkerSim
from compiler.execution.replanning import SolverReplan
from compiler.execution.runlog import (
    NO_LOG,
    LogExists,
    RunLogError,
    RunStart,
    default_log_path,
    exists_message,
    is_stream,
    log_in_the_way,
    open_run,
)
from compiler.language.spec import Spec, require_assembly
from compiler.plan.model import NoFatigueModel, Plan, PlanFileError
from compiler.plan.read import read_plan, write_plan
from compiler.plan.verify import verify_plan
from compiler.plan.verify_physics import physics_gaps

MAX_SHOWN = 20
"""Violations listed when a run refuses a plan (the rest are counted)."""


def read_plan_to_run(path: str | Path) -> Plan:
    """A plan file read and checked exactly as `rolecast verify` checks it; PlanFileError says
    what is wrong with anything else."""
    where = str(path)
    plan = read_plan(path)
    violations = verify_plan(plan)
    if violations:
        lines = [f"{where}: violation: {v}" for v in violations[:MAX_SHOWN]]
        if len(violations) > MAX_SHOWN:
            lines.append(f"... and {len(violations) - MAX_SHOWN} more")
        count = f"{len(violations)} violation{'s' if len(violations) != 1 else ''}"
        raise PlanFileError(f"{where} does not verify ({count}; `rolecast verify` says the "
                            "same), so it is not run:\n" + "\n".join(lines))
    try:
        plan.fatigue_models()  # the run's fatigue is the plan's model, and nothing else
    except NoFatigueModel as error:
        raise PlanFileError(f"{where}: {error}, so it is not run") from None
    return plan


def solver_notes(plan: Plan) -> list[str]:
    """What a run should tell the user about the plan it runs: a plan that is not proven optimal
    (or not the solver's own) says so, with the plan's own reasons."""
    solver = plan.solver
    if solver.status == "OPTIMAL" and not solver.notes:
        return []
    what = {"FEASIBLE": "not proven optimal", "HEURISTIC": "HEURISTIC (not the solver's plan)"}
    head = f"the plan is {what.get(solver.status, solver.status)}" if (
        solver.status != "OPTIMAL") else "about the plan"
    return [f"{head}: {note}" for note in solver.notes] or [head]


@dataclass(frozen=True)
class RunTarget:
    """What `rolecast run TARGET` runs: a plan file, or a spec whose plan is written beside it."""

    path: Path
    is_spec: bool
    plan_path: Path
    log_path: Path

    @staticmethod
    def of(target: str, log: str | None = None) -> RunTarget:
        path = Path(target)
        is_spec = path.suffix == ".asm"
        plan_path = path.with_name(path.name.removesuffix(".asm") + ".plan.json") if (
            is_spec) else path
        return RunTarget(path, is_spec, plan_path,
                         Path(log) if log else default_log_path(plan_path))

    def check_log(self, resume: bool, overwrite: bool = False) -> None:
        """A fresh run never overwrites a log unless told to (RunLogError, LogExists); `-` (no
        log) and a device or a FIFO (a stream) are never in the way."""
        if resume and overwrite:
            raise RunLogError("--resume continues the run in the log and --overwrite replaces "
                              "it: give one of them")
        if str(self.log_path) == NO_LOG or is_stream(self.log_path):
            return
        if self.log_path.is_dir():
            raise RunLogError(f"cannot write {self.log_path}: it is a directory")
        if not resume and not overwrite and log_in_the_way(self.log_path):
            raise LogExists(exists_message(self.log_path))

    def check_spec(self, shown: str, include: Sequence[str] = ()) -> Spec:
        """The spec to run: it loads and has an assembly (SpecError, NotAnAssembly)."""
        from compiler.andor.load import load_spec

        spec = load_spec(self.path, include)
        require_assembly(spec, shown)
        return spec

    def resumed_plan(self, include: Sequence[str] = (), remedy: str = "") -> Plan:
        """The plan a spec's killed run was compiled to, refused when the spec changed since."""
        from compiler.andor.load import load_spec

        plan = read_plan_to_run(self.plan_path)
        if load_spec(self.path, include).sha256 != plan.spec.sha256:
            raise RunLogError(f"{self.path} changed since {self.plan_path} was compiled for this "
                              f"run; the run cannot resume{remedy}")
        return plan

    def compiled_plan(self, include: Sequence[str] = (), progress: Progress | None = None
                      ) -> Plan:
        """The spec compiled, its plan written beside it (WriteError if it cannot be)."""
        from compiler.pipeline import compile_spec

        _, _, plan = compile_spec(self.path, progress=progress, include=include)
        return write_plan(plan, self.plan_path)  # the plan as its file has it: a resume's

    def start(self, plan: Plan, *, resume: bool, sim: WorkerSim, seed: int | None,
              cycles: int | None = None, overwrite: bool = False) -> RunStart:
        """The run opened (or resumed from its log), with what to tell the user about the plan.
        `cycles`: a shift of that many cycles of the plan (`--shift N`); `overwrite`: a log
        that is there is replaced by this run's."""
        start = open_run(plan, plan_path=str(self.plan_path), log_path=self.log_path,
                         resume=resume, sim=sim, seed=seed, replan=SolverReplan(plan),
                         cycles=cycles, overwrite=overwrite)
        start.notes.extend(solver_notes(plan))
        start.notes.extend(f"costs not physically checked: {gap}" for gap in physics_gaps(plan))
        return start
