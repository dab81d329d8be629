"""Frame placement task (the feet): ``world_from_frame`` follows ``world_from_target``.

6 rows in the frame's LOCAL_WORLD_ALIGNED axes: translation error [m] and rotation error
``log3(R_target R^T)`` [rad].
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from crowdwalk.wbc.tasks.base import Task


class FrameTask(Task):
    dim = 6

    def __init__(self, frame_name: str, frame_id: int, weight: float, gain: float = 1.0) -> None:
        self.name = f"foot {frame_name}"
        super().__init__(weight, gain)
        self.frame_id = frame_id
        self.set_target(pin.SE3.Identity())

    @property
    def world_from_target(self) -> pin.SE3:
        return self._world_from_target

    def set_target(self, world_from_target: pin.SE3) -> None:
        self._world_from_target = world_from_target
        # Views of its translation (3,) and rotation (3, 3), read once rather than every
        # tick; the task keeps the placement they belong to.
        self._position = world_from_target.translation
        self._rotation = world_from_target.rotation

    def jacobian(self, model, data, q):
        return pin.getFrameJacobian(model, data, self.frame_id, pin.LOCAL_WORLD_ALIGNED)

    def error(self, model, data, q):
        world_from_frame = data.oMf[self.frame_id]
        e = np.empty(6)
        np.subtract(self._position, world_from_frame.translation, out=e[:3])
        e[3:] = pin.log3(self._rotation @ world_from_frame.rotation.T)
        return e
