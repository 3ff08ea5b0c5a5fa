"""Reachability index D = R/N (eq. 2) with real placo IK, on the project's Panda and human models.

The paper's cell: the world origin is the cobot's base on a bench 0.75 m above the floor; the
worker stands on the floor at (1.10, 0, -0.75) facing the cobot (yaw 180 deg). The storage desk
is outside the worker's workspace (Fig. 4: D = 0), the bench is within it.
"""

from __future__ import annotations

import math
import os
from dataclasses import replace
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from compiler.base.diagnostics import Span
from compiler.bodies.human_urdf import human_urdf
from compiler.bodies.ik_precheck import start_seeds
from compiler.bodies.ik_settings import LoopSettings, Tolerances
from compiler.bodies.kinematics import AgentModel, transform
from compiler.bodies.urdf import read_urdf
from compiler.language.spec import Placement
from compiler.reach.cache import ENV_DIR, ReachCache, default_directory
from compiler.reach.pool import jobs_of, reachability
from compiler.reach.problem import ReachProblem, ReachResult
from compiler.reach.sampling import about_z, sphere_frames, turns
from compiler.reach.search import Turns
from compiler.reach.solvers import chain_solvers

ROOT = Path(__file__).resolve().parent.parent
SPAN = Span(file="test.asm", line=2, column=1, end_line=2, end_column=2)
PANDA = read_urdf(ROOT / "robots" / "panda.urdf")
HUMAN = human_urdf(1.75, 75.0)
COBOT_BASE = Placement(position=(0.0, 0.0, 0.0), span=SPAN)
WORKER_BASE = Placement(position=(1.10, 0.0, -0.75), rpy=(0.0, 0.0, math.pi), span=SPAN)
STORAGE = {
    "storage_sp": (-0.20, -0.45, 0.05),
    "storage_cj": (-0.15, -0.50, 0.05),
    "storage_lp": (-0.30, -0.30, 0.05),
}
BENCH = (0.55, 0.0, 0.10)


def cobot(pose: str, position: tuple[float, float, float], samples: int = 20) -> ReachProblem:
    return ReachProblem(agent="cobot", pose=pose, kind="robot", urdf=PANDA, base=COBOT_BASE,
                        position=position, samples=samples, source="robots/panda.urdf")


def worker(pose: str, position: tuple[float, float, float], samples: int = 20) -> ReachProblem:
    return ReachProblem(agent="operator", pose=pose, kind="human", urdf=HUMAN, base=WORKER_BASE,
                        position=position, samples=samples, source="human model")


def paper_problems(samples: int = 20) -> list[ReachProblem]:
    poses = {**STORAGE, "bench": BENCH}
    return [make(name, where, samples) for name, where in poses.items()
            for make in (cobot, worker)]


@pytest.fixture(scope="module")
def paper() -> dict[tuple[str, str], ReachResult]:
    return reachability(paper_problems(), workers=1)


def test_a_pose_far_outside_every_workspace_has_zero_dexterity() -> None:
    far = (5.0, 5.0, 5.0)
    result = reachability([cobot("far", far), worker("far", far)], workers=1)
    assert result[("cobot", "far")].D == 0.0
    assert result[("cobot", "far")].q == {}
    assert result[("operator", "far")].D == 0.0


def test_a_pose_comfortably_in_front_of_the_panda_is_dexterous() -> None:
    result = reachability([cobot("front", (0.5, 0.0, 0.3), samples=30)], workers=1)
    reach = result[("cobot", "front")]
    assert reach.D > 0.5
    assert reach.N == 30 and reach.R == round(reach.D * 30)
    assert reach.hand is None


def test_the_worker_cannot_reach_the_storage_desk(paper: dict) -> None:
    for pose in STORAGE:
        reach = paper[("operator", pose)]
        assert reach.D == 0.0, pose
        assert reach.by_tcp == {"right_hand": 0, "left_hand": 0}


def test_the_worker_reaches_the_bench_with_the_better_hand(paper: dict) -> None:
    reach = paper[("operator", "bench")]
    assert reach.D > 0.5
    assert reach.hand in ("left", "right")
    assert reach.R == max(reach.by_tcp.values())
    assert set(reach.by_tcp) == {"right_hand", "left_hand"}


def test_the_cobot_reaches_all_four_poses(paper: dict) -> None:
    for pose in [*STORAGE, "bench"]:
        assert paper[("cobot", pose)].D > 0.0, pose


