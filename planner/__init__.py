"""Linear-inverted-pendulum walking MPC with footsteps, capturability and crowd avoidance."""

from crowdwalk.planner.gait import BOTH, LEFT, RIGHT, GaitState
from crowdwalk.planner.lipm import Lipm
from crowdwalk.planner.mpc import Obstacles, WalkingMpc
from crowdwalk.planner.navigator import Navigator, ReplanRecord
from crowdwalk.planner.params import (
    PROFILES,
    MpcSettings,
    MpcWeights,
    RobotProfile,
    StepRegion,
    profile,
    profile_names,
    register_profile,
)
from crowdwalk.planner.plan import FootstepTiming, Plan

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
    "profile_names",
    "register_profile",
]
