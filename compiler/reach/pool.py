"""Agent dexterity: the reachability index D = R / N of eq. (2), for every (agent, action pose).

Section III.B of the paper: the action's position is mapped into the agent's frame; N points are
drawn uniformly on a sphere of radius r around it; each gets a TCP frame whose z axis is radial,
pointing at the centre; IK is tried, and on failure the frame is turned about its z axis by the step
until a solution is found or the turns run out. R counts the points with a valid solution. "IK is
tried" means: from several fixed seeds (compiler.bodies.ik_precheck.start_seeds), because R is about
whether a solution exists and one local IK from one seed misses some that do. A pose with an
orientation gives every point that orientation instead of the radial one (`oriented_frames`). A
human stands with the soles and the waist held and D is computed for each hand; which hand a task
uses is the cost stage's choice (compiler.cost). Robots have a fixed base.

Beside R, a job returns every configuration the seeds reach at the pose itself (`_at_pose`):
the candidates for the posture the effort stage holds there.

Work is split into jobs, one per (agent model, TCP, pose in the agent frame): a job's answer
depends on nothing else, so jobs run in a process pool in any order and are cached on disk under
a hash of their inputs; the sampling seed of a job is derived from the spec's seed and the pose,
never from the order of the jobs, so the number of workers cannot change a result.
"""

from __future__ import annotations

import hashlib
import os
import signal
import threading
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from multiprocessing import get_context
from multiprocessing.context import BaseContext

from pydantic import ValidationError

from compiler.base.choices import AgentKind
from compiler.bodies.ik_settings import Tolerances
from compiler.bodies.kinematics import AgentModel, hand_of
from compiler.reach import map_lookup
from compiler.reach.cache import ReachCache
from compiler.reach.map_file import ReachMap
from compiler.reach.map_lookup import MapAnswer
from compiler.reach.problem import (
    Job,
    ReachProblem,
    ReachProgress,
    ReachResult,
    ReachSource,
    TcpReach,
    in_agent_frame,
    sampling_seed,
)
from compiler.reach.search import pose_only, solve_job
from compiler.reach.solvers import agent_model


def jobs_of(problem: ReachProblem, tolerances: Tolerances) -> list[Job]:
    """One job per TCP; loading the model here raises a ModelError before any IK runs."""
    model = agent_model(problem.urdf, problem.kind, problem.source)
    tcps = problem.tcp or model.default_tcp()
    for tcp in tcps:
        model.chain(tcp)
    centre, orientation = in_agent_frame(problem)
    seed = sampling_seed(problem.seed, centre, problem.radius, problem.samples)
    return [Job(problem.urdf, problem.kind, problem.source, tcp, centre, orientation,
                 problem.radius, problem.samples, problem.step, seed, tolerances)
            for tcp in tcps]


def _cached(work: Mapping[str, object], cache: ReachCache | None) -> dict[str, TcpReach]:
    """The answers the cache holds for these entries; an entry that is not what we wrote is
    left out (recomputed and overwritten)."""
    answers: dict[str, TcpReach] = {}
    if cache is None:
        return answers
    for entry in work:
        stored = cache.get(entry)
        if stored is None:
            continue
        try:
            answers[entry] = TcpReach.model_validate(stored)
        except ValidationError:
            pass
    return answers


def reachability(problems: Iterable[ReachProblem], *, workers: int | None = None,
                 cache: ReachCache | None = None, progress: ReachProgress | None = None,
                 tolerances: Tolerances | None = None,
                 maps: Sequence[ReachMap] = ()) -> dict[tuple[str, str], ReachResult]:
    """D for every (agent, pose) of `problems`, keyed by `(agent, pose)`.

    Raises compiler.bodies.kinematics.ModelError, before any IK, for a model that cannot be loaded
    or a TCP frame it does not have. `workers` defaults to os.cpu_count(); `cache=None` computes
    everything afresh (`--no-cache`); `progress(done, total)` counts jobs (one per TCP and distinct
    pose in the agent frame), cached ones included. With `maps`, D of a pose a map answers for
    (compiler.reach.map_lookup) is read from it and only the configurations at the pose itself
    are computed; every result says where its D came from (`ReachResult.source`)."""
    tolerances = tolerances or Tolerances()
    problems = list(problems)
    plan = {p.key: (p.kind, jobs_of(p, tolerances)) for p in problems}
    looked: dict[tuple[str, str], MapAnswer | ReachSource] = {
        p.key: map_lookup.answer(p, tuple(job.tcp for job in plan[p.key][1]), maps, tolerances)
        for p in problems} if maps else {}
    work: dict[str, tuple[Solve, Job]] = {}
    for key, (_, jobs) in plan.items():
        found = looked.get(key)
        for job in jobs:
            if not isinstance(found, MapAnswer):
                work[job.key] = (solve_job, job)
            elif found.d[job.tcp] > 0:
                work[pose_key(job)] = (pose_only, job)
    answers = _cached(work, cache)
    done, total = len(answers), len(work)
    if progress is not None:
        progress(done, total)
    missing = [(entry, solve, job) for entry, (solve, job) in work.items()
               if entry not in answers]
    for entry, answer in _run(missing, workers or os.cpu_count() or 1):
        answers[entry] = answer
        if cache is not None:
            cache.put(entry, answer.model_dump())
        done += 1
        if progress is not None:
            progress(done, total)
    out: dict[tuple[str, str], ReachResult] = {}
    for key, (kind, jobs) in plan.items():
        found = looked.get(key, ReachSource())
        if isinstance(found, MapAnswer):
            tcp_answers = [_from_map(answers, job, found.d[job.tcp]) for job in jobs]
            source = found.source
        else:
            tcp_answers = [answers[job.key] for job in jobs]
            source = found
        out[key] = _combine(kind, [_in_joint_order(a, job) for a, job in zip(tcp_answers, jobs,
                                                                             strict=True)],
                            agent_model(jobs[0].urdf, kind, jobs[0].source), source)
    return out


