"""Kinematic mode as an episode body (``crowdwalk episode --fullbody --kinematic``)."""

from __future__ import annotations

import time

import numpy as np
import pinocchio as pin

from models.description import TALOS, RobotDescription
from models.mapping import JointMap
from models.mujoco_model import build
from models.pinocchio_model import load
from models.posture import walking_posture
from planner.params import RobotProfile
from planner.plan import SupportPhase
from sims.crowd import Crowd
from sims.fullbody import FullBodySettings
from wbc.ik import IkError
from wbc.kinematic import KinematicBody
from wbc.tracker import WholeBodyTracker


class KinematicEpisodeBody:
    """Kinematic mode as an episode body: the IK integrated on its own model, no physics.

    Shows what the plans ask of the humanoid (``--fullbody --kinematic``); nothing can fall,
    so the verdict carries the tracking errors only. The trace's ``q`` is the IK's
    configuration in MuJoCo's joint order; ``zmp_measured`` is NaN (no contact forces).
    """

    def __init__(self, profile: RobotProfile, crowd: Crowd, sample_s: float,
                 settings: FullBodySettings | None = None,
                 desc: RobotDescription = TALOS) -> None:
        from sims.recording import ROBOT_RATE_HZ

        s = settings or FullBodySettings()
        self.pin = load(desc)
        tracker = WholeBodyTracker(self.pin, profile, walking_posture(self.pin,
                                                                      profile.com_height_m),
                                   s.ik)
        self.kin = KinematicBody(tracker, sample_s)
        self.jmap = JointMap(self.pin.model, build(desc))
        self.every = max(1, round(1.0 / (ROBOT_RATE_HZ * s.ik.dt_s)))
        self.rows: list[np.ndarray] = [self.kin.q.copy()]
        self.wall_ik = 0.0
        self.message: str | None = None  # why the IK failed, if it did

    def advance(self, t_s: float, x: np.ndarray, u: np.ndarray, phase: SupportPhase,
                plan_at_rest: bool) -> str | None:
        start = time.perf_counter()
        try:
            self.kin.advance(t_s, x, u, phase)
        except IkError as e:
            self.message = str(e)
            return "diverged"
        self.wall_ik += time.perf_counter() - start
        self.rows.append(self.kin.q.copy())
        return None

    def robot_frames(self) -> tuple[np.ndarray, list[np.ndarray]]:
        log = self.kin.log
        return np.asarray(log.t[self.every - 1::self.every]), log.q[self.every - 1::self.every]

    def summary(self, wall_s: float) -> dict:
        log = self.kin.log
        com = np.array(log.com_error_m) if log.com_error_m else np.zeros(1)
        return {"fell": False, "fall_time": None, "fall_reason": self.message,
                "diverged": self.message is not None, "pedestrian_contact_time": None,
                "pedestrian_contact_bodies": [], "com_error_max": float(com.max()),
                "com_error_median": float(np.median(com)),
                "foot_error_max": float(max(log.foot_error_m, default=0.0)),
                "zmp_outside_ratio": None, "foot_slip_max": 0.0,
                "realtime_factor": len(log.t) * self.kin.tracker.dt_s / wall_s,
                "kinematic": True, "ik_s": self.wall_ik}

    def trace(self, rows: int) -> dict[str, np.ndarray]:
        model, data = self.pin.model, self.pin.data()
        qs = self.rows[:rows]
        com = np.full((rows, 3), np.nan)
        base = np.full(rows, np.nan)
        q_mj = np.full((rows, self.jmap.mj_nq), np.nan)
        for i, q in enumerate(qs):
            com[i] = pin.centerOfMass(model, data, q)
            base[i] = q[2]
            q_mj[i] = self.jmap.q_to_mujoco(q)
        return {"com_measured": com, "base_height": base,
                "zmp_measured": np.full((rows, 2), np.nan), "q": q_mj}
