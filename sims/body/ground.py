"""What the floor feels in MuJoCo: foot contacts and the measured ZMP.

The ZMP of a robot on flat ground is the centre of pressure of the vertical contact forces:
``zmp = sum_i p_i f_z,i / sum_i f_z,i`` over the contact points ``p_i`` between the soles and
the floor.
"""

from __future__ import annotations

import mujoco
import numpy as np


class GroundContacts:
    """Reads the sole-floor contacts of a MuJoCo model."""

    def __init__(self, model: mujoco.MjModel, floor: int, soles: tuple[int, int],
                 robot_geoms: np.ndarray) -> None:
        self.model = model
        self.floor = floor
        self.soles = (int(soles[0]), int(soles[1]))
        self.robot_geoms = robot_geoms
        self._force = np.zeros(6)

    def read(self, data: mujoco.MjData) -> tuple[tuple[bool, bool], bool, np.ndarray | None]:
        """One pass over the contacts: which soles touch the floor, whether another robot
        geom does, and the measured ZMP ``(2,)`` (None without sole contact)."""
        floor, soles, robot, force = self.floor, self.soles, self.robot_geoms, self._force
        left = right = foreign = False
        mx = my = total = 0.0
        for i in range(data.ncon):
            c = data.contact[i]
            g1, g2 = c.geom1, c.geom2
            if g1 == floor:
                other = g2
            elif g2 == floor:
                other = g1
            else:
                continue
            if other == soles[0]:
                left = True
            elif other == soles[1]:
                right = True
            else:
                foreign = foreign or bool(robot[other])
                continue
            mujoco.mj_contactForce(self.model, data, i, force)
            fz = abs(force[0] * c.frame[2])  # normal force times the normal's z component
            mx += fz * c.pos[0]
            my += fz * c.pos[1]
            total += fz
        zmp = np.array([mx / total, my / total]) if total > 1e-6 else None
        return (left, right), foreign, zmp