Solve = Callable[[Job], TcpReach]


def pose_key(job: Job) -> str:
    """The cache key of a job's configurations at the pose alone (its D read from a map)."""
    return hashlib.sha256(f"{job.key}/at-pose".encode()).hexdigest()


def _from_map(answers: Mapping[str, TcpReach], job: Job, d: float) -> TcpReach:
    """A TCP's answer with D from a map: the configurations at the pose computed here (none
    when D = 0, as for an exact R = 0), R the equivalent count D * N rounded."""
    r = round(d * job.samples)
    if d <= 0:
        return TcpReach(tcp=job.tcp, R=0, N=job.samples, solutions=[], reachable=False,
                        reached=[], D=0.0)
    return answers[pose_key(job)].model_copy(update={"R": r, "N": job.samples, "D": d,
                                                     "reached": []})


def _in_joint_order(answer: TcpReach, job: Job) -> TcpReach:
    """Every solution with its joints in the model's order, wherever the answer came from.

    The one place the order is set: a cache entry is JSON with sorted keys, a computed answer
    follows the model, and a plan must be the same bytes warm or cold."""
    names = agent_model(job.urdf, job.kind, job.source).joint_names

    def ordered(q: dict[str, float]) -> dict[str, float]:
        out = {name: q[name] for name in names if name in q}
        out.update((name, value) for name, value in q.items() if name not in out)
        return out

    solutions = [ordered(q) for q in answer.solutions]
    if all(list(a) == list(b) for a, b in zip(solutions, answer.solutions, strict=True)):
        return answer
    return answer.model_copy(update={"solutions": solutions})


def _combine(kind: AgentKind, answers: list[TcpReach], model: AgentModel,
             source: ReachSource) -> ReachResult:
    """The TCP with the larger R (eq. 2: a human's better hand); on a tie the one the agent lists
    first (compiler.cost.hands.pick_hand states the rule once for the whole cost stage)."""
    best = answers[0]
    for answer in answers[1:]:
        if answer.d > best.d:
            best = answer
    q = model.q_dict(model.q_vector(best.solutions[0])) if best.solutions else {}
    return ReachResult(R=best.R, N=best.N, D=best.d, tcp=best.tcp, hand=hand_of(kind, best.tcp),
                       q=q, by_tcp={a.tcp: a.R for a in answers},
                       tcps={a.tcp: a for a in answers}, source=source)


def _run(jobs: list[tuple[str, Solve, Job]],
         workers: int) -> Iterable[tuple[str, TcpReach]]:
    """Solve jobs here when one worker (or one job) would do, else in a process pool."""
    if workers <= 1 or len(jobs) <= 1:
        for key, solve, job in jobs:
            yield key, solve(job)
        return
    # Heavier jobs (humans, whole spheres) first, so the last worker to finish has a short one.
    ordered = sorted(jobs, key=lambda w: (w[2].kind != "human", w[1] is not solve_job, w[0]))
    done: set[str] = set()
    try:
        with ProcessPoolExecutor(max_workers=min(workers, len(jobs)), mp_context=_context(),
                                 initializer=_die_with_parent, initargs=(os.getpid(),)) as pool:
            futures = {pool.submit(solve, job): key for key, solve, job in ordered}
            for future in as_completed(futures):
                key = futures[future]
                answer = future.result()
                done.add(key)
                yield key, answer
    except (OSError, ValueError, BrokenProcessPool):
        # A pool that cannot start (a host whose standard streams are not real file
        # descriptors, as under a full-screen app, makes the fork server fail with "bad
        # value(s) in fds_to_keep") or that dies costs time, never the answer: the results do
        # not depend on where a job runs, so what is left is solved here.
        for key, solve, job in ordered:
            if key not in done:
                done.add(key)
                yield key, solve(job)


def _die_with_parent(parent: int) -> None:
    """A worker's first act: end when the process that started the pool ends, however it ends.

    A pool's workers wait on a pipe whose other end they inherited themselves, so they never see
    it close: SIGKILL or SIGTERM of `compile` left them idle for good, adopted by init. On Linux
    the kernel sends them SIGKILL when their parent dies (prctl PR_SET_DEATHSIG); a watchdog
    thread covers other systems, and the instant between the fork and the prctl call."""
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL, 0, 0, 0)  # 1: PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass
    started_by = os.getppid()

    def watch() -> None:
        while os.getppid() == started_by:
            time.sleep(0.5)
        os._exit(1)

    if started_by == 1 != parent:
        os._exit(1)  # the parent is already gone
    threading.Thread(target=watch, name="die-with-parent", daemon=True).start()


def _context() -> BaseContext:
    """fork when this process runs one thread: workers start in milliseconds with everything
    imported and need no `if __name__ == "__main__"` guard in the caller's script. With other
    threads alive (the dashboard compiles in a worker thread) forking could copy a held lock,
    so a fork server, started once and preloaded with this module, forks the workers instead."""
    if threading.active_count() == 1:
        return get_context("fork")
    context = get_context("forkserver")
    context.set_forkserver_preload(["compiler.reach.pool"])
    return context
