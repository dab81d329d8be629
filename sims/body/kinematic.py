"""The kinematic body: the IK integrated on its own model, no physics (``--kinematic``)."""

from __future__ import annotations

import time

import numpy as np
import pinocchio as pin

from crowdwalk.models.description import TALOS, RobotDescription
from crowdwalk.models.mapping import JointMap
from crowdwalk.models.mujoco_model import build
from crowdwalk.models.pinocchio_model import load
from crowdwalk.models.posture import walking_posture
from crowdwalk.planner.params import RobotProfile
from crowdwalk.planner.plan import PlanPreview, SupportPhase
from crowdwalk.sims.body.settings import FullBodySettings
from crowdwalk.sims.episode.results import BodyVerdict
from crowdwalk.sims.scenario.crowd import Crowd
from crowdwalk.wbc.ik import IkError
from crowdwalk.wbc.kinematic import KinematicBody
from crowdwalk.wbc.tracker import WholeBodyTracker


class KinematicEpisodeBody:
    """Kinematic mode as an episode body: the IK integrated on its own model, no physics.

    Shows what the plans ask of the humanoid (``--fullbody --kinematic``); nothing can fall,
    so the verdict carries the tracking errors only. The trace's ``q`` is the IK's
    configuration in MuJoCo's joint order; ``zmp_measured`` is NaN (no contact forces).
    """

    def __init__(self, profile: RobotProfile, crowd: Crowd, sample_s: float,
                 settings: FullBodySettings | None = None,
                 desc: RobotDescription = TALOS) -> None:
        s = settings or FullBodySettings()
        self.robot = load(desc)
        # The physics body's tracker, swings and set-down included, without the physics.
        tracker = WholeBodyTracker(self.robot, profile,
                                   walking_posture(self.robot, profile.com_height_m), s.ik,
                                   s.set_down_bound_s, s.swing_bump_order)
        self.kin = KinematicBody(tracker, sample_s)
        self.jmap = JointMap(self.robot.model, build(desc))
        self.every = s.frame_every
        self.rows: list[np.ndarray] = [self.kin.q.copy()]
        self.wall_ik = 0.0
        self.message: str | None = None  # why the IK failed, if it did
        self.fail_time: float | None = None  # when [s]

    def advance(self, t_s: float, x: np.ndarray, u: np.ndarray, phase: SupportPhase,
                plan_at_rest: bool, preview: PlanPreview | None = None) -> str | None:
        start = time.perf_counter()
        try:
            self.kin.advance(t_s, x, u, phase)
        except IkError as e:
            self.message = str(e)
            self.fail_time = t_s  # the start of the sample in which a tick failed
            return "diverged"
        self.wall_ik += time.perf_counter() - start
        self.rows.append(self.kin.q.copy())
        return None

    def frames(self) -> tuple[np.ndarray, list[np.ndarray]]:
        log = self.kin.log
        return np.asarray(log.t[self.every - 1::self.every]), log.q[self.every - 1::self.every]

    def verdict(self, walk_s: float) -> BodyVerdict:
        log = self.kin.log
        com = np.array(log.com_error_m) if log.com_error_m else np.zeros(1)
        return BodyVerdict(
            fell=False, fall_time=self.fail_time, fall_reason=self.message,
            diverged=self.message is not None, pedestrian_contact_time=None,
            pedestrian_contact_bodies=(), standing_at_contact=None,
            plan_at_rest_at_contact=None, com_error_max=float(com.max()),
            com_error_median=float(np.median(com)), zmp_outside_ratio=None,
            zmp_near_edge_ratio=None, zmp_margin_min=None, zmp_tracking_rms_x_m=None,
            zmp_tracking_rms_y_m=None, zmp_tracking_max_x_m=None, zmp_tracking_max_y_m=None,
            landings=0, landing_error_median_m=None, landing_error_max_m=None,
            landing_yaw_max_rad=None, stance_tilt_max=0.0,
            foot_slip_max=0.0, body_min_distance_m=None, body_within_sigma0=False,
            body_within_sigma0_time=None, body_within_sigma0_while_moving=None,
            body_speed_at_sigma0=None,
            realtime_factor=len(log.t) * self.kin.tracker.dt_s / walk_s if walk_s > 0 else None,
            setup_s=0.0, physics_s=0.0, ik_s=self.wall_ik, kinematic=True,
            foot_error_max=float(max(log.foot_error_m, default=0.0)))

    def trace(self, rows: int) -> dict[str, np.ndarray]:
        model, data = self.robot.model, self.robot.data()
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
