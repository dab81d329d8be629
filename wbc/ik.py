"""Differential inverse kinematics as one small QP per tick, on Pinocchio and proxsuite.

Over the joint velocity ``v (nv,)`` of the floating-base model, for one tick of ``dt``::

    minimise    sum_t w_t || J_t v - g_t e_t / dt ||^2  +  mu ||v||^2
    subject to  max(-v_max, (q_min - q)/dt) <= v_j <= min(v_max, (q_max - q)/dt)
                for every actuated joint j (position and velocity limits)

with the tasks of ``wbc.tasks`` (CoM, both feet, base orientation, posture) and a small
damping ``mu``. The QP is dense (38 unknowns for Talos) with box constraints, solved by
proxsuite warm-started from the previous tick. Kinematics, Jacobians and the QP matrices are
written into preallocated data; the model is never modified (model/data split).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import proxsuite

from models.pinocchio_model import PinocchioRobot
from planner.params import require
from wbc.tasks import BaseOrientationTask, ComTask, FrameTask, PostureTask, Task


@dataclass(frozen=True)
class IkSettings:
    dt_s: float = 0.005
    com_weight: float = 100.0
    foot_weight: float = 1000.0
    base_weight: float = 10.0
    posture_weight: float = 1e-2
    damping: float = 1e-6
    #: Share of the URDF velocity limits the IK may use.
    velocity_margin: float = 0.95
    qp_max_iter: int = 200

    def __post_init__(self) -> None:
        require(0 < self.dt_s <= 0.05, "dt_s", "in (0, 0.05] s", self.dt_s)
        require(0 < self.velocity_margin <= 1, "velocity_margin", "in (0, 1]",
                self.velocity_margin)


class IkError(RuntimeError):
    """The IK could not produce a valid velocity; names the task and carries the QP."""

    def __init__(self, message: str, task: str | None = None, qp=None) -> None:
        super().__init__(message)
        self.task = task
        self.qp = qp


@dataclass
class TickTimes:
    kinematics_s: float = 0.0
    assembly_s: float = 0.0
    solve_s: float = 0.0


class DifferentialIk:
    def __init__(self, robot: PinocchioRobot, q_posture: np.ndarray,
                 settings: IkSettings | None = None) -> None:
        self.settings = s = settings or IkSettings()
        self.robot = robot
        self.model = robot.model
        self.data = robot.data()
        desc = robot.desc
        self.com = ComTask(s.com_weight)
        self.left = FrameTask(desc.left_sole, robot.left_sole, s.foot_weight)
        self.right = FrameTask(desc.right_sole, robot.right_sole, s.foot_weight)
        self.base = BaseOrientationTask(s.base_weight)
        self.posture = PostureTask(self.model, q_posture, s.posture_weight)
        self.tasks: tuple[Task, ...] = (self.com, self.left, self.right, self.base,
                                        self.posture)
        nv = self.model.nv
        self._h = np.zeros((nv, nv))
        self._g = np.zeros(nv)
        self._lo = np.full(nv, -1e20)
        self._hi = np.full(nv, 1e20)
        self._vmax = s.velocity_margin * self.model.velocityLimit[6:]
        self._qmin = self.model.lowerPositionLimit[7:]
        self._qmax = self.model.upperPositionLimit[7:]
        self._qp = proxsuite.proxqp.dense.QP(nv, 0, 0, True)
        self._qp.settings.eps_abs = 1e-9
        self._qp.settings.max_iter = s.qp_max_iter
        self._qp.settings.verbose = False
        self._initialised = False
        self.times = TickTimes()

    def velocity(self, q: np.ndarray, t_s: float | None = None) -> np.ndarray:
        """The joint velocity ``v (nv,)`` of the next tick from ``q (nq,)``; targets must be set.

        Raises ``IkError`` naming the task whose target is not finite, or when the QP fails.
        """
        model, data, dt = self.model, self.data, self.settings.dt_s
        t0 = time.perf_counter()
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        pin.jacobianCenterOfMass(model, data, False)
        t1 = time.perf_counter()
        h, g = self._h, self._g
        h[:] = 0.0
        np.fill_diagonal(h, self.settings.damping)
        g[:] = 0.0
        for task in self.tasks:
            r = task.accumulate(model, data, q, dt, h, g)
            if not np.isfinite(r).all():
                when = "" if t_s is None else f" at t = {t_s:.3f} s"
                raise IkError(f"{task.name} task: target is not finite{when}", task.name)
        joints = q[7:]
        np.maximum(-self._vmax, (self._qmin - joints) / dt, out=self._lo[6:])
        np.minimum(self._vmax, (self._qmax - joints) / dt, out=self._hi[6:])
        t2 = time.perf_counter()
        qp = self._qp
        if self._initialised:
            qp.settings.initial_guess = proxsuite.proxqp.WARM_START_WITH_PREVIOUS_RESULT
            qp.update(H=h, g=g, l_box=self._lo, u_box=self._hi)
        else:
            qp.init(h, g, None, None, None, None, None, self._lo, self._hi)
            self._initialised = True
        qp.solve()
        t3 = time.perf_counter()
        self.times.kinematics_s, self.times.assembly_s, self.times.solve_s = (
            t1 - t0, t2 - t1, t3 - t2)
        status = qp.results.info.status
        v = qp.results.x
        if status != proxsuite.proxqp.PROXQP_SOLVED or not np.all(np.isfinite(v)):
            self._initialised = False
            raise IkError(f"IK QP failed ({status}) at t = {t_s}", None, qp)
        return np.array(v)

    def step(self, q: np.ndarray, t_s: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Kinematic mode: ``(q_next, v)`` with ``q_next = q (+) v dt``."""
        v = self.velocity(q, t_s)
        return pin.integrate(self.model, q, v * self.settings.dt_s), v
