"""Posture regularisation: the actuated joints drift back towards a reference posture."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from crowdwalk.wbc.tasks.base import Task


class PostureTask(Task):
    name = "posture"

    def __init__(self, model: pin.Model, q_ref: np.ndarray, weight: float,
                 gain: float = 0.05) -> None:
        super().__init__(weight, gain)
        self.dim = model.nv - 6
        self.q_ref = q_ref.copy()
        self._j = np.zeros((self.dim, model.nv))
        self._j[:, 6:] = np.eye(self.dim)
        self._diagonal = np.arange(6, model.nv) * (model.nv + 1)  # flat indices of H's joints

    def jacobian(self, model, data, q):
        return self._j

    def error(self, model, data, q):
        return pin.difference(model, q, self.q_ref)[6:]

    def accumulate(self, model, data, q, dt_s, h, g):
        """``J = [0 I]``: the products reduce to the joint block's diagonal."""
        r = self.error(model, data, q) * (self.gain / dt_s)
        h.flat[self._diagonal] += self.weight
        g[6:] -= self.weight * r
        return r
