"""The ``full`` stabiliser in the physics body, on what the robot itself measures.

Each IK tick:

- the soles' force/torque sensors are read as their mean over the tick's physics steps, and
  the floating base is estimated from them, the joint encoders and the base IMU
  (``crowdwalk.wbc.estimation``); once a sample, a localisation fix of the base's horizontal
  position resets the odometry's drift, as a crowd-navigating robot's own localisation does;
- the IK's soles on the floor move, with time constant ``anchor_time_s``, to where they are
  measured (position and yaw), and the IK's body with the most loaded one: the IK runs on
  the robot as measured rather than open loop, so that a foot that landed off its footstep,
  or turned, is where the IK thinks it is, and the next footstep lands where the plan put it;
- the stabiliser (``crowdwalk.wbc.stabilizer.full``) turns the estimated CoM state and the
  measured wrenches into the IK's CoM target, the soles' height offsets and the ankle offsets
  added to the servo targets.
"""

from __future__ import annotations

import math
import time

import mujoco
import numpy as np
import pinocchio as pin

from crowdwalk.models.description import RobotDescription
from crowdwalk.models.mapping import JointMap
from crowdwalk.models.mujoco_model import MujocoRobot
from crowdwalk.models.pinocchio_model import PinocchioRobot
from crowdwalk.models.scale import GRAVITY_MPS2, two_figures
from crowdwalk.sims.body.sensing import Sensors
from crowdwalk.wbc.estimation import FloatingBaseEstimator
from crowdwalk.wbc.stabilizer.full import FullStabilizer, StabilizerGains
from crowdwalk.wbc.tracker import FootScheduler, FootTargets


class BalanceLoop:
    def __init__(self, mj: MujocoRobot, jmap: JointMap, robot: PinocchioRobot,
                 desc: RobotDescription, q0: np.ndarray, omega: float, dt_s: float,
                 gains: StabilizerGains) -> None:
        self.gains = gains
        self.sensors = Sensors(mj, jmap)
        #: A sole carries weight above this vertical force [N].
        self.contact_force_n = two_figures(gains.contact_weight_share * robot.mass_kg
                                           * GRAVITY_MPS2)
        self.estimator = FloatingBaseEstimator(robot, q0, self.contact_force_n, dt_s)
        ankle = mj.actuator_of_joint[mj.joint_names.index(desc.ankle_joints[0][0])]
        self.stabilizer = FullStabilizer(omega, desc.sole_size_m, dt_s, gains,
                                         ankle_stiffness=float(mj.model.actuator_gainprm[ankle, 0]),
                                         contact_force_n=self.contact_force_n)
        model = robot.model
        self._ankles = np.array([model.joints[model.getJointId(n)].idx_q
                                 for side in desc.ankle_joints for n in side])
        self._q_send = q0.copy()
        self.wrench = np.zeros((2, 6))  # the soles' measured wrenches over the last tick
        self._planned = (True, True)  # the soles the IK's last targets put down
        self._feet: FootTargets | None = None  # the IK's last foot targets
        self._blend = 1.0 - math.exp(-dt_s / gains.anchor_time_s)
        self.wall_s = 0.0  # spent estimating and stabilising (wall clock) [s]

    # -- measurements ----------------------------------------------------------------------
    def accumulate(self, data: mujoco.MjData) -> None:
        """After every physics step."""
        self.sensors.accumulate(data)

    def measure(self, data: mujoco.MjData) -> None:
        """After the tick's physics steps: the wrenches and the state estimate."""
        start = time.perf_counter()
        s = self.sensors
        self.wrench = s.soles(data)
        self.estimator.update(*s.joints(data), *s.imu(data), self.wrench)
        self.wall_s += time.perf_counter() - start

    def localise(self, base_xy_m: np.ndarray) -> None:
        self.estimator.localise(base_xy_m)

    # -- commands --------------------------------------------------------------------------
    def command(self, c_ref: np.ndarray, xi_ref: np.ndarray, p_ref: np.ndarray,
                feet: FootScheduler, q_ik: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Re-anchor the IK (``q_ik (nq,)`` moved in place), then the stabiliser: the IK's
        CoM target ``(2,)`` [m] and the soles' height offsets ``(2,)`` [m]."""
        start = time.perf_counter()
        self._reanchor(feet, q_ik)
        est = self.estimator
        out = self.stabilizer.command(c_ref, xi_ref, p_ref, est.com, est.com_vel, self.wrench,
                                      est.world_from_soles, self._planned)
        self.wall_s += time.perf_counter() - start
        return out.com_m, out.height_m

    def targets_set(self, feet: FootTargets) -> None:
        """The IK's foot targets of this tick."""
        self._feet = feet
        self._planned = (feet.left_contact, feet.right_contact)

    def joint_targets(self, q_ik: np.ndarray) -> np.ndarray:
        """The servo targets: the IK's configuration with the ankle offsets."""
        q = self._q_send
        q[:] = q_ik
        q[self._ankles] += self.stabilizer.out.ankle_rad.ravel()
        return q

    def _reanchor(self, feet: FootScheduler, q: np.ndarray) -> None:
        last = self._feet
        if last is None:
            return
        fz = self.wrench[:, 2]
        loaded = [k for k in (0, 1) if fz[k] > self.contact_force_n and self._planned[k]]
        if not loaded:
            return
        ref = max(loaded, key=lambda k: fz[k])
        for k in loaded:
            position, rotation = self.estimator.world_from_soles[k]
            target = (last.left_m, last.right_m)[k][:2]
            yaw_error = math.atan2(rotation[1, 0], rotation[0, 0]) - (last.left_yaw,
                                                                       last.right_yaw)[k]
            yaw_error = (yaw_error + math.pi) % (2 * math.pi) - math.pi
            d_xy, d_yaw = self._blend * (position[:2] - target), self._blend * yaw_error
            feet.shift(k, d_xy, d_yaw)
            if k == ref:  # the IK's body turns by d_yaw about this sole and moves by d_xy
                _move_base(q, target, d_xy, d_yaw)


def _move_base(q: np.ndarray, pivot_m: np.ndarray, d_xy: np.ndarray, d_yaw: float) -> None:
    """Turn the floating base of ``q`` by ``d_yaw`` [rad] about the vertical through
    ``pivot_m (2,)`` and move it by ``d_xy (2,)`` [m], in place."""
    c, s = math.cos(d_yaw), math.sin(d_yaw)
    rel = q[:2] - pivot_m
    q[0] = pivot_m[0] + c * rel[0] - s * rel[1] + d_xy[0]
    q[1] = pivot_m[1] + s * rel[0] + c * rel[1] + d_xy[1]
    turn = pin.Quaternion(math.cos(d_yaw / 2), 0.0, 0.0, math.sin(d_yaw / 2))
    quat = turn * pin.Quaternion(q[6], q[3], q[4], q[5])
    q[3:7] = quat.x, quat.y, quat.z, quat.w
