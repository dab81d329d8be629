"""Crowd-navigation metrics of an episode, from its per-sample trace.

As social-navigation benchmarks report them (CrowdNav, SocNavBench), for the reduced model's
CoM ``c`` sampled every ``T`` [s]:

- progress: the mean speed along the reference direction, as a fraction of the reference
  speed, and whether the robot got past the whole crowd (every person behind the CoM along
  the reference direction at the episode's end);
- path length: the length of the CoM's path, sample to sample [m];
- time stopped: samples with a CoM speed below ``STOPPED_MPS`` = 0.05 m/s [s];
- time in personal space: samples with the nearest person's centre within
  ``PERSONAL_SPACE_M`` = 1.5 m of the CoM (sigma0 plus 0.5 m) [s];
- CoM jerk: ``c''' = omega^2 (c' - p')``, with the CoP velocity ``p'`` over each sample; its
  RMS norm [m/s^3].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

STOPPED_MPS = 0.05
PERSONAL_SPACE_M = 1.5


@dataclass(frozen=True)
class CrowdMetrics:
    progress_ratio: float  # mean velocity along the reference over the reference speed
    crowd_passed: bool  # every person behind the CoM along the reference at the end
    path_length_m: float
    time_stopped_s: float
    time_in_personal_space_s: float
    com_jerk_rms_mps3: float


def crowd_metrics(trace: dict[str, np.ndarray], reference_mps: np.ndarray, omega: float,
                  sample_s: float) -> CrowdMetrics:
    """The metrics of a trace with ``n`` rows: ``com``, ``com_vel``, ``cop`` ``(n, 2)`` and
    ``people`` ``(n, Z, 2)``; ``reference_mps (2,)`` the reference velocity [m/s]."""
    com, vel, cop, people = trace["com"], trace["com_vel"], trace["cop"], trace["people"]
    n = len(com)
    speed_ref = float(np.linalg.norm(reference_mps))
    direction = reference_mps / speed_ref if speed_ref > 0 else np.array([1.0, 0.0])
    duration = (n - 1) * sample_s
    progress = (float((com[-1] - com[0]) @ direction) / duration / speed_ref
                if duration > 0 and speed_ref > 0 else 0.0)
    passed = bool(people.shape[1] == 0
                  or np.all((people[-1] - com[-1]) @ direction < 0))
    path = float(np.sum(np.linalg.norm(np.diff(com, axis=0), axis=1)))
    stopped = float(np.count_nonzero(np.linalg.norm(vel, axis=1) < STOPPED_MPS)) * sample_s
    if people.shape[1]:
        nearest = np.min(np.linalg.norm(people - com[:, None, :], axis=2), axis=1)
        personal = float(np.count_nonzero(nearest < PERSONAL_SPACE_M)) * sample_s
    else:
        personal = 0.0
    if n > 1:
        cop_rate = np.diff(cop, axis=0) / sample_s  # (n - 1, 2)
        jerk = omega**2 * (vel[:-1] - cop_rate)
        jerk_rms = float(np.sqrt(np.mean(np.sum(jerk**2, axis=1))))
    else:
        jerk_rms = 0.0
    return CrowdMetrics(progress, passed, path, stopped, personal, jerk_rms)
