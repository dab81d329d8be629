"""(6) The CoM stays within the leg's reach of the support: ``|c_i - s_i| <= l`` per axis.

``l = profile.leg_stride_m`` = (0.24, 0.30) m for the paper profile; ``s_i`` is the centre of
the support of sample i (the middle of both feet in double support).
"""

from __future__ import annotations

import numpy as np

from crowdwalk.planner.constraints.base import Constraint, Context
from crowdwalk.planner.gait import Schedule
from crowdwalk.planner.layout import Layout


class ComReach(Constraint):
    name = "reach"

    def matrix(self, layout: Layout, schedule: Schedule) -> np.ndarray:
        return layout.per_axis(layout.prediction.pos_u, -layout.selection)

    def bounds(self, layout: Layout, ctx: Context) -> tuple[np.ndarray, np.ndarray]:
        free = ctx.x0 @ layout.prediction.pos_x0.T  # (2, n): CoM with u = 0
        centre = (ctx.schedule.offset_m.T - free).ravel()
        stride = np.repeat(np.asarray(ctx.profile.leg_stride_m), layout.n)
        return centre - stride, centre + stride
