"""Settings of a full-body episode: feedback, standing, checks, physics and IK."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from crowdwalk.models.mujoco_model import PhysicsSettings
from crowdwalk.planner.params import require
from crowdwalk.wbc.ik import IkSettings
from crowdwalk.wbc.stabilizer import DcmFeedback
from crowdwalk.wbc.stabilizer.full import StabilizerGains


@dataclass(frozen=True)
class Push:
    """A force on the base (the pelvis) at its origin, held for ``duration_s`` from
    ``time_s``: the disturbance of a push-recovery test."""

    time_s: float  # [s]
    force_n: tuple[float, float, float]  # world frame [N]
    duration_s: float = 0.1  # [s]

    def __post_init__(self) -> None:
        require(self.time_s >= 0, "push time", ">= 0 s", self.time_s)
        require(self.duration_s > 0, "push duration", "> 0 s", self.duration_s)
        require(len(self.force_n) == 3 and all(map(math.isfinite, self.force_n)), "push force",
                "three finite components [N]", self.force_n)


@dataclass(frozen=True)
class FullBodySettings:
    #: DCM feedback on the IK's CoM target (``crowdwalk.wbc.stabilizer``); off: the plan alone.
    stabilizer: bool = True
    dcm: DcmFeedback = field(default_factory=DcmFeedback)
    dynamics_filter: bool = False
    full: bool = False
    gains: StabilizerGains = field(default_factory=StabilizerGains)
    #: Critically damped rate of the CoM reference's move at rest (``crowdwalk.wbc.standing``)
    #: [rad/s].
    standing_rate: float = 4.0
    #: A plan that stops on one support is captured inside the real stance sole.
    capture_on_real_sole: bool = True
    #: Bound on the CoM reference's move towards the middle of the feet at rest [m].
    max_rest_offset_m: float = 0.06
    #: Robot-pedestrian contacts are scanned at every physics step once someone is this close
    #: to the CoM (capsule radius 0.25 m + the arms' reach, with room) [m].
    contact_scan_m: float = 1.5
    #: The body fell when its base drops below this height (walking: about 1.0 m) [m] ...
    fall_height_m: float = 0.55
    #: ... or its torso tilts more than this [rad].
    max_tilt_rad: float = math.radians(30.0)
    settle_s: float = 0.3  # standing still before the episode's first sample [s]
    #: The state diverged when a joint velocity exceeds this [rad/s or m/s].
    max_qvel: float = 1e3
    #: Rate of the configurations kept for recordings and pictures [Hz].
    frame_rate_hz: float = 50.0
    #: A push on the base, applied tick by tick (5 ms) while it lasts; None: no push.
    push: Push | None = None
    physics: PhysicsSettings = field(default_factory=PhysicsSettings)
    ik: IkSettings = field(default_factory=IkSettings)

    @property
    def frame_every(self) -> int:
        """IK ticks between two kept frames."""
        return max(1, round(1.0 / (self.frame_rate_hz * self.ik.dt_s)))

    def __post_init__(self) -> None:
        require(self.fall_height_m > 0, "fall_height_m", "> 0 m", self.fall_height_m)
        require(self.settle_s >= 0, "settle_s", ">= 0 s", self.settle_s)
        require(self.frame_rate_hz > 0, "frame_rate_hz", "> 0 Hz", self.frame_rate_hz)
