"""Sole and support-polygon geometry on the floor plane.

The support polygon is the convex hull of the soles in contact; the margin of a point is its
signed distance to the polygon's edge (positive inside) [m].
"""

from __future__ import annotations

import math

import numpy as np


def sole_corners(world_from_sole: np.ndarray, rotation: np.ndarray,
                 size_m: tuple[float, float]) -> np.ndarray:
    """The 4 corners ``(4, 2)`` of a sole rectangle of ``size_m`` at a placement [m]."""
    hx, hy = size_m[0] / 2, size_m[1] / 2
    local = np.array([[hx, hy, 0], [-hx, hy, 0], [-hx, -hy, 0], [hx, -hy, 0]])
    return (world_from_sole + local @ rotation.T)[:, :2]


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Counter-clockwise hull ``(h, 2)`` of a few points ``(n, 2)`` (monotone chain)."""
    pts = sorted(map(tuple, points.tolist()))
    if len(pts) <= 2:
        return np.array(pts)

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list = []
    upper: list = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 1e-15:
            lower.pop()
        lower.append(p)
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 1e-15:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


def polygon_margin(point: np.ndarray, hull: np.ndarray) -> float:
    """Signed distance of ``point (2,)`` to the edge of a CCW convex ``hull`` (inside > 0)."""
    a = hull
    b = np.empty_like(hull)
    b[:-1], b[-1] = hull[1:], hull[0]
    edge = b - a
    length = np.linalg.norm(edge, axis=1)
    # Distance to each edge line, positive on the inner (left) side.
    inner = (edge[:, 0] * (point[1] - a[:, 1]) - edge[:, 1] * (point[0] - a[:, 0])) / length
    if np.all(inner >= 0):
        return float(inner.min())
    # Outside: distance to the nearest edge segment.
    t = np.clip(np.einsum("ij,ij->i", point - a, edge) / length**2, 0.0, 1.0)
    nearest = a + t[:, None] * edge
    return -float(np.min(np.linalg.norm(point - nearest, axis=1)))


def rectangle_margin(point: np.ndarray, centre: np.ndarray, rotation9: np.ndarray,
                     size_m: tuple[float, float]) -> float:
    """Signed distance of ``point (2,)`` to the edge of one sole rectangle (inside > 0).

    ``rotation9`` is the sole's rotation matrix, row-major (MuJoCo's ``xmat``); the point is
    expressed in the sole's x-y axes, which for a sole flat on the floor is exact.
    """
    dx, dy = point[0] - centre[0], point[1] - centre[1]
    lx = rotation9[0] * dx + rotation9[3] * dy  # R^T (p - c), first two rows
    ly = rotation9[1] * dx + rotation9[4] * dy
    ex, ey = abs(lx) - size_m[0] / 2, abs(ly) - size_m[1] / 2
    if ex <= 0 and ey <= 0:
        return -max(ex, ey)
    return -math.hypot(max(ex, 0.0), max(ey, 0.0))
