"""The walking MPC: one re-plan = a short sequence of QPs (Newton iterations on collisions).

Each QP is condensed on ``z = (U_x, U_y, F_x, F_y)`` (see ``planner.layout``), with the
objective of ``planner.objective`` and the constraints (5), (6), (7), (S) and (C). Everything
that depends only on the schedule's structure is cached per structure: the Hessian, the
static constraint rows and the capture rows. A re-plan only computes bounds, the gradient and
the collision rows.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass

import numpy as np

from crowdwalk.planner.constraints import (
    CollisionAvoidance,
    ComReach,
    Context,
    CopInSupport,
    StepInRegion,
    TerminalCapture,
)
from crowdwalk.planner.gait import GaitState, Schedule, build_schedule
from crowdwalk.planner.layout import Layout, make_layout
from crowdwalk.planner.lipm import Lipm
from crowdwalk.planner.objective import WalkingObjective
from crowdwalk.planner.params import MpcSettings, RobotProfile
from crowdwalk.planner.plan import Plan
from crowdwalk.planner.qp import QpBackend, QpProblem, QpResult, make_backend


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


class _Cached:
    """Per schedule structure: the Hessian and preallocated constraint arrays.

    ``a`` holds the capture (equality) rows, the static inequality rows, then room for the
    collision rows of up to ``capacity`` people; ``lower``/``upper`` likewise. Problems built
    from it are views into these buffers, valid until the next build of the same structure.
    """

    def __init__(self, layout: Layout, hessian: np.ndarray, a_static: np.ndarray) -> None:
        self.layout = layout
        self.hessian = hessian
        self.n_static = a_static.shape[0]
        self._a_static = a_static
        self._allocate(8)

    def _allocate(self, capacity: int) -> None:
        rows = self.n_static + capacity * self.layout.n
        self.capacity = capacity
        self.a = np.zeros((rows, self.layout.nz))
        self.a[:self.n_static] = self._a_static
        self.lower = np.empty(rows)
        self.upper = np.full(rows, np.inf)

    def reserve(self, people: int) -> None:
        if people > self.capacity:
            lower, upper = self.lower[:self.n_static].copy(), self.upper[:self.n_static].copy()
            self._allocate(max(people, 2 * self.capacity))
            self.lower[:self.n_static], self.upper[:self.n_static] = lower, upper


@dataclass(frozen=True)
class SolveReport:
    """Outcome of one re-plan attempt of a given length."""

    plan: Plan | None
    qp_solves: int
    last_result: QpResult | None
    build_s: float  # time spent building QPs [s]
    solve_s: float  # time spent in the QP backend [s]


_THREAD = threading.local()


def _structure_caches(profile: RobotProfile, settings: MpcSettings) -> tuple[dict, dict]:
    """Caches of what depends only on the schedule structure, shared by every MPC of the same
    profile and settings in this thread (episodes of a sweep reuse them; the buffers they
    hold are written by every build, hence one set per thread)."""
    caches = getattr(_THREAD, "caches", None)
    if caches is None:
        caches = _THREAD.caches = {}
    key = (profile, settings)
    if key not in caches:
        caches[key] = ({}, {})
    return caches[key]


class WalkingMpc:
    """Herdt-style walking MPC with automatic footsteps and terminal capturability."""

    def __init__(self, profile: RobotProfile, settings: MpcSettings | None = None,
                 backend: QpBackend | None = None) -> None:
        self.profile = profile
        self.settings = settings or MpcSettings()
        self.lipm = Lipm(profile.omega, self.settings.sample_s)
        self.backend = backend or make_backend(self.settings.qp_backend, self.settings.qp_max_iter)
        self.objective = WalkingObjective(self.settings.weights)
        self.inequalities = (CopInSupport(profile.terminal_cop_half_m), ComReach(),
                             StepInRegion())
        self.capture = TerminalCapture(profile.omega)
        self.collision = CollisionAvoidance()
        self._predictions, self._cache = _structure_caches(profile, self.settings)

    # -- building ---------------------------------------------------------------------------
    def schedule(self, gait: GaitState, n: int) -> Schedule:
        return build_schedule(gait, n, self.profile, self.settings)

    def _cached(self, schedule: Schedule) -> _Cached:
        key = schedule.key
        hit = self._cache.get(key)
        if hit is None:
            layout = make_layout(self.lipm, schedule, self._predictions)
            a_static = np.vstack([self.capture.matrix(layout, schedule)]
                                 + [c.matrix(layout, schedule) for c in self.inequalities])
            hit = _Cached(layout, self.objective.hessian(layout), a_static)
            self._cache[key] = hit
        return hit

    def problem(self, x0: np.ndarray, schedule: Schedule, reference_mps: np.ndarray,
                obstacles: Obstacles | None = None,
                com_lin_m: np.ndarray | None = None) -> tuple[QpProblem, Layout]:
        """The QP of one re-plan over ``schedule.n`` samples from ``x0 (2, 3)``.

        ``com_lin_m (n, 2)`` is the CoM of the linearisation point of the collision rows.
        """
        base, layout = self._base_problem(x0, schedule, reference_mps)
        return self._with_collisions(base, schedule, x0, obstacles, com_lin_m), layout

    def _base_problem(self, x0: np.ndarray, schedule: Schedule,
                      reference_mps: np.ndarray) -> tuple[QpProblem, Layout]:
        """Everything but the collision rows: the part Newton iterations share."""
        cached = self._cached(schedule)
        layout = cached.layout
        ctx = Context(x0, schedule, self.profile, self.lipm.omega)
        e = self.capture.rhs(layout, ctx)
        row = len(e)
        cached.lower[:row] = e
        cached.upper[:row] = e
        for c in self.inequalities:
            lo, up = c.bounds(layout, ctx)
            cached.lower[row:row + len(lo)] = lo
            cached.upper[row:row + len(lo)] = up
            row += len(lo)
        ns = cached.n_static
        problem = QpProblem(cached.hessian, self.objective.gradient(layout, ctx, reference_mps),
                            cached.a[:ns], cached.lower[:ns], cached.upper[:ns], n_eq=len(e))
        return problem, layout

    def _with_collisions(self, base: QpProblem, schedule: Schedule, x0: np.ndarray,
                         obstacles: Obstacles | None, com_lin_m: np.ndarray | None) -> QpProblem:
        """``base`` plus the collision rows, written into the structure's buffers."""
        if obstacles is None or not obstacles.count:
            return base
        cached = self._cache[schedule.key]
        n, k = cached.layout.n, obstacles.count
        cached.reserve(k)
        ns, rows = cached.n_static, cached.n_static + k * n
        self.collision.write(cached.layout, x0, obstacles.positions_m[:, :n],
                             obstacles.sigma_m[:n], com_lin_m, cached.a[ns:rows],
                             cached.lower[ns:rows])
        return QpProblem(base.H, base.g, cached.a[:rows], cached.lower[:rows],
                         cached.upper[:rows], base.n_eq)

    # -- solving ----------------------------------------------------------------------------
    def _plan(self, start_sample: int, x0: np.ndarray, schedule: Schedule, layout: Layout,
              z: np.ndarray, objective: float, iterations: int, solves: int) -> Plan:
        u, f = layout.split(z)
        p = layout.prediction
        states = np.empty((layout.n + 1, 2, 3))
        states[0] = x0
        states[1:, :, 0] = p.pos_x0 @ x0.T + p.pos_u @ u
        states[1:, :, 1] = p.vel_x0 @ x0.T + p.vel_u @ u
        states[1:, :, 2] = p.acc_x0 @ x0.T + p.acc_u @ u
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
        best = None  # (z, objective, iteration) of the last solved QP
        result = None
        solves = 0
        solve_s = 0.0
        t0 = time.perf_counter()
        base, layout = self._base_problem(x0, schedule, reference_mps)
        build_s = time.perf_counter() - t0
        for iteration in range(1, self.settings.newton_max_qps + 1):
            t0 = time.perf_counter()
            problem = self._with_collisions(base, schedule, x0, obstacles, com_lin_m)
            t1 = time.perf_counter()
            result = self.backend.solve(problem)
            solve_s += time.perf_counter() - t1
            build_s += t1 - t0
            solves += 1
            if not result.ok:
                break
            previous = best
            best = (result.z, result.objective, iteration)
            if not has_people or (previous is not None and abs(
                    previous[1] - result.objective) <= self.settings.newton_tolerance):
                break
            u = layout.split(result.z)[0]
            p = layout.prediction
            com_lin_m = p.pos_x0 @ x0.T + p.pos_u @ u
        plan = None
        if best is not None:
            z, objective, iteration = best
            plan = self._plan(start_sample, x0, schedule, layout, z, objective, iteration, solves)
        return SolveReport(plan, solves, result, build_s, solve_s)
