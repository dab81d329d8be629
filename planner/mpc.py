"""The walking MPC: one re-plan = a short sequence of QPs (Newton iterations on collisions).

Each QP is condensed on ``z = (U_x, U_y, F_x, F_y)`` (see ``planner.layout``), with the
objective of ``planner.objective`` and the constraints (5), (6), (7), (S) and (C). Everything
that depends only on the schedule's structure is cached per structure: the Hessian, the
static constraint rows and the capture rows. A re-plan only computes bounds, the gradient and
the collision rows.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.constraints import (
    CollisionAvoidance,
    ComReach,
    Context,
    CopInSupport,
    StepInRegion,
    TerminalCapture,
)
from planner.gait import GaitState, Schedule, build_schedule
from planner.layout import Layout, make_layout
from planner.lipm import Lipm
from planner.objective import WalkingObjective
from planner.params import MpcSettings, RobotProfile
from planner.plan import Plan
from planner.qp import QpBackend, QpProblem, QpResult, make_backend


@dataclass(frozen=True)
class Obstacles:
    """Perceived people over a horizon: predicted positions ``(K, n_max, 2)`` [m] at samples
    1..n_max and the safety distance ``sigma_m (n_max,)`` [m] of each sample."""

    positions_m: np.ndarray
    sigma_m: np.ndarray

    @property
    def count(self) -> int:
        return self.positions_m.shape[0]

    @staticmethod
    def none(n: int) -> Obstacles:
        return Obstacles(np.zeros((0, n, 2)), np.zeros(n))


@dataclass(frozen=True)
class _Cached:
    layout: Layout
    hessian: np.ndarray
    c_static: np.ndarray
    e_matrix: np.ndarray


@dataclass(frozen=True)
class SolveReport:
    """Outcome of one re-plan attempt of a given length."""

    plan: Plan | None
    qp_solves: int
    last_result: QpResult | None


class WalkingMpc:
    """Herdt-style walking MPC with automatic footsteps and terminal capturability."""

    def __init__(self, profile: RobotProfile, settings: MpcSettings | None = None,
                 backend: QpBackend | None = None) -> None:
        self.profile = profile
        self.settings = settings or MpcSettings()
        self.lipm = Lipm(profile.omega, self.settings.sample_s)
        self.backend = backend or make_backend(self.settings.qp_backend, self.settings.qp_max_iter)
        self.objective = WalkingObjective(self.settings.weights)
        self.inequalities = (CopInSupport(), ComReach(), StepInRegion())
        self.capture = TerminalCapture(profile.omega)
        self.collision = CollisionAvoidance()
        self._predictions: dict = {}
        self._cache: dict[tuple, _Cached] = {}

    # -- building ---------------------------------------------------------------------------
    def schedule(self, gait: GaitState, n: int) -> Schedule:
        return build_schedule(gait, n, self.profile, self.settings)

    def _cached(self, schedule: Schedule) -> _Cached:
        key = schedule.key
        hit = self._cache.get(key)
        if hit is None:
            layout = make_layout(self.lipm, schedule, self._predictions)
            c_static = np.vstack([c.matrix(layout, schedule) for c in self.inequalities])
            hit = _Cached(layout, self.objective.hessian(layout), c_static,
                          self.capture.matrix(layout, schedule))
            self._cache[key] = hit
        return hit

    def problem(self, x0: np.ndarray, schedule: Schedule, reference_mps: np.ndarray,
                obstacles: Obstacles | None = None,
                com_lin_m: np.ndarray | None = None) -> tuple[QpProblem, Layout]:
        """The QP of one re-plan over ``schedule.n`` samples from ``x0 (2, 3)``.

        ``com_lin_m (n, 2)`` is the CoM of the linearisation point of the collision rows.
        """
        cached = self._cached(schedule)
        layout = cached.layout
        ctx = Context(x0, schedule, self.profile, self.lipm.omega)
        bounds = [c.bounds(layout, ctx) for c in self.inequalities]
        lower = [b[0] for b in bounds]
        upper = [b[1] for b in bounds]
        c_rows = [cached.c_static]
        if obstacles is not None and obstacles.count:
            n = schedule.n
            c, lo, up = self.collision.rows(layout, x0, obstacles.positions_m[:, :n],
                                            obstacles.sigma_m[:n], com_lin_m)
            c_rows.append(c)
            lower.append(lo)
            upper.append(up)
        problem = QpProblem(
            H=cached.hessian,
            g=self.objective.gradient(layout, ctx, reference_mps),
            E=cached.e_matrix,
            e=self.capture.rhs(layout, ctx),
            C=np.vstack(c_rows) if len(c_rows) > 1 else c_rows[0],
            lower=np.concatenate(lower),
            upper=np.concatenate(upper),
        )
        return problem, layout

    # -- solving ----------------------------------------------------------------------------
    def _plan(self, start_sample: int, x0: np.ndarray, schedule: Schedule, layout: Layout,
              z: np.ndarray, objective: float, iterations: int, solves: int) -> Plan:
        u, f = layout.split(z)
        states = self.lipm.rollout(x0, u)
        return Plan(start_sample, self.settings.sample_s, self.lipm.omega, schedule, states, u,
                    f, objective, iterations, solves)

    def solve(self, x0: np.ndarray, gait: GaitState, n: int, reference_mps: np.ndarray,
              obstacles: Obstacles | None = None, com_lin_m: np.ndarray | None = None,
              start_sample: int = 0) -> SolveReport:
        """Plan ``n`` samples from ``x0 (2, 3)``: Newton iterations on the collision rows.

        Up to ``newton_max_qps`` QPs; after each, the normals are recomputed from the new
        predicted CoM; stop when the objective changes by at most ``newton_tolerance``.
        Every solved iterate satisfies the non-linear constraints (each linearisation is
        conservative), so the last solved one is returned; ``plan`` is None when the first
        QP is infeasible.
        """
        schedule = self.schedule(gait, n)
        has_people = obstacles is not None and obstacles.count > 0
        if has_people and com_lin_m is None:
            com_lin_m = np.repeat(x0[None, :, 0], n, axis=0)
        plan = None
        result = None
        solves = 0
        for iteration in range(1, self.settings.newton_max_qps + 1):
            problem, layout = self.problem(x0, schedule, reference_mps, obstacles, com_lin_m)
            result = self.backend.solve(problem)
            solves += 1
            if not result.ok:
                break
            previous = plan
            plan = self._plan(start_sample, x0, schedule, layout, result.z, result.objective,
                              iteration, solves)
            if not has_people:
                break
            if previous is not None and (
                    abs(previous.objective - plan.objective) <= self.settings.newton_tolerance):
                break
            com_lin_m = plan.com[1:]
        return SolveReport(plan, solves, result)
