"""Linear-inverted-pendulum walking MPC with footsteps, capturability and crowd avoidance."""

from planner.gait import BOTH, LEFT, RIGHT, GaitState
from planner.lipm import Lipm
from planner.mpc import Obstacles, WalkingMpc
from planner.navigator import Navigator, ReplanRecord
from planner.params import PROFILES, MpcSettings, MpcWeights, RobotProfile, StepRegion, profile
from planner.plan import FootstepTiming, Plan

__all__ = [
    "BOTH",
    "LEFT",
    "PROFILES",
    "RIGHT",
    "FootstepTiming",
    "GaitState",
    "Lipm",
    "MpcSettings",
    "MpcWeights",
    "Navigator",
    "Obstacles",
    "Plan",
    "ReplanRecord",
    "RobotProfile",
    "StepRegion",
    "WalkingMpc",
    "profile",
]
