"""Crowd navigation with passive safety, on the reduced model."""

import numpy as np
import pytest
from conftest import check_plan, walk
from hypothesis import event, given, settings
from hypothesis import strategies as st

from crowdwalk.planner import MpcSettings, WalkingMpc, profile
from crowdwalk.planner.mpc import Obstacles
from crowdwalk.sims.episode.loop import EpisodeObserver, run_episode
from crowdwalk.sims.scenario.config import EpisodeConfig, scenario_crowd
from crowdwalk.sims.scenario.crowd import Crowd, make_crowd, wall

SIGMA0 = 1.0


def _distances(result) -> np.ndarray:
    tr = result.trace
    return np.linalg.norm(tr["people"] - tr["com"][:, None, :], axis=2)


def _moving(result) -> np.ndarray:
    """Samples at which the robot is not in the terminal captured state."""
    tr = result.trace
    omega = profile(result.summary.to_dict()["profile"]).omega
    xi = tr["com"] + tr["com_vel"] / omega
    return np.linalg.norm(xi - tr["cop"], axis=1) > 1e-3


def test_same_seed_same_crowd_for_every_setting() -> None:
    a = scenario_crowd(EpisodeConfig(M=1, Z=16, seed=7, pos_unc=0.3))
    b = scenario_crowd(EpisodeConfig(M=8, Z=16, seed=7, vel_unc=0.1, phase=3))
    np.testing.assert_array_equal(a.positions_m, b.positions_m)
    np.testing.assert_array_equal(a.velocities_mps, b.velocities_mps)
    c = scenario_crowd(EpisodeConfig(Z=16, seed=8))
    assert not np.allclose(a.positions_m, c.positions_m)


def test_crowd_follows_the_protocol() -> None:
    crowd = make_crowd(2000, np.random.default_rng(0))
    x, y = crowd.positions_m.T
    assert 4.0 <= x.min() and x.max() <= 14.0 and -4.0 <= y.min() and y.max() <= 4.0
    assert np.all(np.linalg.norm(crowd.positions_m, axis=1) >= 4.0)  # nobody perceived at first
    assert np.all(crowd.velocities_mps[:, 0] == -0.5)
    assert np.abs(crowd.velocities_mps[:, 1]).max() <= 0.2
    assert np.abs(crowd.velocities_mps[:, 1]).max() > 0.19  # spans the range


@pytest.mark.parametrize("M", [1, 4, 8])
@pytest.mark.parametrize("Z", [8, 16, 32])
def test_passive_safety_without_uncertainty(M: int, Z: int) -> None:
    """50 crowds each: no collision while moving; distance >= sigma0 until at rest."""
    moving_collisions = 0
    collisions = 0
    for seed in range(50):
        r = run_episode(EpisodeConfig(M=M, Z=Z, seed=seed))
        s = r.summary.to_dict()
        d = _distances(r)
        moving = _moving(r)
        if s["collided"]:
            collisions += 1
            moving_collisions += not s["at_rest_at_collision"]
            d, moving = d[:-1], moving[:-1]  # the collision sample itself
        assert np.all(d[moving] >= SIGMA0), f"seed {seed}: too close while moving"
        if s["min_distance"] is not None and not s["collided"]:
            assert s["min_distance"] >= SIGMA0
    assert moving_collisions == 0
    assert collisions < 50


@settings(max_examples=150, derandomize=True, deadline=None)
@given(seed=st.integers(100, 10**6), M=st.integers(1, 8), phase=st.integers(0, 7),
       Z=st.sampled_from([8, 16, 24, 32]))
def test_passive_safety_is_an_invariant(seed: int, M: int, phase: int, Z: int) -> None:
    """Any crowd, planning period and re-planning phase, no uncertainty: the robot keeps
    sigma0 from everyone while it moves, and a collision finds it captured: its capture
    point on the CoP, the CoP inside the last support foot."""
    prof = profile("paper")
    r = run_episode(EpisodeConfig(M=M, Z=Z, seed=seed, phase=phase))
    s, tr = r.summary.to_dict(), r.trace
    d, moving = _distances(r), _moving(r)
    event("collided at rest" if s["collided"] else "no collision")
    if s["collided"]:
        assert s["at_rest_at_collision"]
        assert not moving[-1]
        half = np.array([prof.foot_length_m, prof.foot_width_m]) / 2
        assert np.all(np.abs(tr["cop"][-1] - tr["support"][-1]) <= half + 1e-6)
        d, moving = d[:-1], moving[:-1]
    assert np.all(d[moving] >= SIGMA0)


def test_a_wall_too_wide_to_pass_stops_the_robot_before_it() -> None:
    crowd = wall(11, x_m=8.0, spacing_m=0.8, speed_x_mps=-1.0)
    r = run_episode(EpisodeConfig(M=4, Z=11, seed=0), crowd=crowd)
    s = r.summary.to_dict()
    assert s["collided"] and s["at_rest_at_collision"]
    assert s["infeasible_replans"] >= 1
    tr = r.trace
    moving = _moving(r)
    last_moving = np.flatnonzero(moving)[-1]
    assert tr["t"][last_moving] < s["collision_time"]
    speed = np.linalg.norm(tr["com_vel"], axis=1)
    assert speed[-1] == pytest.approx(s["speed_at_collision"], abs=0.1)


