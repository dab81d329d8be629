"""Kinematic mode: the IK integrated on its own model, without physics.

What the plan asks of the body, tick by tick; used by tests and recordings. Per MPC sample
the body runs ``ticks`` IK ticks (200 Hz: 20 per 0.1 s sample) and records, at every tick,
the tracking errors against that tick's targets.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from crowdwalk.planner.plan import SupportPhase
from crowdwalk.wbc.tracker import WholeBodyTracker


@dataclass
class KinematicLog:
    t: list[float] = field(default_factory=list)
    com_error_m: list[float] = field(default_factory=list)
    foot_error_m: list[float] = field(default_factory=list)  # worst of both feet
    foot_error_rad: list[float] = field(default_factory=list)
    swing_height_m: list[float] = field(default_factory=list)  # nan when both feet down
    swing_phase: list[float] = field(default_factory=list)  # 0..1 in the swing, nan otherwise
    q: list[np.ndarray] = field(default_factory=list)
    v: list[np.ndarray] = field(default_factory=list)


class KinematicBody:
    def __init__(self, tracker: WholeBodyTracker, sample_s: float) -> None:
        self.tracker = tracker
        self.model = tracker.robot.model
        self.data = tracker.robot.data()
        self.q = tracker.q0.copy()
        self.ticks = round(sample_s / tracker.dt_s)
        self.log = KinematicLog()

    def advance(self, t_s: float, x: np.ndarray, u: np.ndarray, phase: SupportPhase) -> None:
        """Run the ticks of the sample ``[t_s, t_s + T]`` of state ``x (2, 3)``, input ``u``."""
        tr, dt = self.tracker, self.tracker.dt_s
        robot = tr.robot
        for i in range(1, self.ticks + 1):
            t = t_s + i * dt
            com_ref = tr.com_reference(x, u, i * dt)
            feet = tr.set_targets(t, com_ref, phase)
            self.q, v = tr.ik.step(self.q, t)
            pin.framesForwardKinematics(self.model, self.data, self.q)
            com = pin.centerOfMass(self.model, self.data, self.q)
            log = self.log
            log.t.append(t)
            log.com_error_m.append(float(np.linalg.norm(com - com_ref)))
            errs_m, errs_rad = [], []
            for fid, target in ((robot.left_sole, feet.left_m), (robot.right_sole, feet.right_m)):
                world_from_foot = self.data.oMf[fid]
                errs_m.append(np.linalg.norm(world_from_foot.translation - target))
                # Upright targets: without a balance loop no sole is re-anchored or turned.
                errs_rad.append(np.linalg.norm(pin.log3(world_from_foot.rotation)))
            log.foot_error_m.append(float(max(errs_m)))
            log.foot_error_rad.append(float(max(errs_rad)))
            swing = None
            if not feet.left_contact:
                swing = robot.left_sole
            elif not feet.right_contact:
                swing = robot.right_sole
            log.swing_height_m.append(float(self.data.oMf[swing].translation[2])
                                      if swing is not None else float("nan"))
            sw = tr.feet.swing
            log.swing_phase.append(
                (t - sw.liftoff_s) / (sw.touchdown_s - sw.liftoff_s)
                if swing is not None and sw is not None else float("nan"))
            log.q.append(self.q.copy())
            log.v.append(v)
