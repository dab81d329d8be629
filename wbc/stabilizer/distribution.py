"""The desired ZMP distributed over the soles in contact, in closed form.

One sole: its CoP is the desired ZMP ``p (2,)``, clamped into the sole's rectangle shrunk by a
margin. Two soles with centres ``a`` (left) and ``b`` (right): the vertical force is split by
the projection of ``p`` on the segment between them::

    alpha = clip((p - b) . (a - b) / |a - b|^2, 0, 1),    f_left = alpha f,  f_right = (1 - alpha) f

and both CoPs are their sole's centre plus the residual ``r = p - (alpha a + (1 - alpha) b)``,
each clamped into its sole. The net ZMP ``alpha cop_left + (1 - alpha) cop_right`` is then
``p`` exactly whenever no clamp acts: when ``p`` lies in the strip of the segment between the
centres, no farther from it than both soles' (shrunk) half sizes allow. Outside, the ZMP is
the nearest the soles can make on the same split.
"""

from __future__ import annotations

import numpy as np


def clamp_into_sole(point_m: np.ndarray, centre_m: np.ndarray, rotation: np.ndarray,
                    half_m: np.ndarray) -> np.ndarray:
    """``point_m (2,)`` clamped into the rectangle of half sizes ``half_m (2,)`` centred at
    ``centre_m (2,)`` with axes ``rotation (2, 2)`` (world from sole) [m]."""
    local = rotation.T @ (point_m - centre_m)
    return centre_m + rotation @ np.clip(local, -half_m, half_m)


def distribute(zmp_m: np.ndarray, centres_m: np.ndarray, rotations: np.ndarray,
               half_m: np.ndarray, contact: tuple[bool, bool]) -> tuple[np.ndarray, np.ndarray]:
    """Each sole's CoP ``(2, 2)`` [m] and share of the vertical force ``(2,)`` [-] for the
    desired ZMP ``zmp_m (2,)``; ``centres_m (2, 2)``, ``rotations (2, 2, 2)`` of the soles,
    ``half_m (2,)`` their shrunk half sizes. A sole out of ``contact`` gets no force."""
    cops = centres_m.copy()
    share = np.zeros(2)
    if contact[0] and contact[1]:
        a, b = centres_m
        ab = a - b
        alpha = float(np.clip((zmp_m - b) @ ab / (ab @ ab), 0.0, 1.0))
        residual = zmp_m - (alpha * a + (1 - alpha) * b)
        share[:] = alpha, 1 - alpha
        for k in (0, 1):
            cops[k] = clamp_into_sole(centres_m[k] + residual, centres_m[k], rotations[k],
                                      half_m)
    else:
        for k in (0, 1):
            if contact[k]:
                share[k] = 1.0
                cops[k] = clamp_into_sole(zmp_m, centres_m[k], rotations[k], half_m)
    return cops, share
