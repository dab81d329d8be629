"""A humanoid's size from its model: leg length and gravity torque scale.

Quantities that must serve robots of different sizes are stated relative to these: the servo
stiffness (``crowdwalk.models.description.ServoGroup``) per gravity torque ``m g L``.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from crowdwalk.models.pinocchio_model import PinocchioRobot
from crowdwalk.planner.params import GRAVITY_MPS2


def leg_length_m(robot: PinocchioRobot) -> float:
    """Hip-to-knee plus knee-to-ankle distance of the left leg [m] (any posture)."""
    model = robot.model
    data = robot.data()
    pin.forwardKinematics(model, data, pin.neutral(model))
    hip, knee, ankle = (data.oMi[model.getJointId(n)].translation
                        for n in robot.desc.left_leg_joints)
    return float(np.linalg.norm(hip - knee) + np.linalg.norm(knee - ankle))


def gravity_torque_nm(robot: PinocchioRobot) -> float:
    """``m g L``: the robot's weight at a lever of one leg length [N m]."""
    return robot.mass_kg * GRAVITY_MPS2 * leg_length_m(robot)


def two_figures(x: float) -> float:
    """``x`` rounded to two significant figures."""
    return float(f"{x:.2g}")
