"""What the robot's own sensors read in MuJoCo, and nothing else.

- Joint encoders: positions and rates of the actuated joints, in Pinocchio's order.
- The base IMU: orientation (w, x, y, z) and angular velocity in the base's axes [rad/s].
- A force/torque sensor at each sole frame: the floor's wrench on the foot, in the sole's
  axes (MuJoCo's force and torque sensors read the wrench the other way round, so both are
  negated), force [N] and torque about the sole frame's origin [N m]. The sole's centre of
  pressure in its own axes is then ``(-tau_y / f_z, tau_x / f_z)``. The stiff position
  servos take a new target every IK tick, and the soles' forces ring at that rate, so the
  wrench is read as its mean over the tick's physics steps (``accumulate`` after each step),
  as a sensor's anti-aliasing filter would.
"""

from __future__ import annotations

import mujoco
import numpy as np

from crowdwalk.models.mapping import JointMap
from crowdwalk.models.mujoco_model import MujocoRobot


class Sensors:
    def __init__(self, robot: MujocoRobot, jmap: JointMap) -> None:
        a = robot.sensor_adr
        self._quat, self._gyro = a["imu_quat"], a["imu_gyro"]
        n_joints = jmap.nq - 7
        # Encoders in Pinocchio's order: joint j of Pinocchio's q is MuJoCo's qpos[mj_q[i]]
        # where pin_q[i] = 7 + j.
        order = np.empty(n_joints, dtype=int)
        order[jmap.pin_q - 7] = jmap.mj_q
        self._qpos = order
        order_v = np.empty(jmap.nv - 6, dtype=int)
        order_v[jmap.pin_v - 6] = jmap.mj_v
        self._qvel = order_v
        self.wrench = np.zeros((2, 6))  # (force, torque) of each sole, floor on foot
        start = a["left_force"]
        if [a[n] for n in ("left_torque", "right_force", "right_torque")] != [
                start + 3, start + 6, start + 9]:
            raise ValueError("sensors: expected the soles' force/torque sensors contiguous")
        self._ft = slice(start, start + 12)
        self._sum = np.zeros(12)
        self._count = 0

    def accumulate(self, data: mujoco.MjData) -> None:
        """Add the soles' force/torque readings of the physics step just taken."""
        self._sum += data.sensordata[self._ft]
        self._count += 1

    def joints(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """Encoder positions ``(nq - 7,)`` [rad] and rates ``(nv - 6,)`` [rad/s]."""
        return data.qpos[self._qpos], data.qvel[self._qvel]

    def imu(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """Base orientation ``(4,)`` (w, x, y, z) and angular velocity ``(3,)`` [rad/s]."""
        s = data.sensordata
        return s[self._quat:self._quat + 4], s[self._gyro:self._gyro + 3]

    def soles(self, data: mujoco.MjData) -> np.ndarray:
        """The floor's wrench on each sole ``(2, 6)``: force [N], torque [N m], sole axes;
        the mean over the steps accumulated since the last call, or the last step's."""
        flat = self.wrench.reshape(12)
        if self._count:
            np.multiply(self._sum, -1.0 / self._count, out=flat)
            self._sum[:] = 0.0
            self._count = 0
        else:
            np.negative(data.sensordata[self._ft], out=flat)
        return self.wrench
