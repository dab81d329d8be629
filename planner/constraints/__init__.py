"""Linear constraints of the walking MPC, one per module."""

from planner.constraints.base import Constraint, Context, Equality
from planner.constraints.capture import TerminalCapture
from planner.constraints.collision import CollisionAvoidance
from planner.constraints.cop import CopInSupport
from planner.constraints.reach import ComReach
from planner.constraints.step_region import StepInRegion

__all__ = [
    "CollisionAvoidance",
    "ComReach",
    "Constraint",
    "Context",
    "CopInSupport",
    "Equality",
    "StepInRegion",
    "TerminalCapture",
]
