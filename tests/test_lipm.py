import math

import numpy as np
import pytest

from crowdwalk.planner.lipm import Lipm, capture_point, cop, transition


def _integrate(omega: float, x0: np.ndarray, u: float, duration: float, steps: int) -> np.ndarray:
    """RK4 on c''' = w^2 (c' - p'), i.e. the derivative of c'' = w^2 (c - p) with p' = u."""

    def f(x):
        return np.array([x[1], x[2], omega**2 * (x[1] - u)])

    h = duration / steps
    x = x0.astype(float)
    for _ in range(steps):
        k1 = f(x)
        k2 = f(x + h / 2 * k1)
        k3 = f(x + h / 2 * k2)
        k4 = f(x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


@pytest.mark.parametrize("height", [0.8, 0.87])
def test_discretisation_matches_ode_integration(height: float) -> None:
    omega = math.sqrt(9.81 / height)
    a, b = transition(omega, 0.1)
    rng = np.random.default_rng(0)
    for _ in range(5):
        x0 = rng.normal(size=3)
        u = float(rng.normal())
        exact = _integrate(omega, x0, u, 0.1, 2000)
        np.testing.assert_allclose(a @ x0 + b * u, exact, atol=1e-9, rtol=0)


def test_cop_and_capture_point_rates() -> None:
    """p' = u and xi' = w (xi - p) along the exact solution (finite differences)."""
    omega = math.sqrt(9.81 / 0.8)
    x0 = np.array([0.1, 0.3, -0.5])
    u = 0.2
    h = 1e-6
    a0, b0 = transition(omega, 0.05)
    a1, b1 = transition(omega, 0.05 + h)
    x_a, x_b = a0 @ x0 + b0 * u, a1 @ x0 + b1 * u
    assert (cop(x_b, omega) - cop(x_a, omega)) / h == pytest.approx(u, abs=1e-5)
    xi_rate = (capture_point(x_b, omega) - capture_point(x_a, omega)) / h
    assert xi_rate == pytest.approx(omega * (capture_point(x_a, omega) - cop(x_a, omega)),
                                    abs=1e-5)


def test_condensed_prediction_equals_rollout() -> None:
    lipm = Lipm(math.sqrt(9.81 / 0.8), 0.1)
    n = 16
    pred = lipm.prediction(n)
    rng = np.random.default_rng(1)
    x0, u = rng.normal(size=3), rng.normal(size=n)
    states = lipm.rollout(x0, u)[1:]
    np.testing.assert_allclose(pred.pos_x0 @ x0 + pred.pos_u @ u, states[:, 0], atol=1e-12)
    np.testing.assert_allclose(pred.vel_x0 @ x0 + pred.vel_u @ u, states[:, 1], atol=1e-12)
    np.testing.assert_allclose(pred.acc_x0 @ x0 + pred.acc_u @ u, states[:, 2], atol=1e-12)
    p0 = cop(x0, lipm.omega)
    np.testing.assert_allclose(p0 + pred.cop_u @ u, cop(states, lipm.omega), atol=1e-12)