def test_the_representative_configuration_reaches_the_pose_itself(paper: dict) -> None:
    """q is a placo solution at the centre of the sphere, valid by forward kinematics."""
    tol = Tolerances()
    for agent, urdf, kind, base in (("cobot", PANDA, "robot", COBOT_BASE),
                                    ("operator", HUMAN, "human", WORKER_BASE)):
        reach = paper[(agent, "bench")]
        model = AgentModel(urdf, kind)  # type: ignore[arg-type]
        assert set(reach.q) == set(model.joint_names)
        q = model.q_vector(reach.q)
        assert model.within_limits(q)
        tcp = model.frame_pose(q, reach.tcp)
        world = transform(base) @ tcp
        assert np.linalg.norm(world[:3, 3] - np.asarray(BENCH)) <= tol.position
        for name, where in model.supports.items():
            assert np.allclose(model.frame_pose(q, name), where, atol=tol.support_position)


def test_an_oriented_pose_keeps_its_orientation_in_q() -> None:
    down = (math.pi, 0.0, 0.0)  # TCP z pointing down: a top grasp
    problem = replace(cobot("top", (0.5, 0.0, 0.2), samples=10), rpy=down)
    reach = reachability([problem], workers=1)[("cobot", "top")]
    model = AgentModel(PANDA, "robot")
    tcp = model.frame_pose(model.q_vector(reach.q), "panda_hand_tcp")
    assert np.allclose(tcp[:3, 2], [0.0, 0.0, -1.0], atol=1e-2)


def test_results_do_not_depend_on_workers_order_or_cache(tmp_path: Path) -> None:
    problems = paper_problems(samples=12)
    serial = reachability(problems, workers=1)
    cache = ReachCache(tmp_path)
    cold = reachability(list(reversed(problems)), workers=2, cache=cache)
    assert len(cache) > 0
    warm_calls: list[tuple[int, int]] = []
    warm = reachability(problems, workers=2, cache=cache,
                        progress=lambda done, total: warm_calls.append((done, total)))
    assert serial == cold == warm
    assert warm_calls == [(warm_calls[0][1], warm_calls[0][1])]  # all from the cache


def test_progress_counts_every_job_up_to_the_total() -> None:
    calls: list[tuple[int, int]] = []
    reachability([cobot("a", (0.5, 0.0, 0.3), 5), worker("b", BENCH, 5)], workers=1,
                 progress=lambda done, total: calls.append((done, total)))
    assert calls[0] == (0, 3) and calls[-1] == (3, 3)  # one job for the Panda, two hands
    assert [d for d, _ in calls] == sorted(d for d, _ in calls)


