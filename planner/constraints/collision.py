"""(C) Collision avoidance, linearised: ``n_kj^T (c_j - z_kj) >= sigma_j`` for every perceived
person k and sample j = 1..n.

``z_kj (K, n, 2)`` is the person's predicted position [m], ``n_kj`` the unit vector from it to
the CoM of the linearisation point ``c_lin (n, 2)``, and ``sigma_j`` [m] the safety distance of
that sample (PROTOCOL section 4). The half-plane lies outside the disc of radius ``sigma_j``
around ``z_kj``, so any ``c_j`` that satisfies it is at least ``sigma_j`` away: each
linearisation is conservative, which keeps every Newton iterate safe (section 6).

Unlike the other constraints its matrix changes with every linearisation, so it is built per
QP, vectorised over people and samples.
"""

from __future__ import annotations

import numpy as np

from planner.layout import Layout


def normals(com_lin_m: np.ndarray, people_m: np.ndarray) -> np.ndarray:
    """Unit vectors ``(K, n, 2)`` from each person to the linearisation CoM ``(n, 2)``.

    A person exactly on the CoM (distance below 1e-9 m) gets the direction +x, arbitrarily;
    the constraint is then infeasible anyway.
    """
    d = com_lin_m[None, :, :] - people_m
    norm = np.linalg.norm(d, axis=2, keepdims=True)
    degenerate = norm[..., 0] < 1e-9
    if np.any(degenerate):
        d[degenerate] = (1.0, 0.0)
        norm[degenerate] = 1.0
    return d / norm


class CollisionAvoidance:
    name = "collision"

    def rows(self, layout: Layout, x0: np.ndarray, people_m: np.ndarray, sigma_m: np.ndarray,
             com_lin_m: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``C (K n, nz)``, ``lower``, ``upper`` for people ``(K, n, 2)``, sigma ``(n,)``.

        ``x0 (2, 3)`` is the CoM state per axis at the re-planning instant.
        """
        k, n = people_m.shape[0], layout.n
        nrm = normals(com_lin_m, people_m)  # (K, n, 2)
        pos_u = layout.prediction.pos_u
        c = np.zeros((k, n, layout.nz))
        c[:, :, layout.u_cols[0]] = nrm[:, :, 0:1] * pos_u
        c[:, :, layout.u_cols[1]] = nrm[:, :, 1:2] * pos_u
        free = (x0 @ layout.prediction.pos_x0.T).T  # (n, 2): CoM with u = 0
        lower = sigma_m[None, :] + np.einsum("knd,knd->kn", nrm, people_m - free[None])
        return c.reshape(k * n, layout.nz), lower.ravel(), np.full(k * n, np.inf)
