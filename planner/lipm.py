"""Linear inverted pendulum with a piecewise-constant CoP velocity (docs/method.md, section 1).

One copy per horizontal axis. State ``x = (c, c', c'')`` [m, m/s, m/s^2], input the CoP
velocity ``p'`` [m/s] held over a sample of ``T`` seconds, CoP ``p = c - c''/w^2``.
The dynamics ``c'' = w^2 (c - p)`` are linear, so their exact discretisation over a duration
``dt`` is ``x(t + dt) = A(dt) x(t) + B(dt) p'``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


def transition(omega: float, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact ``A (3, 3)`` and ``B (3,)`` over ``dt_s`` seconds, for ``w = omega`` [1/s]."""
    ch, sh = math.cosh(omega * dt_s), math.sinh(omega * dt_s)
    a = np.array(
        [
            [1.0, sh / omega, (ch - 1.0) / omega**2],
            [0.0, ch, sh / omega],
            [0.0, omega * sh, ch],
        ]
    )
    b = np.array([dt_s - sh / omega, 1.0 - ch, -omega * sh])
    return a, b


def transitions(omega: float, taus_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``transition`` at each of the instants ``taus_s (S,)`` [s]: ``A (S, 3, 3)``,
    ``B (S, 3)``, so that the states inside a sample are ``A[s] x + B[s] u`` at once."""
    ab = [transition(omega, float(t)) for t in taus_s]
    return np.stack([a for a, _ in ab]), np.stack([b for _, b in ab])


def cop(state: np.ndarray, omega: float) -> np.ndarray:
    """CoP ``p = c - c''/w^2`` of states ``(..., 3)`` [m]."""
    return state[..., 0] - state[..., 2] / omega**2


def capture_point(state: np.ndarray, omega: float) -> np.ndarray:
    """Capture point ``xi = c + c'/w`` of states ``(..., 3)`` [m]."""
    return state[..., 0] + state[..., 1] / omega


@dataclass(frozen=True)
class Prediction:
    """Condensed prediction of states 1..n from ``x0`` and the inputs ``u (n,)`` of one axis.

    Each quantity ``q`` at samples 1..n is ``q_x0 @ x0 + q_u @ u``, with ``q_x0 (n, 3)`` and
    ``q_u (n, n)`` lower triangular. The CoP needs no model: ``p_i = p_0 + T sum_{j<i} u_j``.
    """

    pos_x0: np.ndarray
    pos_u: np.ndarray
    vel_x0: np.ndarray
    vel_u: np.ndarray
    acc_x0: np.ndarray
    acc_u: np.ndarray
    cop_u: np.ndarray


@dataclass(frozen=True)
class Lipm:
    """The pendulum of natural frequency ``omega`` [1/s] sampled every ``sample_s`` seconds."""

    omega: float
    sample_s: float
    #: Transition over one sample, ``(3, 3)`` and ``(3,)``.
    A: np.ndarray = field(init=False, repr=False)
    B: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        a, b = transition(self.omega, self.sample_s)
        object.__setattr__(self, "A", a)
        object.__setattr__(self, "B", b)

    def prediction(self, n: int) -> Prediction:
        """Condensed matrices over ``n`` samples."""
        powers = np.empty((n + 1, 3, 3))
        powers[0] = np.eye(3)
        for i in range(1, n + 1):
            powers[i] = self.A @ powers[i - 1]
        x0 = powers[1:]  # (n, 3, 3): A^i for i = 1..n
        ab = powers[:n] @ self.B  # (n, 3): A^k B for k = 0..n-1
        rows, cols = np.tril_indices(n)
        xu = np.zeros((n, n, 3))
        xu[rows, cols] = ab[rows - cols]
        cop_u = np.tril(np.full((n, n), self.sample_s))
        return Prediction(
            pos_x0=x0[:, 0, :],
            pos_u=xu[:, :, 0],
            vel_x0=x0[:, 1, :],
            vel_u=xu[:, :, 1],
            acc_x0=x0[:, 2, :],
            acc_u=xu[:, :, 2],
            cop_u=cop_u,
        )

    def rollout(self, x0: np.ndarray, u: np.ndarray) -> np.ndarray:
        """States ``(n + 1, ..., 3)`` from ``x0 (..., 3)`` and inputs ``u (n, ...)``."""
        out = np.empty((len(u) + 1, *np.shape(x0)))
        out[0] = x0
        for i, ui in enumerate(u):
            out[i + 1] = out[i] @ self.A.T + np.multiply.outer(ui, self.B)
        return out
