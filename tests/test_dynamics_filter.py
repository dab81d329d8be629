"""The multibody correction of the CoM reference (crowdwalk.wbc.dynamics_filter)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from crowdwalk.planner import Navigator, WalkingMpc
from crowdwalk.planner.params import MpcSettings, profile
from crowdwalk.wbc.dynamics_filter import (
    DynamicsFilter,
    DynamicsFilterSettings,
    cancelling_shift,
)

OMEGA = 3.36


@settings(max_examples=25, deadline=None)
@given(centre=st.floats(-0.5, 0.5), width=st.floats(0.08, 0.3), amplitude=st.floats(-0.15, 0.15))
def test_shift_solves_the_pendulum_equation(centre, width, amplitude):
    """dc - dc''/w^2 = -e for a smooth error bump, to 2 % of its size; dc' is dc's slope."""
    step = 0.005
    s = np.arange(-3.0, 3.0 + step / 2, step)
    e = np.zeros((s.size, 2))
    e[:, 0] = amplitude * np.exp(-((s - centre) / width) ** 2)
    e[:, 1] = -0.5 * e[:, 0]
    t = np.arange(-1.0, 1.0 + step / 2, step)
    dc, rate = cancelling_shift(t, s, e, OMEGA, step)
    acc = (dc[2:] - 2 * dc[1:-1] + dc[:-2]) / step**2
    residual = dc[1:-1] - acc / OMEGA**2 + np.interp(t[1:-1], s, e[:, 0])[:, None] * [1, -0.5]
    assert np.abs(residual).max() <= 0.02 * abs(amplitude) + 1e-9
    slope = np.gradient(dc, step, axis=0)
    assert np.abs(rate[1:-1] - slope[1:-1]).max() <= 0.02 * OMEGA * abs(amplitude) + 1e-9


def test_a_constant_error_shifts_the_com_by_as_much():
    """A constant ZMP error e is cancelled by the constant shift -e (dc'' = 0)."""
    step = 0.01
    s = np.arange(-5.0, 5.0, step)
    dc, rate = cancelling_shift(np.array([0.0025]), s, np.full((s.size, 2), 0.03), OMEGA, step)
    np.testing.assert_allclose(dc, [[-0.03, -0.03]], atol=2e-4)
    np.testing.assert_allclose(rate, [[0.0, 0.0]], atol=1e-3)


def test_settings_are_checked():
    with pytest.raises(ValueError, match="tick_s"):
        DynamicsFilterSettings(tick_s=0.0)
    with pytest.raises(ValueError, match="horizon_s"):
        DynamicsFilterSettings(horizon_s=0.05)


def test_preview_is_the_plan_the_navigator_will_execute():
    """Sample j of the preview is what the navigator hands the body j samples later, with no
    re-plan in between, past the plan's end too."""
    mpc_settings = MpcSettings()
    nav = Navigator(WalkingMpc(profile("talos"), mpc_settings), period=16)
    x = np.zeros((2, 3))
    nav.replan(0, x, np.array([0.5, 0.0]), None)
    preview = nav.preview()
    a_t, b = nav.mpc.lipm.A.T, nav.mpc.lipm.B
    for j in range(nav.plan.n + 3):
        xj, uj, phase = preview.sample(j)
        np.testing.assert_allclose(xj, x, atol=1e-6, err_msg=f"sample {j}")
        np.testing.assert_allclose(uj, nav.control(x), atol=1e-6)
        assert phase == nav.support_phase()
        x = x @ a_t + np.outer(nav.control(x), b)
        nav.advance()


def _curve(rng, times):
    a, w = rng.uniform(-0.01, 0.01, (2, 2)), rng.uniform(1, 6, (2, 1))
    shift = (a[0][:, None] * np.sin(w * times) + a[1][:, None]).T
    rate = (a[0][:, None] * w * np.cos(w * times)).T
    return shift, rate


@settings(max_examples=30, deadline=None, derandomize=True)
@given(t_u=st.floats(0.2, 1.5), seed=st.integers(0, 10**6))
def test_an_update_hands_over_continuously(t_u, seed):
    """A filter's correction state alone (no robot), two updates of random smooth curves,
    the second at ``t_u``: across it the correction and its rate are continuous; through the
    hand-over the rate is the correction's derivative (central differences); after
    ``handover_s`` the correction is the second update's alone."""
    rng = np.random.default_rng(seed)
    f = object.__new__(DynamicsFilter)
    f._blend_s = DynamicsFilterSettings().handover_s
    f._blend_t, f._blend_d, f._blend_v = -np.inf, np.zeros(2), np.zeros(2)
    times = np.linspace(0.0, 2.0, 81)
    f._times = np.empty(0)
    f._install(0.0, times, *_curve(rng, times))
    old_dc, old_rate = f.correction(t_u)
    f._install(t_u, times, *_curve(rng, times))
    assert np.abs(f._blend_d).max() > 1e-4  # the two updates differ at t_u
    new_dc, new_rate = f.correction(t_u)
    np.testing.assert_allclose(new_dc, old_dc, atol=1e-12)
    np.testing.assert_allclose(new_rate, old_rate, atol=1e-12)
    h = 1e-6
    for t in t_u + np.linspace(0.01, 0.19, 7):
        numeric = (f.correction(t + h)[0] - f.correction(t - h)[0]) / (2 * h)
        # The grids are piecewise linear: their own part of the rate is the interpolated
        # nodes', not their slope, so only the hand-over's part is compared.
        grid = (f._latest(t + h)[0] - f._latest(t - h)[0]) / (2 * h)
        np.testing.assert_allclose(numeric - grid, f.correction(t)[1] - f._latest(t)[1],
                                   atol=1e-6)
    t_end = t_u + f._blend_s + 1e-9
    np.testing.assert_allclose(f.correction(t_end)[0], f._latest(t_end)[0], atol=1e-12)