def test_a_truncated_or_foreign_cache_file_is_recomputed(tmp_path: Path) -> None:
    cache = ReachCache(tmp_path)
    problems = [cobot("front", (0.5, 0.0, 0.3), samples=8)]
    first = reachability(problems, workers=1, cache=cache)
    (entry,) = list(cache.directory.glob("*.json"))
    text = entry.read_text()
    entry.write_text(text[: len(text) // 2])
    assert reachability(problems, workers=1, cache=cache) == first
    assert entry.read_text() == text  # rebuilt and rewritten whole
    entry.write_text(text.replace('"R": ', '"R": "x", "S": '))
    assert reachability(problems, workers=1, cache=cache) == first
    entry.write_bytes(b"\xff\xfe\x00garbage")
    assert reachability(problems, workers=1, cache=cache) == first


def test_the_cache_key_follows_what_changes_the_answer(tmp_path: Path) -> None:
    cache = ReachCache(tmp_path)
    base = cobot("front", (0.5, 0.0, 0.3), samples=6)
    reachability([base], workers=1, cache=cache)
    for changed in (replace(base, radius=0.03), replace(base, samples=7),
                    replace(base, step=math.pi / 2), replace(base, seed=8),
                    replace(base, position=(0.5, 0.0, 0.31)),
                    replace(base, base=Placement(position=(0.0, 0.0, 0.01), span=SPAN))):
        before = len(cache)
        reachability([changed], workers=1, cache=cache)
        assert len(cache) == before + 1
    renamed = replace(base, agent="other", pose="elsewhere")
    before = len(cache)
    assert reachability([renamed], workers=1, cache=cache)[("other", "elsewhere")] is not None
    assert len(cache) == before  # names do not change the answer


def test_the_cache_directory_can_be_overridden(monkeypatch: pytest.MonkeyPatch,
                                               tmp_path: Path) -> None:
    monkeypatch.setenv(ENV_DIR, str(tmp_path / "here"))
    assert default_directory() == tmp_path / "here"
    monkeypatch.delenv(ENV_DIR)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert default_directory() == tmp_path / "xdg" / "rolecast"
    cache = ReachCache(tmp_path / "c")
    assert cache.put("k", {"a": 1}) and cache.get("k") == {"a": 1} and cache.clear() == 1
    assert cache.get("k") is None


def test_an_unwritable_cache_is_not_fatal(tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    cache = ReachCache(blocker)
    from compiler.reach.cache import CacheWarning

    with pytest.warns(CacheWarning, match="cannot be written"):
        result = reachability([cobot("front", (0.5, 0.0, 0.3), samples=4)], workers=1,
                              cache=cache)
    assert result[("cobot", "front")].N == 4


def test_sphere_frames_point_their_z_axis_at_the_centre() -> None:
    centre = np.array([0.3, -0.2, 0.5])
    points, frames = sphere_frames(centre, 0.025, 50, seed=3)
    assert np.allclose(np.linalg.norm(points - centre, axis=1), 0.025)
    inward = (centre - points) / 0.025
    assert np.allclose(frames[:, :, 2], inward)
    assert np.allclose(frames @ np.transpose(frames, (0, 2, 1)), np.eye(3), atol=1e-12)
    assert np.allclose(np.linalg.det(frames), 1.0)
    again, _ = sphere_frames(centre, 0.025, 50, seed=3)
    assert np.array_equal(points, again)
    assert turns(math.radians(60)) == 6 and turns(math.radians(50)) == 8


@pytest.mark.skipif(os.cpu_count() == 1, reason="needs two cores to make a pool worthwhile")
def test_a_pool_of_workers_gives_the_serial_answer() -> None:
    problems = [cobot(f"p{i}", (0.4 + 0.05 * i, 0.1, 0.3), samples=8) for i in range(4)]
    assert reachability(problems, workers=1) == reachability(problems, workers=2)


def test_a_pool_started_beside_other_threads_gives_the_serial_answer() -> None:
    """With a thread alive (the dashboard compiles in one) workers come from a fork server."""
    import threading

    problems = [cobot("a", (0.45, 0.0, 0.35), samples=6), worker("b", BENCH, samples=6)]
    serial = reachability(problems, workers=1)
    stop = threading.Event()
    other = threading.Thread(target=stop.wait)
    other.start()
    try:
        assert reachability(problems, workers=2) == serial
    finally:
        stop.set()
        other.join()


# -- fidelity: the seeds against a brute-force search ------------------------------------------

PANDA_READY = np.array([0.0, -math.pi / 4, 0.0, -3.0 * math.pi / 4, 0.0, math.pi / 2, math.pi / 4])
"""The Panda's usual "ready" posture (franka_ros, MoveIt's panda_moveit_config)."""


def brute_force_reach(problem: ReachProblem, restarts: int = 30, steps: int = 200) -> float:
    """D of eq. (2) by brute force, with pinocchio only, on the very points our index uses.

    Per point and turn: damped least squares from the ready posture, then from up to `restarts`
    uniform random configurations (seeded: the same every run), each until the TCP is within
    the tolerances (1 mm, 0.01 rad) with every joint inside its limits, or the error stops
    falling (under 1 % in 20 steps), or `steps` run out. Independent of compiler.bodies.ik: another
    Jacobian (pinocchio's), another loop, many more starts.
    """
    (job,) = jobs_of(problem, Tolerances())
    model = pin.buildModelFromXML(problem.urdf)
    data = model.createData()
    frame = model.getFrameId(job.tcp)
    lower, upper = model.lowerPositionLimit, model.upperPositionLimit
    ready = pin.neutral(model)
    ready[:7] = PANDA_READY
    tol = job.tolerances
    rng = np.random.default_rng(0)

    def reaches(target: pin.SE3, q: np.ndarray) -> bool:
        history: list[float] = []
        for _ in range(steps):
            pin.framesForwardKinematics(model, data, q)
            current = data.oMf[frame]
            dp = target.translation - current.translation
            dr = current.rotation @ pin.log3(current.rotation.T @ target.rotation)
            ep, er = float(np.linalg.norm(dp)), float(np.linalg.norm(dr))
            if ep <= tol.position and er <= tol.orientation:
                return True
            history.append(max(ep / tol.position, er / tol.orientation))
            if len(history) > 20 and history[-1] > 0.99 * history[-21]:
                return False
            err = np.concatenate([dp * min(1.0, 0.1 / ep), dr * min(1.0, 0.5 / max(er, 1e-12))])
            jac = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)
            q = np.clip(q + jac.T @ np.linalg.solve(jac @ jac.T + 1e-4 * np.eye(6), err),
                        lower, upper)
        return False

    points, frames = sphere_frames(np.asarray(job.centre), job.radius, job.samples, job.seed)
    reached = 0
    for point, rot in zip(points, frames, strict=True):
        for k in range(turns(job.step)):
            c, s = math.cos(k * job.step), math.sin(k * job.step)
            target = pin.SE3(rot @ np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]), point)
            starts = [ready] + [rng.uniform(lower, upper) for _ in range(restarts)]
            if any(reaches(target, start.copy()) for start in starts):
                reached += 1
                break
    return reached / job.samples


