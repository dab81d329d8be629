"""(7) Each footstep lands in the step region of the previous one (no leg crossing).

``F_k - F_prev`` lies in ``[-backward, forward]`` along x and, laterally, between
``foot width + f_s`` and ``max_width`` on the footstep's own side (a left foot left of the
right one). ``F_prev`` is the previous decision footstep, or the known foot on the ground.
"""

from __future__ import annotations

import numpy as np

from crowdwalk.planner.constraints.base import Constraint, Context
from crowdwalk.planner.gait import LEFT, Schedule
from crowdwalk.planner.layout import Layout


class StepInRegion(Constraint):
    name = "step_region"

    def matrix(self, layout: Layout, schedule: Schedule) -> np.ndarray:
        m = layout.m
        diff = np.eye(m)
        for k, f in enumerate(schedule.footsteps):
            if f.previous >= 0:
                diff[k, f.previous] = -1.0
        return layout.per_axis(np.zeros((m, layout.n)), diff)

    def bounds(self, layout: Layout, ctx: Context) -> tuple[np.ndarray, np.ndarray]:
        region = ctx.profile.step_region
        w_min, w_max = ctx.profile.min_step_width_m, region.max_width_m
        steps = ctx.schedule.footsteps
        known = np.array([f.previous_m if f.previous < 0 else (0.0, 0.0) for f in steps])
        known = known.reshape(-1, 2)
        left = np.array([f.side == LEFT for f in steps])
        lower = np.concatenate((known[:, 0] - region.backward_m,
                                known[:, 1] + np.where(left, w_min, -w_max)))
        upper = np.concatenate((known[:, 0] + region.forward_m,
                                known[:, 1] + np.where(left, w_max, -w_min)))
        return lower, upper
