"""The family of linear constraints of the walking MPC.

A constraint contributes rows ``lower <= C z <= upper`` (or ``E z = e`` for an equality).
``matrix`` depends only on the QP's layout, so it is computed once per schedule structure and
cached; ``bounds`` depends on the state at the re-planning instant and is cheap.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from crowdwalk.planner.gait import Schedule
from crowdwalk.planner.layout import Layout
from crowdwalk.planner.params import RobotProfile


@dataclass(frozen=True)
class Context:
    """What a re-plan knows: ``x0 (2, 3)`` the CoM state per axis (x, y) and the schedule."""

    x0: np.ndarray
    schedule: Schedule
    profile: RobotProfile
    omega: float

    @property
    def cop0(self) -> np.ndarray:
        """Current CoP ``(2,)`` [m]."""
        return self.x0[:, 0] - self.x0[:, 2] / self.omega**2


class Constraint(ABC):
    """Inequality rows ``lower <= C z <= upper``."""

    name: str

    @abstractmethod
    def matrix(self, layout: Layout, schedule: Schedule) -> np.ndarray:
        """``C (r, nz)``; depends on the layout only."""

    @abstractmethod
    def bounds(self, layout: Layout, ctx: Context) -> tuple[np.ndarray, np.ndarray]:
        """``lower (r,)`` and ``upper (r,)`` at this re-plan."""


class Equality(ABC):
    """Equality rows ``E z = e``."""

    name: str

    @abstractmethod
    def matrix(self, layout: Layout, schedule: Schedule) -> np.ndarray:
        """``E (r, nz)``."""

    @abstractmethod
    def rhs(self, layout: Layout, ctx: Context) -> np.ndarray:
        """``e (r,)``."""