@pytest.mark.parametrize("pose", ["bench", "storage_cj"])
def test_dexterity_matches_a_brute_force_search(pose: str) -> None:
    """The paper's bench, and the storage pose where one seed missed the most (0.60 against
    0.87 on these 30 points); about 2 s each, nearly all of it the brute force."""
    where = BENCH if pose == "bench" else STORAGE[pose]
    problem = cobot(pose, where, samples=30)
    ours = reachability([problem], workers=1)[problem.key].D
    assert abs(ours - brute_force_reach(problem)) <= 0.1


def test_the_seeds_start_in_the_middle_and_spread_over_the_joint_box() -> None:
    chain = AgentModel(PANDA, "robot").chain("panda_hand_tcp")
    seeds = start_seeds(chain, 12)
    assert seeds.shape == (12, len(chain.joints))
    assert np.allclose(seeds[0], 0.5 * (chain.lower + chain.upper))
    assert np.all(seeds >= chain.lower) and np.all(seeds <= chain.upper)
    assert len({tuple(np.round(s, 9)) for s in seeds}) == 12
    unit = (seeds - chain.lower) / (chain.upper - chain.lower)
    assert np.all(np.ptp(unit, axis=0) > 0.6)  # every joint, not only the box as a whole
    assert np.array_equal(start_seeds(chain, 12), seeds)  # fixed: no state, no randomness
    assert np.array_equal(start_seeds(chain, 5), seeds[:5])


def test_the_turns_fold_into_the_panda_s_last_joint_exactly() -> None:
    """A pre-check answer in the widened range maps back to a turn the real limits allow, with
    the very TCP frame; a human hand's TCP is not on its last axis, so its turns stay apart."""
    tol = Tolerances()
    panda = chain_solvers(PANDA, "robot", "panda", "panda_hand_tcp", tol, LoopSettings())
    spins = np.stack([about_z(k * math.pi / 3) for k in range(6)])
    folded = Turns.of(panda, spins, math.pi / 3)
    assert folded.sign == 1 and folded.batch.lower[-1] < panda.chain.lower[-1] - 5.0
    rng = np.random.default_rng(1)
    wide = folded.batch.lower + rng.random((200, 7)) * (folded.batch.upper - folded.batch.lower)
    rot, pos, _, _ = folded.batch.forward(wide)
    for i in range(len(wide)):
        turned, q = folded.unturn(panda, rot[i], wide[i])
        assert np.all(q >= panda.chain.lower) and np.all(q <= panda.chain.upper)
        assert any(np.allclose(turned, rot[i] @ spin, atol=1e-12) for spin in spins)
        real_rot, real_pos, _, _ = panda.batch.forward(q[None])
        assert np.allclose(real_rot[0], turned, atol=1e-9)
        assert np.allclose(real_pos[0], pos[i], atol=1e-12)
    hand = chain_solvers(HUMAN, "human", "human", "right_hand", tol, LoopSettings())
    assert Turns.of(hand, spins, math.pi / 3).sign == 0


def test_the_number_of_seeds_is_part_of_the_cache_key() -> None:
    (job,) = jobs_of(cobot("front", (0.5, 0.0, 0.3)), Tolerances())
    assert replace(job, loop=LoopSettings(starts=1)).key != job.key