class _PlanChecker(EpisodeObserver):
    """Checks every new plan against the obstacles it was planned for, from trajectories."""

    def __init__(self, mpc: WalkingMpc) -> None:
        self.mpc = mpc
        self.plans = 0
        self.worst = np.inf

    def before_replan(self, k, nav, x, obstacles) -> None:
        g = nav.gait()
        self.foot = (g.foot_m, g.foot_side)

    def after_replan(self, k, nav, x, obstacles, record) -> None:
        if record.infeasible:
            return
        plan = nav.plan
        check_plan(plan, self.mpc, *self.foot)
        if obstacles is not None and obstacles.count:
            n = plan.n
            d = np.linalg.norm(plan.com[None, 1:] - obstacles.positions_m[:, :n], axis=2)
            margin = d - obstacles.sigma_m[None, :n]
            self.worst = min(self.worst, float(margin.min()))
            assert margin.min() >= -1e-6
        self.plans += 1


def test_a_person_offset_laterally_is_passed_and_every_plan_holds() -> None:
    crowd = Crowd(np.array([[7.0, 1.5]]), np.array([[-0.5, 0.0]]))
    checker = _PlanChecker(WalkingMpc(profile("paper")))
    r = run_episode(EpisodeConfig(M=1, Z=1, seed=0, duration=14.0), crowd=crowd,
                    observer=checker)
    s = r.summary.to_dict()
    assert not s["collided"]
    assert s["min_distance"] >= SIGMA0
    assert checker.plans == 140
    assert checker.worst < 0.6  # the person was perceived and constrained
    tr = r.trace
    assert tr["com"][-1, 0] > tr["people"][-1, 0, 0] + 2.0  # passed it


def test_plans_in_crowds_hold_every_constraint() -> None:
    mpc = WalkingMpc(profile("paper"))
    for seed in range(3):
        checker = _PlanChecker(mpc)
        run_episode(EpisodeConfig(M=1, Z=32, seed=seed, duration=10.0), observer=checker)
        assert checker.plans > 50


@pytest.mark.parametrize(("pos_unc", "vel_unc"), [(0.3, 0.0), (0.0, 0.1), (0.3, 0.1)])
def test_with_uncertainty_the_robot_never_collides_while_moving(pos_unc, vel_unc) -> None:
    for M in (1, 8):
        for seed in range(15):
            r = run_episode(EpisodeConfig(M=M, Z=32, seed=seed, pos_unc=pos_unc,
                                          vel_unc=vel_unc))
            d, moving = _distances(r), _moving(r)
            if r.summary.to_dict()["collided"]:
                assert r.summary.to_dict()["at_rest_at_collision"]
                d, moving = d[:-1], moving[:-1]
            assert np.all(d[moving] >= SIGMA0)


def test_newton_iterations_lower_the_objective() -> None:
    mpc = WalkingMpc(profile("paper"))
    states, _, _, nav = walk(mpc, 60, period=1)
    x0, gait = states[-1], nav.gait()
    person = np.array([x0[0, 0] + 2.2, x0[1, 0] + 0.6])
    t = 0.1 * np.arange(1, 17)
    obstacles = Obstacles((person + t[:, None] * np.array([-0.5, 0.0]))[None],
                          np.full(16, 1.01))
    objectives = []
    for qps in range(1, 6):
        m = WalkingMpc(profile("paper"), MpcSettings(newton_max_qps=qps, newton_tolerance=0.0))
        objectives.append(m.solve(x0, gait, 16, np.array([0.5, 0.0]), obstacles).plan.objective)
    assert objectives[1] < objectives[0] - 1e-2
    assert np.all(np.diff(objectives) <= 1e-9)
    default = WalkingMpc(profile("paper")).solve(x0, gait, 16, np.array([0.5, 0.0]), obstacles)
    assert 2 <= default.plan.newton_iterations <= 5


def test_newton_iteration_counts_are_within_bounds() -> None:
    for seed in range(5):
        r = run_episode(EpisodeConfig(M=1, Z=32, seed=seed))
        counts = [rec.newton_iterations for rec in r.replans if not rec.infeasible]
        assert min(counts) >= 1 and max(counts) <= 5
        assert max(counts) >= 2


class _RemainderChecker(EpisodeObserver):
    """At each re-plan, the previous plan shifted by M is feasible for the new N-M QP."""

    def __init__(self, mpc: WalkingMpc, M: int) -> None:
        self.mpc, self.M = mpc, M
        self.checked = 0
        self.worst = 0.0

    def before_replan(self, k, nav, x, obstacles) -> None:
        prev = nav.plan
        if prev is None or nav.executed != self.M or prev.n != self.mpc.settings.horizon:
            return
        n = prev.n - self.M
        gait = nav.gait()
        schedule = self.mpc.schedule(gait, n)
        com_lin = nav.linearisation(x, self.mpc.settings.horizon)[:n]
        problem, _ = self.mpc.problem(x, schedule, np.array([0.5, 0.0]), obstacles,
                                           com_lin)
        # The remainder: CoP velocities after M samples, and the footsteps still to come.
        done = sum(1 for f in prev.schedule.footsteps
                   if prev.schedule.blocks[f.block].start <= self.M)
        u = prev.cop_rate[self.M:]
        f = prev.footsteps_m[done:done + schedule.m]
        z = np.concatenate((u[:, 0], u[:, 1], f[:, 0], f[:, 1]))
        self.worst = max(self.worst, problem.violation(z))
        self.checked += 1


@pytest.mark.parametrize("M", [1, 4, 8])
def test_recursive_feasibility_of_the_remainder(M: int) -> None:
    mpc = WalkingMpc(profile("paper"))
    total = 0
    for seed in range(4):
        checker = _RemainderChecker(mpc, M)
        run_episode(EpisodeConfig(M=M, Z=32, seed=seed), observer=checker)
        assert checker.worst <= 1e-6
        total += checker.checked
    assert total >= 10
