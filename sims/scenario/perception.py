"""What the robot perceives of the crowd (docs/method.md, section 6).

Only people strictly within ``range_m`` (R_max = 4 m) of the CoM are perceived, with no
occlusion. Their perceived position and velocity differ from the true ones by errors drawn
uniformly in the disc of radius ``pos_unc_m`` [m] and ``vel_unc_mps`` [m/s], re-drawn at every
re-plan from the episode's perception generator (for all people, perceived or not, so the
number of draws does not depend on who is seen). The planner accounts for the errors only
through ``sigma(t) = sigma0 + margin + pos_unc + vel_unc t``.
"""

from __future__ import annotations

import numpy as np

from crowdwalk.planner import Obstacles


def uniform_in_disc(rng: np.random.Generator, count: int, radius: float) -> np.ndarray:
    """``count`` points ``(count, 2)`` uniform in the disc of ``radius``."""
    u = rng.uniform(size=(2, count))
    r = radius * np.sqrt(u[0])
    a = 2 * np.pi * u[1]
    out = np.empty((count, 2))
    out[:, 0] = r * np.cos(a)
    out[:, 1] = r * np.sin(a)
    return out


class Perception:
    def __init__(self, range_m: float, pos_unc_m: float, vel_unc_mps: float,
                 min_distance_m: float, margin_m: float, sample_s: float, horizon: int,
                 rng: np.random.Generator) -> None:
        if pos_unc_m < 0:
            raise ValueError(f"pos-unc: expected >= 0 m, received {pos_unc_m!r}")
        if vel_unc_mps < 0:
            raise ValueError(f"vel-unc: expected >= 0 m/s, received {vel_unc_mps!r}")
        self.range_m = range_m
        self.pos_unc_m = pos_unc_m
        self.vel_unc_mps = vel_unc_mps
        self.rng = rng
        t = sample_s * np.arange(1, horizon + 1)
        self._t = t
        self.sigma_m = min_distance_m + margin_m + pos_unc_m + vel_unc_mps * t

    def visible(self, com_m: np.ndarray, people_m: np.ndarray) -> np.ndarray:
        """Mask ``(Z,)`` of the people within range of ``com_m (2,)``."""
        return np.linalg.norm(people_m - com_m, axis=1) < self.range_m

    def perceive(self, com_m: np.ndarray, people_m: np.ndarray,
                 velocities_mps: np.ndarray) -> tuple[Obstacles, np.ndarray]:
        """Predicted obstacles over the horizon, and the visibility mask ``(Z,)``."""
        z = people_m.shape[0]
        pos_err = uniform_in_disc(self.rng, z, self.pos_unc_m)
        vel_err = uniform_in_disc(self.rng, z, self.vel_unc_mps)
        seen = self.visible(com_m, people_m)
        p = people_m[seen] + pos_err[seen]
        v = velocities_mps[seen] + vel_err[seen]
        predicted = p[:, None, :] + self._t[None, :, None] * v[:, None, :]
        return Obstacles(predicted, self.sigma_m), seen
