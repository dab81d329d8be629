"""Crowd-navigation metrics: known answers on made-up traces, invariants on episodes."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from crowdwalk.planner import Lipm, profile
from crowdwalk.sims import EpisodeConfig, run_episode
from crowdwalk.sims.episode.metrics import PERSONAL_SPACE_M, STOPPED_MPS, crowd_metrics

T = 0.1
OMEGA = profile("paper").omega
REF = np.array([0.5, 0.0])


def _trace(com, vel, people):
    """A trace whose CoP equals the CoM (no acceleration)."""
    return {"com": com, "com_vel": vel, "cop": com.copy(), "people": people}


def test_known_answers_on_a_straight_walk() -> None:
    """10 s at 0.4 m/s along x, stopped for the last 2 s; one person standing at x = 3 m,
    1 m to the side, another far ahead."""
    t = np.arange(101) * T
    x = np.minimum(t, 8.0) * 0.4
    com = np.column_stack([x, np.zeros_like(x)])
    vel = np.column_stack([np.where(t < 8.0 - 1e-9, 0.4, 0.0), np.zeros_like(x)])
    people = np.broadcast_to(np.array([[3.0, 1.0], [50.0, 0.0]]), (101, 2, 2)).copy()
    m = crowd_metrics(_trace(com, vel, people), REF, OMEGA, T)
    assert m.progress_ratio == pytest.approx(3.2 / 10.0 / 0.5)
    assert m.path_length_m == pytest.approx(3.2)
    assert m.time_stopped_s == pytest.approx(2.1)  # t = 8.0 s to 10.0 s, 21 samples
    # Within 1.5 m of (3, 1): |x - 3| < sqrt(1.5^2 - 1) = 1.118 m, 0.4 m/s: samples counted.
    inside = np.count_nonzero(np.hypot(x - 3.0, 1.0) < PERSONAL_SPACE_M)
    assert m.time_in_personal_space_s == pytest.approx(inside * T)
    assert 50 < inside < 60
    assert not m.crowd_passed  # the far person is still ahead
    # The CoP moves with the CoM (p' = c' in every sample): no jerk.
    assert m.com_jerk_rms_mps3 == pytest.approx(0.0, abs=1e-9)


def test_the_jerk_of_a_lipm_walk_with_known_inputs() -> None:
    """States propagated by the exact LIPM with random CoP velocities u: the jerk is
    omega^2 (c' - u) in every sample, recovered from the trace's CoP."""
    lipm = Lipm(OMEGA, T)
    rng = np.random.default_rng(3)
    u = rng.normal(size=(40, 2))
    x = np.zeros((2, 3))
    states = [x]
    for k in range(40):
        x = x @ lipm.A.T + np.outer(u[k], lipm.B)
        states.append(x)
    s = np.array(states)  # (41, 2, 3)
    trace = {"com": s[:, :, 0], "com_vel": s[:, :, 1], "cop": s[:, :, 0] - s[:, :, 2] / OMEGA**2,
             "people": np.zeros((41, 0, 2))}
    jerk = OMEGA**2 * (s[:-1, :, 1] - u)
    m = crowd_metrics(trace, REF, OMEGA, T)
    assert m.com_jerk_rms_mps3 == pytest.approx(np.sqrt(np.mean(np.sum(jerk**2, axis=1))),
                                                rel=1e-9)
    assert m.crowd_passed and m.time_in_personal_space_s == 0.0


@settings(max_examples=15, deadline=None, derandomize=True)
@given(M=st.sampled_from([1, 4, 8]), Z=st.sampled_from([0, 8, 32]), seed=st.integers(0, 50))
def test_invariants_of_episodes(M: int, Z: int, seed: int) -> None:
    r = run_episode(EpisodeConfig(M=M, Z=Z, seed=seed, duration=8.0))
    m, tr = r.summary.metrics, r.trace
    duration = (len(tr["t"]) - 1) * T
    displacement = np.linalg.norm(tr["com"][-1] - tr["com"][0])
    assert m.path_length_m >= displacement - 1e-12
    assert 0.0 <= m.time_stopped_s <= duration + T + 1e-9
    assert 0.0 <= m.time_in_personal_space_s <= duration + T + 1e-9
    assert abs(m.progress_ratio) <= 2.0
    if Z == 0:
        assert m.crowd_passed and m.time_in_personal_space_s == 0.0
    speeds = np.linalg.norm(tr["com_vel"], axis=1)
    assert m.time_stopped_s == pytest.approx(np.count_nonzero(speeds < STOPPED_MPS) * T)


def test_a_crowd_free_walk_progresses_at_nearly_the_reference_speed() -> None:
    r = run_episode(EpisodeConfig(M=1, Z=0, duration=20.0))
    m = r.summary.metrics
    # It starts at rest, in a 0.8 s double support: a little under the reference speed.
    assert 0.85 < m.progress_ratio < 1.0
    assert m.time_stopped_s <= 1.0
    # The path is longer than the walk along x by the CoM's lateral sway.
    forward = r.summary.reduced.distance_travelled
    assert forward < m.path_length_m < 1.1 * forward
